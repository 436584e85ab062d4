// Fuzz targets of the COLMAP model readers (ingest/colmap/colmap_model.h) and the TUM RGB-D
// lists (ingest/tum/tum_reader.h).
#include <cstdint>
#include <string>
#include <vector>

#include "ingest/colmap/colmap_model.h"
#include "ingest/tum/tum_reader.h"
#include "tests/fuzz/fuzz_targets.h"
#include "util/error.h"

namespace dnd::fuzz {
namespace {

// Writes cameras, images and points3D with `extension` and reads them with `read`; a model
// that passes CheckConsistency is also measured (reprojection, triangulation angles).
int FuzzColmap(const uint8_t* data, size_t size, const std::string& extension,
               ColmapModel (*read)(const std::filesystem::path&)) {
  const std::vector<std::string> sections = SplitFuzzSections(data, size, 3);
  const auto dir = FreshFuzzDir();
  WriteFuzzFile(dir / ("cameras" + extension), sections[0]);
  WriteFuzzFile(dir / ("images" + extension), sections[1]);
  WriteFuzzFile(dir / ("points3D" + extension), sections[2]);
  try {
    const ColmapModel model = read(dir);
    model.CheckConsistency("fuzz");
    (void)ComputeReprojectionStats(model);
    for (const auto& [id, point] : model.points3d) (void)MaxTriangulationAngleDeg(model, point);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace

int FuzzColmapText(const uint8_t* data, size_t size) {
  return FuzzColmap(data, size, ".txt", ReadColmapModelText);
}

int FuzzColmapBinary(const uint8_t* data, size_t size) {
  return FuzzColmap(data, size, ".bin", ReadColmapModelBinary);
}

int FuzzTumList(const uint8_t* data, size_t size) {
  const auto path = FreshFuzzDir() / "rgb.txt";
  WriteFuzzFile(path, std::string(reinterpret_cast<const char*>(data), size));
  try {
    const std::vector<TumListEntry> entries = ReadTumFileList(path);
    std::vector<int64_t> times;
    for (const TumListEntry& entry : entries) times.push_back(entry.timestamp_ns);
    (void)AssociateTimestamps(times, times, TumAssociationOptions());
  } catch (const Error&) {
  }
  return 0;
}

int FuzzTumGroundtruth(const uint8_t* data, size_t size) {
  const auto path = FreshFuzzDir() / "groundtruth.txt";
  WriteFuzzFile(path, std::string(reinterpret_cast<const char*>(data), size));
  try {
    int64_t num_duplicates = 0;
    (void)ReadTumGroundtruth(path, &num_duplicates);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace dnd::fuzz
