#include "tests/fuzz/fuzz_targets.h"

#include <fstream>
#include <system_error>

#include <unistd.h>

#include "util/error.h"

namespace dnd::fuzz {
namespace fs = std::filesystem;

const std::vector<FuzzTarget>& FuzzTargets() {
  static const std::vector<FuzzTarget> targets = {
      {"kapture_sensors", FuzzKaptureSensors, "ReadKapture: sensors.txt"},
      {"kapture_rigs", FuzzKaptureRigs, "ReadKapture + KapturePoses: sensors.txt | rigs.txt"},
      {"kapture_trajectories", FuzzKaptureTrajectories,
       "ReadKapture + KapturePoses: sensors.txt | rigs.txt | trajectories.txt"},
      {"kapture_records", FuzzKaptureRecords,
       "ReadKapture: sensors.txt | records_camera.txt | records_lidar.txt | records_depth.txt"},
      {"colmap_text", FuzzColmapText,
       "ReadColmapModelText + CheckConsistency: cameras.txt | images.txt | points3D.txt"},
      {"colmap_binary", FuzzColmapBinary,
       "ReadColmapModelBinary + CheckConsistency: cameras.bin | images.bin | points3D.bin"},
      {"tum_list", FuzzTumList, "ReadTumFileList: rgb.txt / depth.txt"},
      {"tum_groundtruth", FuzzTumGroundtruth, "ReadTumGroundtruth: groundtruth.txt"},
      {"pcd", FuzzPcd,
       "ReadPcdSweep: a .pcd (ascii, binary, binary_compressed; never through PCL)"},
      {"npy", FuzzNpy, "ParseNpy, ReadDepth npy, ReadDepthStack: a .npy"},
      {"kapture_depth", FuzzKaptureDepth,
       "ReadDepth kapture_depth: uint16 width, uint16 height, then the .depth bytes"},
      {"flo", FuzzFlo, "ReadFlo: a .flo"},
      {"pgm", FuzzPgm, "ReadPgm16 (both byte orders) and ReadNyuRawDepth: a NYU raw .pgm"},
      {"png_gray", FuzzPngGray,
       "DecodeGrayPng (the libdeflate fast path) and ReadInstanceMask / ReadDepth png16: a .png"},
      {"pred_json", FuzzPredJson,
       "PredictionSource::Open + Load: pred.json | a stack .npy (empty: a folder with f0.npy)"},
      {"split", FuzzSplit, "ReadSplit + Neighbors: split.json | frames.jsonl"},
      {"pack_manifest", FuzzPackManifest, "PackManifestFromJson: manifest.json"},
  };
  return targets;
}

const FuzzTarget* FindFuzzTarget(const std::string& name) {
  for (const FuzzTarget& target : FuzzTargets()) {
    if (name == target.name) return &target;
  }
  return nullptr;
}

std::vector<std::string> SplitFuzzSections(const uint8_t* data, size_t size, size_t count) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string separator = kFuzzSectionSeparator;
  std::vector<std::string> sections;
  size_t begin = 0;
  while (sections.size() + 1 < count) {
    const size_t end = text.find(separator, begin);
    if (end == std::string::npos) break;
    sections.push_back(text.substr(begin, end - begin));
    begin = end + separator.size();
  }
  sections.push_back(begin <= text.size() ? text.substr(begin) : std::string());
  sections.resize(count);
  return sections;
}

std::string JoinFuzzSections(const std::vector<std::string>& sections) {
  std::string joined;
  for (size_t i = 0; i < sections.size(); ++i) {
    if (i > 0) joined += kFuzzSectionSeparator;
    joined += sections[i];
  }
  return joined;
}

namespace {

// Removes the process's folder at exit.
struct FuzzDirOwner {
  fs::path dir;
  ~FuzzDirOwner() {
    std::error_code ignored;
    if (!dir.empty()) fs::remove_all(dir, ignored);
  }
};

}  // namespace

fs::path FreshFuzzDir() {
  static FuzzDirOwner owner;
  if (owner.dir.empty()) {
    owner.dir = fs::temp_directory_path() / ("dnd_fuzz_" + std::to_string(::getpid()));
  }
  std::error_code ignored;
  fs::remove_all(owner.dir, ignored);
  fs::create_directories(owner.dir);
  return owner.dir;
}

void WriteFuzzFile(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) Fail(path.string(), ": fuzz harness cannot write its input");
}

void WriteFuzzFileIfAny(const fs::path& path, const std::string& bytes) {
  if (!bytes.empty()) WriteFuzzFile(path, bytes);
}

}  // namespace dnd::fuzz
