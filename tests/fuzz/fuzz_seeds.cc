// dnd_fuzz_seeds SHARED_DATA_DIR OUT_DIR [TEST_OUTPUT_DIR...]: writes the seed corpus of every
// fuzz target to OUT_DIR/<target>/: the real fixtures of ../shared/data (read in place; large
// ones cut to a few hundred records), files the tests wrote (e.g. build/test_tmp), and small
// files written by the project's own writers. Nothing is copied into the repository.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/pack/flo_io.h"
#include "metrics/prediction.h"
#include "pack/pack_format.h"
#include "tests/fuzz/fuzz_targets.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"

namespace dnd::fuzz {
namespace {
namespace fs = std::filesystem;

// Seeds larger than this are skipped (they slow every mutation down).
constexpr uintmax_t kMaxSeedBytes = 64 * 1024;

class SeedWriter {
 public:
  explicit SeedWriter(fs::path out) : out_(std::move(out)) {}

  void Add(const std::string& target, const std::string& bytes) {
    if (bytes.size() > kMaxSeedBytes) return;
    const int n = count_[target]++;
    WriteFuzzFile(out_ / target / ("seed_" + std::to_string(n)), bytes);
  }

  int Count(const std::string& target) { return count_[target]; }

 private:
  fs::path out_;
  std::map<std::string, int> count_;
};

std::string ReadIfExists(const fs::path& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) return "";
  if (fs::file_size(path, error) > kMaxSeedBytes) return "";
  return ReadFileToString(path);
}

// Every file named `name` (or with extension `name` when it starts with '.') under `roots`.
std::vector<fs::path> FindFiles(const std::vector<fs::path>& roots, const std::string& name,
                                size_t limit) {
  std::vector<fs::path> found;
  for (const fs::path& root : roots) {
    std::error_code error;
    if (!fs::is_directory(root, error)) continue;
    for (auto it = fs::recursive_directory_iterator(
             root, fs::directory_options::skip_permission_denied, error);
         it != fs::recursive_directory_iterator(); it.increment(error)) {
      if (error) break;
      if (!it->is_regular_file(error)) continue;
      const fs::path& p = it->path();
      const bool match = name[0] == '.' ? p.extension() == name : p.filename() == name;
      if (match) found.push_back(p);
    }
  }
  std::sort(found.begin(), found.end());
  if (found.size() > limit) found.resize(limit);
  return found;
}

// The first `lines` lines of a text file.
std::string HeadLines(const fs::path& path, int lines) {
  std::ifstream in(path);
  std::string line, text;
  for (int i = 0; i < lines && std::getline(in, line); ++i) text += line + "\n";
  return text;
}

// A binary PCD cut to its first `points` points (header rewritten).
std::string CutPcd(const fs::path& path, int points) {
  const std::string bytes = ReadFileToString(path);
  const size_t data = bytes.find("DATA binary\n");
  if (data == std::string::npos) return "";
  std::istringstream header(bytes.substr(0, data));
  std::string line, text;
  int point_size = 0;
  while (std::getline(header, line)) {
    if (line.rfind("WIDTH", 0) == 0) line = "WIDTH " + std::to_string(points);
    if (line.rfind("POINTS", 0) == 0) line = "POINTS " + std::to_string(points);
    if (line.rfind("SIZE", 0) == 0) {
      std::istringstream sizes(line.substr(4));
      int s;
      while (sizes >> s) point_size += s;
    }
    text += line + "\n";
  }
  text += "DATA binary\n";
  const size_t begin = data + std::string("DATA binary\n").size();
  return text + bytes.substr(begin, static_cast<size_t>(points) * point_size);
}

// A real COLMAP model cut to its first two images and their first `points` keypoints; tracks
// are cut to match so that the model stays consistent.
ColmapModel CutColmapModel(const ColmapModel& model, size_t points) {
  ColmapModel cut;
  cut.cameras = model.cameras;
  for (const auto& [id, image] : model.images) {
    if (cut.images.size() == 2) break;
    ColmapImage kept = image;
    if (kept.points2d.size() > points) kept.points2d.resize(points);
    cut.images[id] = kept;
  }
  for (const auto& [id, point] : model.points3d) {
    ColmapPoint3D kept = point;
    kept.track.clear();
    for (const ColmapTrackElement& element : point.track) {
      const auto image = cut.images.find(element.image_id);
      if (image != cut.images.end() &&
          element.point2d_idx < static_cast<int64_t>(image->second.points2d.size())) {
        kept.track.push_back(element);
      }
    }
    if (!kept.track.empty()) cut.points3d[id] = kept;
  }
  for (auto& [id, image] : cut.images) {
    for (ColmapPoint2D& p : image.points2d) {
      if (p.point3d_id >= 0 && cut.points3d.count(p.point3d_id) == 0) p.point3d_id = -1;
    }
  }
  return cut;
}

std::string ColmapSections(const fs::path& dir, const std::string& extension) {
  return JoinFuzzSections({ReadIfExists(dir / ("cameras" + extension)),
                           ReadIfExists(dir / ("images" + extension)),
                           ReadIfExists(dir / ("points3D" + extension))});
}

std::string NpyBytes(NpyDtype dtype, const std::vector<int64_t>& shape) {
  NpyArray array = MakeNpyArray(dtype, shape);
  for (size_t i = 0; i < array.data.size(); ++i) array.data[i] = static_cast<uint8_t>(i * 37 + 11);
  if (dtype == NpyDtype::kFloat32) {
    float* values = reinterpret_cast<float*>(array.data.data());
    for (int64_t i = 0; i < array.NumElements(); ++i) values[i] = 0.5f + 0.25f * (i % 7);
  }
  return SerializeNpy(array);
}

void WriteSeeds(const fs::path& shared, const fs::path& out, const std::vector<fs::path>& tests) {
  SeedWriter seeds(out);
  std::vector<fs::path> roots = {shared};
  roots.insert(roots.end(), tests.begin(), tests.end());
  const fs::path scratch = FreshFuzzDir();

  // kapture: every capture root (a folder holding sensors/sensors.txt).
  for (const fs::path& sensors : FindFiles(roots, "sensors.txt", 40)) {
    const fs::path dir = sensors.parent_path();
    auto file = [&](const char* name) { return ReadIfExists(dir / name); };
    seeds.Add("kapture_sensors", file("sensors.txt"));
    seeds.Add("kapture_rigs", JoinFuzzSections({file("sensors.txt"), file("rigs.txt")}));
    seeds.Add("kapture_trajectories",
              JoinFuzzSections({file("sensors.txt"), file("rigs.txt"), file("trajectories.txt")}));
    seeds.Add("kapture_records",
              JoinFuzzSections({file("sensors.txt"), file("records_camera.txt"),
                                file("records_lidar.txt"), file("records_depth.txt")}));
  }

  // COLMAP: the real model cut small, written by the project's text and binary writers, and
  // every model the tests wrote.
  const fs::path maupertuis = shared / "kapture/maupertuis/colmap/reconstruction";
  if (fs::is_directory(maupertuis)) {
    for (size_t points : {8, 40, 200}) {
      const ColmapModel cut = CutColmapModel(ReadColmapModelText(maupertuis), points);
      const fs::path dir = scratch / ("colmap_" + std::to_string(points));
      WriteColmapModelText(cut, dir);
      WriteColmapModelBinary(cut, dir);
      seeds.Add("colmap_text", ColmapSections(dir, ".txt"));
      seeds.Add("colmap_binary", ColmapSections(dir, ".bin"));
    }
  }
  for (const fs::path& cameras : FindFiles(tests, "cameras.txt", 20)) {
    seeds.Add("colmap_text", ColmapSections(cameras.parent_path(), ".txt"));
  }
  for (const fs::path& cameras : FindFiles(tests, "cameras.bin", 20)) {
    seeds.Add("colmap_binary", ColmapSections(cameras.parent_path(), ".bin"));
  }

  // TUM: the real ground truth (cut), lists in the benchmark's layout.
  for (const fs::path& gt : FindFiles(roots, ".txt", 100000)) {
    if (gt.filename().string().find("groundtruth") == std::string::npos) continue;
    seeds.Add("tum_groundtruth", HeadLines(gt, 40));
    seeds.Add("tum_groundtruth", HeadLines(gt, 400));
  }
  seeds.Add("tum_list",
            "# color images\n# file: 'rgbd_dataset_freiburg3_walking_xyz.bag'\n"
            "# timestamp filename\n1341846313.553992 rgb/1341846313.553992.png\n"
            "1341846313.592026 rgb/1341846313.592026.png\n"
            "1341846313.654332 rgb/1341846313.654332.png\n");
  seeds.Add("tum_list", "1305031102.1753 depth/1305031102.1753.png\n1305031102.2 d/2.png\n");
  for (const fs::path& list : FindFiles(tests, "rgb.txt", 10))
    seeds.Add("tum_list", HeadLines(list, 50));
  for (const fs::path& list : FindFiles(tests, "depth.txt", 10))
    seeds.Add("tum_list", HeadLines(list, 50));

  // PCD: the real HDL-32E sweeps cut to a few points, and the sweeps the tests wrote.
  for (const fs::path& pcd : FindFiles({shared}, ".pcd", 10)) {
    seeds.Add("pcd", CutPcd(pcd, 4));
    seeds.Add("pcd", CutPcd(pcd, 300));
  }
  for (const fs::path& pcd : FindFiles(tests, ".pcd", 300)) {
    if (seeds.Count("pcd") >= 24) break;
    seeds.Add("pcd", ReadIfExists(pcd));
  }
  seeds.Add("pcd",
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
            "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");

  // .npy, kapture .depth, .flo, pred.json, split, pack manifest: the project's writers.
  seeds.Add("npy", NpyBytes(NpyDtype::kFloat32, {3, 4}));
  seeds.Add("npy", NpyBytes(NpyDtype::kFloat16, {3, 4}));
  seeds.Add("npy", NpyBytes(NpyDtype::kUint16, {3, 4}));
  seeds.Add("npy", NpyBytes(NpyDtype::kFloat32, {2, 3, 4}));
  seeds.Add("npy", NpyBytes(NpyDtype::kUint16, {2, 2, 2}));
  for (int size : {2, 3}) {
    DepthMap depth(size, size + 1);
    for (int y = 0; y < depth.height; ++y) {
      for (int x = 0; x < depth.width; ++x) depth.at(x, y) = 0.5f + x + 0.1f * y;
    }
    const fs::path path = scratch / ("d" + std::to_string(size) + ".depth");
    WriteDepth(path, depth, DepthEncoding{"kapture_depth", 0.0});
    const std::string prefix = {static_cast<char>(size), 0, static_cast<char>(size + 1), 0};
    seeds.Add("kapture_depth", prefix + ReadFileToString(path));
  }
  // Greyscale PNGs: small masks and a png16 depth map as the project writes them (the fixtures'
  // 640x480 PNGs are too big to be useful seeds).
  for (int size : {3, 5}) {
    InstanceMask mask(size, size + 2);
    for (int y = 0; y < mask.height; ++y) {
      for (int x = 0; x < mask.width; ++x) mask.at(x, y) = static_cast<uint16_t>((x * 7 + y) % 5);
    }
    const fs::path path = scratch / ("m" + std::to_string(size) + ".png");
    WriteInstanceMask(path, mask);
    seeds.Add("png_gray", ReadFileToString(path));
  }
  {
    DepthMap depth(4, 3);
    for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = 0.25f * static_cast<float>(i);
    WriteDepth(scratch / "d16.png", depth, DepthEncoding{"png16", 5000.0});
    seeds.Add("png_gray", ReadFileToString(scratch / "d16.png"));
  }
  {
    FlowField flow;
    flow.width = 4;
    flow.height = 3;
    flow.uv.assign(24, 0.5f);
    flow.uv[3] = 2e9f;
    WriteFlo(scratch / "f.flo", flow);
    seeds.Add("flo", ReadFileToString(scratch / "f.flo"));
  }
  for (const fs::path& pgm : FindFiles({shared}, ".pgm", 10)) {
    // The real NYU frame's header with its first rows only (kept as its header says 640 wide).
    const std::string bytes = ReadFileToString(pgm);
    if (bytes.rfind("P5", 0) != 0) continue;
    const size_t data = bytes.size() - 640 * 480 * 2;
    seeds.Add("pgm", "P5\n8 6\n65535\n" + bytes.substr(data + 640 * 200, 8 * 6 * 2));
    seeds.Add("pgm", "P5 16 2 65535\n" + bytes.substr(data + 640 * 300, 16 * 2 * 2));
  }
  seeds.Add("pgm", "P5\n# 8-bit\n3 2\n255\n\x01\x02\x03\x04\x05\x06");
  {
    PredictionInfo info;
    seeds.Add("pred_json", PredictionInfoToJson(info).dump(2));
    info.kind = PredictionKind::kRelativeInverseDepth;
    info.format = "npy";
    info.method = "fuzz";
    seeds.Add("pred_json", PredictionInfoToJson(info).dump(2));
    info.kind = PredictionKind::kMetricDepth;
    info.format = "auto";
    info.frame_ids = {"a", "b"};
    info.split_hash = std::string(64, 'f');
    seeds.Add("pred_json", JoinFuzzSections({PredictionInfoToJson(info).dump(2),
                                             NpyBytes(NpyDtype::kFloat32, {2, 3, 4})}));
    info.scale = 1000;
    seeds.Add("pred_json", JoinFuzzSections({PredictionInfoToJson(info).dump(2),
                                             NpyBytes(NpyDtype::kUint16, {2, 3, 4})}));
  }
  for (const fs::path& split : FindFiles(tests, "split.json", 12)) {
    seeds.Add("split", JoinFuzzSections({ReadIfExists(split),
                                         ReadIfExists(split.parent_path() / "frames.jsonl")}));
  }
  {
    PackManifest manifest;
    seeds.Add("pack_manifest", PackManifestToJson(manifest));
    manifest.width = 64;
    manifest.height = 48;
    manifest.dataset = "synth";
    manifest.world_up = std::array<double, 3>{0, 0, 1};
    manifest.depth_valid_range_m = std::array<double, 2>{0.1, 20};
    manifest.sparse_depth_m = ComputeSparseDepthStats({1.0f, 2.0f, 3.5f});
    manifest.frames_per_shard = 2;
    manifest.centre_count = 1;
    manifest.frame_ids = {"a", "b", "c"};
    seeds.Add("pack_manifest", PackManifestToJson(manifest));
  }
  for (const fs::path& manifest : FindFiles(tests, "manifest.json", 10)) {
    seeds.Add("pack_manifest", ReadIfExists(manifest));
  }

  for (const FuzzTarget& target : FuzzTargets()) {
    std::printf("%-22s %3d seeds\n", target.name, seeds.Count(target.name));
  }
}

}  // namespace
}  // namespace dnd::fuzz

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: dnd_fuzz_seeds SHARED_DATA_DIR OUT_DIR [TEST_OUTPUT_DIR...]\n");
    return 2;
  }
  try {
    std::vector<std::filesystem::path> tests(argv + 3, argv + argc);
    dnd::fuzz::WriteSeeds(argv[1], argv[2], tests);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
