// The catalogue of bad inputs (issue 17): one table of damaged files, each run through the `dnd`
// command that reads it. Every case must exit 1 with exactly one line `error: <file or frame>:
// <what>` (matched by the case's regular expression; progress lines aside, nothing else on
// stderr), leave no output that `dnd validate` would accept, and change nothing that existed
// before (inputs, and an output folder from an earlier good run).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "cli/dnd_process_testing.h"
#include "core/image.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {
namespace {
namespace fs = std::filesystem;

using testing_dnd::RunDnd;
using testing_dnd::RunResult;

// Content hashes of every file under `dir` except under `skip` (symlinks by their target text).
std::map<std::string, std::string> Snapshot(const fs::path& dir, const fs::path& skip) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& p = it->path();
    if (!skip.empty() && (p == skip || p.string().rfind(skip.string() + "/", 0) == 0)) {
      if (it->is_directory() && !it->is_symlink()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_symlink()) {
      files[p.string()] = "-> " + fs::read_symlink(p).string();
      it.disable_recursion_pending();
    } else if (it->is_regular_file()) {
      files[p.string()] = Sha256File(p);
    }
  }
  return files;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Keeps the first `bytes` bytes of a file.
void Truncate(const fs::path& path, uintmax_t bytes) { fs::resize_file(path, bytes); }

// Applies `edit` to every line of frames.jsonl (line index, JSON object).
void EditFrames(const fs::path& split, const std::function<void(size_t, nlohmann::json&)>& edit) {
  std::vector<std::string> lines = ReadLines(split / "frames.jsonl");
  std::string text;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    nlohmann::json j = nlohmann::json::parse(lines[i]);
    edit(i, j);
    text += j.dump() + "\n";
  }
  WriteText(split / "frames.jsonl", text);
}

// Replaces the first occurrence of `from` in a text file; fails the test when absent.
void ReplaceInFile(const fs::path& path, const std::string& from, const std::string& to) {
  std::string text = ReadFileToString(path);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << path;
  text.replace(at, from.size(), to);
  WriteText(path, text);
}

// Sorted regular files of a folder with an extension.
std::vector<fs::path> FilesWithExtension(const fs::path& dir, const std::string& extension) {
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == extension) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Rewrites every .tiff prediction of `dir` with f(gt value).
void MapPredictions(const fs::path& dir, const std::function<float(float)>& f) {
  for (const fs::path& p : FilesWithExtension(dir, ".tiff")) {
    DepthMap depth = ReadDepth(p, DepthEncoding{"tiff", 0.0});
    for (float& d : depth.data) d = f(d);
    WriteDepth(p, depth, DepthEncoding{"tiff", 0.0});
  }
}

// One bad input.
struct Case {
  // What is wrong with the input.
  std::string name;
  // Which inputs the case copies from the fixtures: "split", "pred", "kapture", "tum".
  std::vector<std::string> inputs;
  // Damages the copies in the case folder.
  std::function<void(const fs::path& dir)> damage;
  // The dnd arguments; "{dir}" is replaced by the case folder.
  std::vector<std::string> args;
  // The regular expression of the whole error line.
  std::string error;
  // The output the command would write, relative to the case folder.
  std::string out;
  // Run with this RLIMIT_FSIZE (0: none).
  rlim_t file_size_limit = 0;
  // Fill `out` from a good run of the same command first (it must survive the failure).
  bool existing_out = false;
};

class BadInputCatalogue : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "bad_input_catalogue";
    fs::remove_all(root_);
    fs::create_directories(root_);
    // A small synthetic capture (seed 5; seeds 20-49 are reserved), its split, a prediction
    // equal to the ground truth, and a training pack's worth of frames.
    const RunResult synth = RunDnd({"synth", "--preset", "store", "--out", "syn", "--format",
                                    "both", "--frames", "4", "--cameras", "1", "--width", "64",
                                    "--height", "48", "--seed", "5", "--no-ply", "--quiet"},
                                   root_);
    ASSERT_EQ(synth.exit_code, 0) << synth.err;
    const RunResult ingest =
        RunDnd({"ingest", "kapture", "--input", "syn/kapture", "--out", "split", "--sparse",
                "none", "--test-sequences", "cam0", "--quiet"},
               root_);
    ASSERT_EQ(ingest.exit_code, 0) << ingest.err;
    fs::create_directories(root_ / "pred");
    for (const fs::path& gt : FilesWithExtension(root_ / "split/gt", ".tiff")) {
      fs::copy_file(gt, root_ / "pred" / gt.filename());
    }
    WriteText(root_ / "pred/pred.json", "{\"kind\": \"metric_depth\"}\n");
  }

  static void TearDownTestSuite() { fs::remove_all(root_); }

  // Copies the named fixtures into a fresh case folder.
  static fs::path CaseDir(const Case& c, size_t index) {
    const fs::path dir = root_ / ("case_" + std::to_string(index));
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const std::string& input : c.inputs) {
      const fs::path from = input == "kapture" ? root_ / "syn/kapture"
                            : input == "tum"   ? root_ / "syn/tum/store_cam0"
                                               : root_ / input;
      fs::copy(from, dir / input, fs::copy_options::recursive);
    }
    return dir;
  }

  static fs::path root_;
};

fs::path BadInputCatalogue::root_;

std::vector<std::string> Expand(const std::vector<std::string>& args, const fs::path& dir) {
  std::vector<std::string> expanded;
  for (std::string a : args) {
    for (size_t at; (at = a.find("{dir}")) != std::string::npos;) a.replace(at, 5, dir.string());
    expanded.push_back(a);
  }
  return expanded;
}

const std::vector<std::string> kEval = {"eval", "--split", "{dir}/split", "--pred", "{dir}/pred",
                                        "--out", "{dir}/result.json", "--bootstrap", "10"};
const std::vector<std::string> kPack = {"pack",   "--split",     "{dir}/split", "--out",
                                        "{dir}/pack", "--size", "64x64",      "--partition",
                                        "test",   "--no-flow",   "--quiet"};
const std::vector<std::string> kIngestKapture = {"ingest", "kapture", "--input", "{dir}/kapture",
                                                 "--out", "{dir}/out", "--sparse-source", "none",
                                                 "--quiet"};
const std::vector<std::string> kIngestTum = {
    "ingest", "tum", "--input", "{dir}/tum", "--out", "{dir}/out", "--camera",
    "{dir}/tum/calibration.json", "--partition", "test"};

const char kFrame[] = "cam0_000001";

std::vector<Case> Catalogue() {
  const std::string f = kFrame;
  const auto gt = [f](const fs::path& d) { return d / "split/gt" / (f + ".tiff"); };
  const auto pred = [f](const fs::path& d) { return d / "pred" / (f + ".tiff"); };
  const auto rgb = [f](const fs::path& d) { return d / "split/rgb" / (f + ".png"); };
  // Every LiDAR sweep of the capture.
  const auto first_pcd = [](const fs::path& d) {
    std::vector<fs::path> all;
    for (const char* lidar : {"lidar0", "lidar1"}) {
      const fs::path dir = d / "kapture/sensors/records_data" / lidar;
      if (!fs::is_directory(dir)) continue;
      for (const fs::path& p : FilesWithExtension(dir, ".pcd")) all.push_back(p);
    }
    return all;
  };
  const auto sensors = [](const fs::path& d) { return d / "kapture/sensors"; };
  // Replaces a prediction by another format written from the same values.
  const auto pred_as = [f](const fs::path& d, const std::string& format, double scale) {
    const DepthMap depth = ReadDepth(d / "pred" / (f + ".tiff"), DepthEncoding{"tiff", 0.0});
    fs::remove(d / "pred" / (f + ".tiff"));
    WriteDepth(d / "pred" / (f + DepthFormatExtension(format)), depth,
               DepthEncoding{format, scale});
    return d / "pred" / (f + DepthFormatExtension(format));
  };
  // Makes a stack prediction pred/stack.npy with its metadata.
  const auto stack = [](const fs::path& d, const std::string& ids_json) {
    std::vector<DepthMap> depths;
    for (const fs::path& p : FilesWithExtension(d / "pred", ".tiff")) {
      depths.push_back(ReadDepth(p, DepthEncoding{"tiff", 0.0}));
    }
    fs::remove_all(d / "pred");
    fs::create_directories(d / "pred");
    WriteDepthStack(d / "pred/stack.npy", depths);
    WriteText(d / "pred/stack.json", "{\"kind\": \"metric_depth\", \"frame_ids\": " + ids_json + "}");
  };
  const std::vector<std::string> eval_stack = {
      "eval", "--split", "{dir}/split", "--pred", "{dir}/pred/stack.npy", "--out",
      "{dir}/result.json", "--bootstrap", "10"};
  const std::string ids4 = "[\"cam0_000000\", \"cam0_000001\", \"cam0_000002\", \"cam0_000003\"]";
  // A frame-relative path.
  const std::string any = ".*";

  std::vector<Case> cases = {
      // files: depth maps, colour images, point clouds, COLMAP models
      {"ground truth TIFF of 0 bytes", {"split", "pred"}, [=](auto d) { Truncate(gt(d), 0); },
       kEval, "error: .*split/gt/cam0_000001.tiff: depth file is empty \\(0 bytes\\)",
       "result.json"},
      {"ground truth TIFF truncated", {"split", "pred"}, [=](auto d) { Truncate(gt(d), 500); },
       kEval, "error: .*split/gt/cam0_000001.tiff: cannot read pixels \\(truncated or corrupt\\?\\).*",
       "result.json"},
      {"prediction TIFF of 0 bytes", {"split", "pred"}, [=](auto d) { Truncate(pred(d), 0); },
       kEval, "error: .*pred/cam0_000001.tiff: depth file is empty \\(0 bytes\\)", "result.json"},
      {"prediction TIFF truncated", {"split", "pred"}, [=](auto d) { Truncate(pred(d), 300); },
       kEval, "error: .*pred/cam0_000001.tiff: cannot read pixels.*", "result.json"},
      {"prediction EXR of 0 bytes", {"split", "pred"},
       [=](auto d) { Truncate(pred_as(d, "exr", 0), 0); }, kEval,
       "error: .*pred/cam0_000001.exr: depth file is empty \\(0 bytes\\)", "result.json"},
      {"prediction EXR truncated", {"split", "pred"},
       [=](auto d) {
         const fs::path p = pred_as(d, "exr", 0);
         Truncate(p, fs::file_size(p) / 2);
       },
       kEval, "error: .*pred/cam0_000001.exr: .*", "result.json"},
      {"prediction PNG of 0 bytes", {"split", "pred"},
       [=](auto d) {
         Truncate(pred_as(d, "png16", 1000), 0);
         WriteText(d / "pred/pred.json", "{\"kind\": \"metric_depth\", \"scale\": 1000}");
       },
       kEval, "error: .*pred/cam0_000001.png: depth file is empty \\(0 bytes\\)", "result.json"},
      {"prediction PNG truncated", {"split", "pred"},
       [=](auto d) {
         const fs::path p = pred_as(d, "png16", 1000);
         Truncate(p, fs::file_size(p) / 2);
         WriteText(d / "pred/pred.json", "{\"kind\": \"metric_depth\", \"scale\": 1000}");
       },
       kEval, "error: .*pred/cam0_000001.png: .*", "result.json"},
      {"prediction .npy truncated", {"split", "pred"},
       [=](auto d) {
         const fs::path p = pred_as(d, "npy", 0);
         Truncate(p, fs::file_size(p) - 10);
       },
       kEval, "error: .*pred/cam0_000001.npy: .*", "result.json"},
      {"colour PNG of 0 bytes", {"split"}, [=](auto d) { Truncate(rgb(d), 0); }, kPack,
       "error: .*split/rgb/cam0_000001.png: .*", "pack"},
      {"colour PNG truncated", {"split"}, [=](auto d) { Truncate(rgb(d), 200); }, kPack,
       "error: .*split/rgb/cam0_000001.png: .*", "pack"},
      {"LiDAR PCD of 0 bytes", {"kapture"},
       [=](auto d) {
         for (const fs::path& p : first_pcd(d)) Truncate(p, 0);
       },
       kIngestKapture, "error: .*\\.pcd: point cloud file is empty \\(0 bytes\\).*", "out"},
      {"LiDAR PCD truncated", {"kapture"},
       [=](auto d) {
         for (const fs::path& p : first_pcd(d)) Truncate(p, 1000);
       },
       kIngestKapture, "error: .*\\.pcd: .*", "out"},
      {"PCD header disagrees with the file size", {"kapture"},
       [=](auto d) {
         for (const fs::path& p : first_pcd(d)) {
           std::string text = ReadFileToString(p);
           const size_t at = text.find("\nPOINTS ");
           const size_t end = text.find('\n', at + 1);
           const std::string n = text.substr(at + 8, end - at - 8);
           const std::string bigger = std::to_string(std::stoll(n) + 10);
           text.replace(at + 8, end - at - 8, bigger);
           const size_t w = text.find("\nWIDTH ");
           text.replace(w + 7, text.find('\n', w + 1) - w - 7, bigger);
           WriteText(p, text);
         }
       },
       kIngestKapture, "error: .*\\.pcd: .*header.*", "out"},
      // timestamps and ids
      {"TUM rgb.txt with unsorted timestamps", {"tum"},
       [](auto d) {
         std::vector<std::string> lines = ReadLines(d / "tum/rgb.txt");
         std::swap(lines[lines.size() - 1], lines[lines.size() - 2]);
         WriteText(d / "tum/rgb.txt", Join(lines, "\n") + "\n");
       },
       kIngestTum, "error: .*tum/rgb.txt:[0-9]+: .*", "out"},
      {"TUM depth.txt with a duplicate timestamp", {"tum"},
       [](auto d) {
         std::vector<std::string> lines = ReadLines(d / "tum/depth.txt");
         lines.push_back(lines.back());
         WriteText(d / "tum/depth.txt", Join(lines, "\n") + "\n");
       },
       kIngestTum, "error: .*tum/depth.txt:[0-9]+: .*", "out"},
      {"TUM groundtruth.txt with a zero quaternion", {"tum"},
       [](auto d) {
         std::vector<std::string> lines = ReadLines(d / "tum/groundtruth.txt");
         for (std::string& line : lines) {
           if (line.empty() || line[0] == '#') continue;
           std::vector<std::string> v = SplitAndTrim(line, ' ');
           v[4] = v[5] = v[6] = v[7] = "0";
           line = Join(v, " ");
           break;
         }
         WriteText(d / "tum/groundtruth.txt", Join(lines, "\n") + "\n");
       },
       kIngestTum, "error: .*tum/groundtruth.txt:[0-9]+: .*quaternion.*", "out"},
      {"TUM depth PNG truncated", {"tum"},
       [](auto d) {
         for (const fs::path& p : FilesWithExtension(d / "tum/depth", ".png")) Truncate(p, 100);
       },
       kIngestTum, "error: .*tum/depth/.*\\.png: .*", "out"},
      {"kapture record naming a missing sensor", {"kapture"},
       [=](auto d) { ReplaceInFile(sensors(d) / "records_camera.txt", ", cam0,", ", cam9,"); },
       kIngestKapture, "error: .*records_camera.txt:[0-9]+: .*cam9.*", "out"},
      {"COLMAP cameras.bin with a count past the end of the file", {"kapture"},
       [](auto d) {
         // A reused model (--colmap-model) whose cameras.bin claims 10^6 cameras in 8 bytes.
         fs::create_directories(d / "model");
         const uint64_t count = 1000000;
         WriteText(d / "model/cameras.bin",
                   std::string(reinterpret_cast<const char*>(&count), sizeof(count)));
         WriteText(d / "model/images.bin", std::string(8, '\0'));
         WriteText(d / "model/points3D.bin", std::string(8, '\0'));
       },
       {"ingest", "kapture", "--input", "{dir}/kapture", "--out", "{dir}/out", "--sparse-source",
        "colmap", "--colmap-model", "{dir}/model", "--quiet"},
       "error: .*cameras.bin: count 1000000 at byte 8 exceeds the file size", "out"},
      {"kapture rig that refers to itself", {"kapture"},
       [=](auto d) {
         std::string text = ReadFileToString(sensors(d) / "rigs.txt");
         const std::vector<std::string> lines = ReadLines(sensors(d) / "rigs.txt");
         for (const std::string& line : lines) {
           if (line.empty() || line[0] == '#') continue;
           const std::string rig = SplitAndTrim(line, ',')[0];
           text += rig + ", " + rig + ", 1, 0, 0, 0, 0, 0, 0\n";
           break;
         }
         WriteText(sensors(d) / "rigs.txt", text);
       },
       kIngestKapture, "error: .*rigs.txt:[0-9]+: .*", "out"},
      {"kapture trajectory with a zero quaternion", {"kapture"},
       [=](auto d) {
         std::vector<std::string> lines = ReadLines(sensors(d) / "trajectories.txt");
         for (std::string& line : lines) {
           if (line.empty() || line[0] == '#') continue;
           std::vector<std::string> v = SplitAndTrim(line, ',');
           v[2] = v[3] = v[4] = v[5] = "0";
           line = Join(v, ", ");
           break;
         }
         WriteText(sensors(d) / "trajectories.txt", Join(lines, "\n") + "\n");
       },
       kIngestKapture, "error: .*trajectories.txt:[0-9]+: .*quaternion.*", "out"},
      {"kapture sensors.txt missing", {"kapture"},
       [=](auto d) { fs::remove(sensors(d) / "sensors.txt"); }, kIngestKapture,
       "error: .*sensors.txt.*", "out"},
      {"kapture records_camera.txt row too short", {"kapture"},
       [=](auto d) { WriteText(sensors(d) / "records_camera.txt", "# kapture format: 1.1\n1600000000000000, cam0\n"); },
       kIngestKapture, "error: .*records_camera.txt:2: .*", "out"},
      {"split with duplicate frame ids", {"split", "pred"},
       [](auto d) {
         const std::vector<std::string> lines = ReadLines(d / "split/frames.jsonl");
         WriteText(d / "split/frames.jsonl", ReadFileToString(d / "split/frames.jsonl") + lines[0] + "\n");
       },
       kEval, "error: .*split/frames.jsonl: duplicate frame id 'cam0_000000' \\(records 1 and 5\\)", "result.json"},
      {"split with duplicate frame ids (pack)", {"split"},
       [](auto d) {
         const std::vector<std::string> lines = ReadLines(d / "split/frames.jsonl");
         WriteText(d / "split/frames.jsonl", ReadFileToString(d / "split/frames.jsonl") + lines[0] + "\n");
       },
       kPack, "error: .*split/frames.jsonl: duplicate frame id 'cam0_000000' \\(records 1 and 5\\)", "pack"},
      {"split with a zero quaternion", {"split", "pred"},
       [](auto d) {
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 1) j["cam_from_world"]["qw"] = j["cam_from_world"]["qx"] =
                           j["cam_from_world"]["qy"] = j["cam_from_world"]["qz"] = 0.0;
         });
       },
       kEval, "error: .*frames.jsonl:2: .*quaternion.*", "result.json"},
      {"split.json missing", {"split", "pred"}, [](auto d) { fs::remove(d / "split/split.json"); },
       kEval, "error: .*split.json.*", "result.json"},
      {"frames.jsonl line is not JSON", {"split", "pred"},
       [](auto d) { WriteText(d / "split/frames.jsonl", ReadFileToString(d / "split/frames.jsonl") + "{\"id\": \n"); },
       kEval, "error: .*frames.jsonl:5: .*", "result.json"},
      // sizes
      {"mask of another size than its image (eval)", {"split", "pred"},
       [=](auto d) {
         WriteInstanceMask(d / "split/mask.png", InstanceMask(32, 24, 1, 0));
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 1) j["mask"] = "mask.png";
         });
       },
       kEval, "error: frame cam0_000001: mask .* is 32x24 but .* 64x48.*", "result.json"},
      {"mask of another size than its image (pack)", {"split"},
       [=](auto d) {
         WriteInstanceMask(d / "split/mask.png", InstanceMask(32, 24, 1, 0));
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 1) j["mask"] = "mask.png";
         });
       },
       kPack, "error: .*(cam0_000001|mask.png).*32x24.*", "pack"},
      {"prediction of another size", {"split", "pred"},
       [=](auto d) { WriteDepth(pred(d), DepthMap(32, 24, 1, 2.0f), DepthEncoding{"tiff", 0.0}); },
       kEval, "error: frame cam0_000001: prediction is 32x24 but ground truth is 64x48.*",
       "result.json"},
      // predictions
      {"prediction NaN only", {"split", "pred"},
       [](auto d) { MapPredictions(d / "pred", [](float) { return std::nanf(""); }); }, kEval,
       "error: .*cam0_00000[0-3].*no finite positive.*", "result.json"},
      {"prediction negative", {"split", "pred"},
       [](auto d) { MapPredictions(d / "pred", [](float v) { return -v - 1.0f; }); }, kEval,
       "error: .*cam0_00000[0-3].*no finite positive.*", "result.json"},
      {"prediction in millimetres", {"split", "pred"},
       [](auto d) { MapPredictions(d / "pred", [](float v) { return v * 1000.0f; }); }, kEval,
       "error: frame cam0_00000[0-3]: .*1000.*millimetres.*--allow-scale.*", "result.json"},
      {"pred.json kind unknown", {"split", "pred"},
       [](auto d) { WriteText(d / "pred/pred.json", "{\"kind\": \"inverse_metres\"}"); }, kEval,
       "error: .*pred/pred.json: unknown prediction kind 'inverse_metres'.*", "result.json"},
      {"pred.json kind missing", {"split", "pred"},
       [](auto d) { WriteText(d / "pred/pred.json", "{\"format\": \"auto\"}"); }, kEval,
       "error: .*pred/pred.json: field 'kind' is missing.*", "result.json"},
      {"pred.json missing", {"split", "pred"}, [](auto d) { fs::remove(d / "pred/pred.json"); },
       kEval, "error: .*pred: prediction folder has no pred.json.*", "result.json"},
      {"pred.json not JSON", {"split", "pred"},
       [](auto d) { WriteText(d / "pred/pred.json", "{\"kind\": "); }, kEval,
       "error: .*pred/pred.json: not valid JSON.*", "result.json"},
      {"stack frame_ids shorter than the stack", {"split", "pred"},
       [=](auto d) { stack(d, "[\"cam0_000000\", \"cam0_000001\"]"); }, eval_stack,
       "error: .*stack.json: frame_ids lists 2 ids but .*stack.npy holds 4 slices", "result.json"},
      {"stack frame_ids longer than the stack", {"split", "pred"},
       [=](auto d) { stack(d, "[\"cam0_000000\", \"cam0_000001\", \"cam0_000002\", \"cam0_000003\", \"x\"]"); },
       eval_stack, "error: .*stack.json: frame_ids lists 5 ids but .*stack.npy holds 4 slices",
       "result.json"},
      {"stack frame_ids missing", {"split", "pred"}, [=](auto d) {
         stack(d, ids4);
         WriteText(d / "pred/stack.json", "{\"kind\": \"metric_depth\"}");
       },
       eval_stack, "error: .*stack.json: .*frame_ids.*", "result.json"},
      {"stack frame_ids repeating an id", {"split", "pred"},
       [=](auto d) { stack(d, "[\"cam0_000000\", \"cam0_000001\", \"cam0_000001\", \"cam0_000003\"]"); },
       eval_stack, "error: .*stack.json: .*cam0_000001.*", "result.json"},
      // structure
      {"frames.jsonl path escaping the split", {"split", "pred"},
       [](auto d) {
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 1) j["gt"] = "../../x.tiff";
         });
       },
       kEval, "error: .*frames.jsonl:2: .*'../../x.tiff'.*outside.*", "result.json"},
      {"frames.jsonl path escaping the split (pack)", {"split"},
       [](auto d) {
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 1) j["rgb"] = "../../x.png";
         });
       },
       kPack, "error: .*frames.jsonl:2: .*'../../x.png'.*outside.*", "pack"},
      {"frames.jsonl absolute path", {"split", "pred"},
       [](auto d) {
         EditFrames(d / "split", [](size_t i, nlohmann::json& j) {
           if (i == 2) j["gt"] = "/etc/passwd";
         });
       },
       kEval, "error: .*frames.jsonl:3: .*'/etc/passwd'.*outside.*", "result.json"},
      {"symlink loop in the kapture input", {"kapture"},
       [=](auto d) {
         fs::create_symlink("loop_b", sensors(d) / "records_data/loop_a");
         fs::create_symlink("loop_a", sensors(d) / "records_data/loop_b");
         std::string text = ReadFileToString(sensors(d) / "records_camera.txt");
         for (size_t at; (at = text.find(" cam0/")) != std::string::npos;) text.replace(at, 6, " loop_a/");
         WriteText(sensors(d) / "records_camera.txt", text);
       },
       kIngestKapture,
       "error: .*kapture: no frame could be ingested \\(0 without pose, 4 with missing images.*",
       "out"},
      {"symlink loop in the prediction folder", {"split", "pred"},
       [=](auto d) {
         fs::remove(pred(d));
         fs::create_symlink(std::string(kFrame) + ".tiff", pred(d));
       },
       kEval, "error: .*pred/cam0_000001.tiff: cannot read \\(Too many levels of symbolic links\\)",
       "result.json"},
      // resources
      {"disk full while packing", {"split"}, [](auto) {}, kPack, "error: .*pack.*: .*", "pack",
       8 * 1024},
      {"disk full while ingesting", {"kapture"}, [](auto) {}, kIngestKapture,
       "error: .*out.*: .*", "out", 4 * 1024},
      {"disk full while evaluating", {"split", "pred"}, [](auto) {}, kEval,
       "error: .*result.json.*: .*", "result.json", 512},
      // a rerun into an existing output
      {"rerun of eval into an existing result with a truncated TIFF", {"split", "pred"},
       [=](auto d) { Truncate(pred(d), 300); }, kEval, "error: .*pred/cam0_000001.tiff: .*",
       "result.json", 0, true},
      {"rerun of pack into an existing pack with a truncated PNG", {"split"},
       [=](auto d) { Truncate(rgb(d), 200); }, kPack, "error: .*split/rgb/cam0_000001.png: .*",
       "pack", 0, true},
      {"rerun of ingest into an existing split with a missing sensor", {"kapture"},
       [=](auto d) { ReplaceInFile(sensors(d) / "records_camera.txt", ", cam0,", ", cam9,"); },
       kIngestKapture, "error: .*records_camera.txt:[0-9]+: .*cam9.*", "out", 0, true},
  };
  (void)any;
  return cases;
}

// Progress lines ("label: 3/4 12.5/s ...") are the only other stderr output allowed.
bool IsProgressLine(const std::string& line) {
  static const std::regex progress("^.+: [0-9]+(/[0-9]+)? .*[0-9.]+/s.*$");
  return std::regex_match(line, progress);
}

TEST_F(BadInputCatalogue, EveryCaseGivesOneErrorLineExitOneAndNoAcceptedOutput) {
  const std::vector<Case> cases = Catalogue();
  EXPECT_GE(cases.size(), 40u);
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    SCOPED_TRACE("case " + std::to_string(i) + ": " + c.name);
    const fs::path dir = CaseDir(c, i);
    const fs::path out = dir / c.out;
    const std::vector<std::string> args = Expand(c.args, dir);
    if (c.existing_out) {
      const RunResult good = RunDnd(args, dir);
      ASSERT_EQ(good.exit_code, 0) << good.err;
      ASSERT_TRUE(fs::exists(out));
    }
    c.damage(dir);
    const std::map<std::string, std::string> before = Snapshot(dir, c.existing_out ? fs::path() : out);
    const RunResult run = RunDnd(args, dir, c.file_size_limit);
    EXPECT_EQ(run.exit_code, 1) << run.err;
    std::vector<std::string> errors, stray;
    for (const std::string& line : SplitAndTrim(run.err, '\n')) {
      if (line.empty()) continue;
      if (line.rfind("error: ", 0) == 0) {
        errors.push_back(line);
      } else if (!IsProgressLine(line)) {
        stray.push_back(line);
      }
    }
    if (errors.size() != 1u) {
      ADD_FAILURE() << errors.size() << " error lines:\n" << run.err;
      continue;
    }
    EXPECT_TRUE(std::regex_match(errors[0], std::regex(c.error))) << errors[0] << "\n  !~ " << c.error;
    EXPECT_TRUE(stray.empty()) << "other output: " << Join(stray, "\n");
    // Nothing that existed before changed (the inputs, and an earlier good output).
    EXPECT_EQ(Snapshot(dir, c.existing_out ? fs::path() : out), before);
    // No new output that validation would accept.
    if (!c.existing_out && fs::exists(out)) {
      const RunResult validate = RunDnd({"validate", out.string()}, dir);
      EXPECT_NE(validate.exit_code, 0) << out << " was left behind and validates";
    }
    if (!HasFailure()) fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace dnd
