#include "core_io/split_validation.h"

#include <cmath>
#include <set>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

ValidationOptions ValidationOptions::FromRequireList(const std::string& list) {
  ValidationOptions options;
  if (Trim(list).empty()) return options;
  for (const std::string& item : SplitAndTrim(list, ',')) {
    if (item == "gt") {
      options.require_gt = true;
    } else if (item == "sparse") {
      options.require_sparse = true;
    } else if (item == "mask") {
      options.require_mask = true;
    } else if (item == "pose") {
      options.require_pose = true;
    } else {
      Fail("--require: unknown item '", item, "' (expected gt, sparse, mask, pose)");
    }
  }
  return options;
}

namespace {

class Checker {
 public:
  Checker(const Split& split, std::vector<ValidationProblem>* problems)
      : split_(split), problems_(problems) {}

  void Add(const std::string& where, const std::string& message) {
    problems_->push_back({where, message});
  }

  void CheckDepthFile(const FrameRecord& frame, const std::string& kind,
                      const std::string& relative, bool check_pixels) {
    const fs::path path = split_.Resolve(relative);
    DepthEncoding encoding;
    const auto it = split_.info.encodings.find(kind);
    if (it != split_.info.encodings.end()) {
      encoding = it->second;
    } else {
      encoding.format = "auto";
    }
    try {
      if (encoding.format == "auto") encoding.format = DepthFormatFromPath(path);
      if (encoding.format == "png16" && encoding.scale <= 0) {
        Add(frame.id, StrCat(kind, ": png16 encoding without a scale in split.json"));
        return;
      }
      if (!check_pixels) {
        if (FileSizeOrMinusOne(path) <= 0)
          Add(frame.id, StrCat(kind, ": ", path.string(), ": missing or empty"));
        return;
      }
      const DepthMap depth = ReadDepth(path, encoding, frame.camera.width, frame.camera.height);
      int64_t bad = 0, negative = 0;
      for (float d : depth.data) {
        if (!std::isfinite(d))
          ++bad;
        else if (d < 0)
          ++negative;
      }
      if (bad > 0) Add(frame.id, StrCat(kind, ": ", bad, " NaN or infinite depth value(s)"));
      if (negative > 0) Add(frame.id, StrCat(kind, ": ", negative, " negative depth value(s)"));
    } catch (const Error& error) {
      Add(frame.id, StrCat(kind, ": ", error.what()));
    }
  }

  void CheckImageSize(const FrameRecord& frame, const std::string& kind,
                      const std::string& relative, bool check_pixels) {
    const fs::path path = split_.Resolve(relative);
    try {
      int width = 0, height = 0;
      if (kind == "mask" && check_pixels) {
        const InstanceMask mask = ReadInstanceMask(path);
        width = mask.width;
        height = mask.height;
      } else if (kind == "rgb" && check_pixels) {
        const RgbImage image = ReadRgb(path);
        width = image.width;
        height = image.height;
      } else {
        std::tie(width, height) = ReadImageSize(path);
      }
      if (width != frame.camera.width || height != frame.camera.height) {
        Add(frame.id, StrCat(kind, ": ", path.string(), " is ", width, "x", height,
                             " but the camera is ", frame.camera.width, "x", frame.camera.height));
      }
    } catch (const Error& error) {
      Add(frame.id, StrCat(kind, ": ", error.what()));
    }
  }

 private:
  const Split& split_;
  std::vector<ValidationProblem>* problems_;
};

}  // namespace

std::vector<ValidationProblem> ValidateSplit(const fs::path& dir,
                                             const ValidationOptions& options) {
  std::vector<ValidationProblem> problems;
  fs::path normal = dir.lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();  // "dir/"
  if (IsTemporaryName(normal.filename().string())) {
    problems.push_back({"split", dir.string() + ": a temporary folder (*.tmp-PID-T-N) of a write "
                                                "that may not have finished, never an output"});
    return problems;
  }
  Split split;
  try {
    split = ReadSplit(dir);
  } catch (const Error& error) {
    problems.push_back({"split", error.what()});
    return problems;
  }
  Checker checker(split, &problems);
  if (split.info.frame_count != static_cast<int64_t>(split.frames.size())) {
    checker.Add("split", StrCat("split.json says frame_count ", split.info.frame_count,
                                " but frames.jsonl has ", split.frames.size(), " frames"));
  }
  if (split.frames.empty()) checker.Add("split", "frames.jsonl holds no frame");
  std::set<std::string> ids;
  for (const FrameRecord& frame : split.frames) {
    if (!ids.insert(frame.id).second) checker.Add(frame.id, "duplicate frame id");
    if (!IsFileNameSafe(frame.id)) checker.Add(frame.id, "id is not file-name safe");
  }
  Progress progress("validate", static_cast<int64_t>(split.frames.size()));
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    const bool centre = frame.partition != Partition::kContext;
    if (frame.partition == Partition::kContext && !frame.context_of) {
      checker.Add(frame.id, "context frame without 'context_of'");
    }
    if (frame.context_of == Partition::kContext) {
      checker.Add(frame.id, "'context_of' must be train or test");
    }
    if (frame.read_quaternion_norm_error > kMaxQuaternionNormError) {
      checker.Add(frame.id, StrCat("cam_from_world quaternion is not unit (norm error ",
                                   frame.read_quaternion_norm_error, ")"));
    }
    if (options.require_pose && !frame.cam_from_world) checker.Add(frame.id, "no pose");
    if (centre && options.require_gt && frame.gt.empty()) checker.Add(frame.id, "no gt");
    if (centre && options.require_sparse && frame.sparse.empty()) {
      checker.Add(frame.id, "no sparse");
    }
    if (centre && options.require_mask && frame.mask.empty()) checker.Add(frame.id, "no mask");
    checker.CheckImageSize(frame, "rgb", frame.rgb, options.check_pixels);
    if (!frame.mask.empty())
      checker.CheckImageSize(frame, "mask", frame.mask, options.check_pixels);
    if (!frame.sparse.empty()) {
      checker.CheckDepthFile(frame, "sparse", frame.sparse, options.check_pixels);
    }
    if (!frame.gt.empty()) checker.CheckDepthFile(frame, "gt", frame.gt, options.check_pixels);
    if (!frame.gt_confidence.empty()) {
      checker.CheckDepthFile(frame, "gt_confidence", frame.gt_confidence, options.check_pixels);
    }
    if (!frame.gt_reason.empty()) {
      checker.CheckImageSize(frame, "gt_reason", frame.gt_reason, options.check_pixels);
    }
    for (const auto& [name, path] : frame.sparse_variants) {
      if (split.info.sparse_variants.count(name) == 0) {
        checker.Add(frame.id, StrCat("sparse variant '", name, "' is not described in split.json"));
      }
      checker.CheckDepthFile(frame, name, path, options.check_pixels);
    }
    for (const std::string& neighbor : frame.neighbors) {
      const int64_t k = split.FindFrame(neighbor);
      if (k < 0) {
        checker.Add(frame.id, StrCat("neighbour '", neighbor, "' is not in the split"));
        continue;
      }
      const FrameRecord& other = split.frames[static_cast<size_t>(k)];
      if (other.sequence != frame.sequence) {
        checker.Add(frame.id, StrCat("neighbour '", neighbor, "' is in another sequence"));
      }
      if (split.info.max_neighbor_dt_ns && frame.timestamp_ns && other.timestamp_ns &&
          std::llabs(*other.timestamp_ns - *frame.timestamp_ns) > *split.info.max_neighbor_dt_ns) {
        checker.Add(frame.id, StrCat("neighbour '", neighbor, "' is further than ",
                                     "max_neighbor_dt_ns away"));
      }
      if (frame.partition == Partition::kTrain && other.partition == Partition::kContext &&
          other.context_of == Partition::kTest) {
        checker.Add(frame.id,
                    StrCat("train frame uses test-derived context frame '", neighbor, "'"));
      }
    }
    progress.Advance();
  }
  progress.Finish();
  return problems;
}

}  // namespace dnd
