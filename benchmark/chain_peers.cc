#include "benchmark/chain_peers.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "benchmark/child_process.h"
#include "benchmark/numpy_side_by_side.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "metrics/prediction.h"
#include "metrics/protocol.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

ChainPeer SkippedPeer(const std::string& name, const std::string& why) {
  ChainPeer peer;
  peer.name = name;
  peer.skipped = why;
  return peer;
}

bool PythonImports(const std::string& python, const std::string& modules) {
  if (access(python.c_str(), X_OK) != 0) return false;
  const fs::path log = fs::temp_directory_path() / ("dnd_chain_import_" + std::to_string(getpid()));
  const ChildUsage usage = RunChildProcess({python, "-c", "import " + modules}, log);
  std::error_code ignored;
  fs::remove(log, ignored);
  return usage.exit_code == 0;
}

// Runs a peer script; throws naming its log when it fails.
void RunScript(const std::vector<std::string>& argv, const fs::path& log) {
  const ChildUsage usage = RunChildProcess(argv, log);
  if (usage.exit_code != 0) {
    Fail("bench chain: peer '", Join(argv, " "), "' failed with exit code ", usage.exit_code,
         " (see ", log.string(), ")");
  }
}

DepthEncoding EncodingOf(const Split& split, const std::string& kind) {
  DepthEncoding encoding;
  encoding.format = "auto";
  const auto it = split.info.encodings.find(kind);
  if (it != split.info.encodings.end()) encoding = it->second;
  return encoding;
}

std::vector<const FrameRecord*> TestFramesWithGt(const Split& split) {
  std::vector<const FrameRecord*> frames;
  for (const FrameRecord& frame : split.frames) {
    if (frame.partition == Partition::kTest && !frame.gt.empty()) frames.push_back(&frame);
  }
  Check(!frames.empty(), split.dir.string(), ": no test frames with ground truth");
  return frames;
}

fs::path SourceFile(const std::string& relative) { return fs::path(DND_SOURCE_DIR) / relative; }

}  // namespace

ChainPeer RunNumpyEvalPeer(const std::string& python, const fs::path& split_dir,
                           const fs::path& pred_path, const fs::path& work) {
  if (!HasNumpy(python)) return SkippedPeer("numpy", python + " cannot import numpy");
  const Split split = ReadSplit(split_dir);
  const PredictionSource pred = PredictionSource::Open(pred_path);
  const DepthEncoding gt_encoding = EncodingOf(split, "gt");
  std::vector<DepthMap> gt, preds;
  std::vector<InstanceMask> masks;
  for (const FrameRecord* frame : TestFramesWithGt(split)) {
    const int w = frame->camera.width, h = frame->camera.height;
    gt.push_back(ReadDepth(split.Resolve(frame->gt), gt_encoding, w, h));
    preds.push_back(pred.Load(frame->id, w, h));
    if (frame->mask.empty()) {
      InstanceMask empty;
      empty.width = w;
      empty.height = h;
      empty.data.assign(static_cast<size_t>(w) * h, 0);
      masks.push_back(std::move(empty));
    } else {
      masks.push_back(ReadInstanceMask(split.Resolve(frame->mask)));
    }
  }
  const ResolvedProtocol protocol =
      ResolveProtocol(ProtocolByName("dnd"), split.info.gt_valid_range_m);
  const NumpyMetricsRun run = RunNumpyMetrics(python, DefaultNumpyScript(), work, gt, preds, masks,
                                              protocol.gt_min_m, protocol.gt_max_m, true, 1);
  ChainPeer peer;
  peer.name = "numpy";
  peer.per_s = run.mpixel_per_s;
  peer.note = StrCat("benchmark/numpy_metrics.py (NumPy ", run.numpy_version, ", 1 thread) on ",
                     gt.size(), " images of ", pred_path.filename().string(),
                     " already in memory: the metric pass only, no file reading or bootstrap");
  return peer;
}

ChainPeer RunPythonIpBasicPeer(const std::string& python, const fs::path& split_dir,
                               const fs::path& dnd_pred, const fs::path& work) {
  if (!PythonImports(python, "numpy, cv2")) {
    return SkippedPeer("python_ip_basic", python + " cannot import numpy and cv2");
  }
  CreateDirectories(work);
  const Split split = ReadSplit(split_dir);
  const DepthEncoding sparse_encoding = EncodingOf(split, "sparse");
  std::vector<DepthMap> sparse;
  std::vector<std::string> ids;
  for (const FrameRecord& frame : split.frames) {
    if (frame.partition != Partition::kTest || frame.sparse.empty()) continue;
    sparse.push_back(ReadDepth(split.Resolve(frame.sparse), sparse_encoding, frame.camera.width,
                               frame.camera.height));
    ids.push_back(frame.id);
  }
  if (sparse.empty()) return SkippedPeer("python_ip_basic", "no test frame has sparse depth");
  WriteDepthStack(work / "sparse.npy", sparse);
  const fs::path result = work / "ip_basic.json";
  RunScript({python, SourceFile("benchmark/ip_basic.py").string(), "--sparse",
             (work / "sparse.npy").string(), "--out", (work / "dense.npy").string(), "--json",
             result.string()},
            work / "ip_basic.log");
  const json j = json::parse(ReadFileToString(result));
  const std::vector<DepthMap> dense = ReadDepthStack(work / "dense.npy");
  Check(dense.size() == sparse.size(), (work / "dense.npy").string(), ": ", dense.size(),
        " images, expected ", sparse.size());
  const PredictionSource ours = PredictionSource::Open(dnd_pred);
  double worst = 0;
  int64_t differing = 0, pixels = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    const DepthMap mine = ours.Load(ids[i], dense[i].width, dense[i].height);
    for (size_t p = 0; p < mine.data.size(); ++p) {
      const double d = std::abs(static_cast<double>(mine.data[p]) - dense[i].data[p]);
      worst = std::max(worst, d);
      differing += d > 1e-4;
      ++pixels;
    }
  }
  ChainPeer peer;
  peer.name = "python_ip_basic";
  peer.per_s = j.at("images_per_s").get<double>();
  peer.note =
      StrCat("benchmark/ip_basic.py (OpenCV ", j.at("opencv").get<std::string>(),
             ") timed around the fills only (no file reading); against dnd's output: ", differing,
             " of ", pixels, " pixels differ by > 1e-4 m, at most ", worst, " m");
  return peer;
}

void RunPytorchPeer(const std::string& python, const std::string& size, int batch, int steps,
                    int threads, const fs::path& work, ChainPeer* train, ChainPeer* infer) {
  if (!PythonImports(python, "torch")) {
    *train = *infer = SkippedPeer("pytorch", python + " cannot import torch");
    return;
  }
  CreateDirectories(work);
  const fs::path result = work / "speed.json";
  RunScript(
      {python, SourceFile("model/bench/speed.py").string(), "--size", size, "--infer-size", size,
       "--batch", std::to_string(batch), "--steps", std::to_string(steps), "--infer-runs", "5",
       "--resnet", "18", "--threads", std::to_string(threads), "--json", result.string()},
      work / "speed.log");
  const json j = json::parse(ReadFileToString(result));
  const std::string version = j.at("torch").get<std::string>();
  train->name = infer->name = "pytorch";
  train->per_s = j.at("train_images_per_s").get<double>();
  train->note = StrCat("model/bench/speed.py (PyTorch ", version, "): the same network, ", steps,
                       " steps of batch ", batch, " at ", size,
                       " on random data with an L1 loss, median step");
  infer->per_s = 1000.0 / j.at("infer_ms_per_image").get<double>();
  infer->note = StrCat("model/bench/speed.py (PyTorch ", version, "): the network alone at ", size,
                       ", batch 1, median of 5 runs");
}

ChainPeer RunPclLidarPeer(const fs::path& synth, const fs::path& work) {
  (void)synth;
  (void)work;
  return SkippedPeer("pcl", "the PCL peer is not written yet");
}

}  // namespace dnd
