#include <cstdio>
#include <filesystem>
#include <optional>
#include <utility>

#include "cli/commands.h"
#include "core_io/image_io.h"
#include "metrics/evaluate.h"
#include "metrics/mask_morphology.h"
#include "metrics/protocol.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

namespace {

// Flags of `dnd eval`; protocol fields left empty / negative keep the protocol's value.
struct EvalCommandOptions {
  std::string split;
  std::string pred;
  std::string out;
  std::string protocol = "dnd";
  std::string name;
  std::string per_image;
  bool allow_missing = false;
  bool allow_scale = false;
  int threads = 0;
  int bootstrap = 1000;
  int64_t seed = 0;
  double gt_min = -1;
  double gt_max = -1;
  bool gt_inclusive = false;
  std::string clip;
  std::string invalid;
  std::string crop;
  std::string sq_rel;
  std::string rmse_log;
  std::string resize;
  std::string alignment;
  int64_t min_person_pixels = -1;
  std::string depth_bins = "0,5,10,20";
  std::string mask_morph;
  bool timings = false;

  void Check() const {
    dnd::Check(!split.empty() && !pred.empty() && !out.empty(),
               "--split, --pred and --out are required");
    dnd::Check(bootstrap >= 0, "--bootstrap must be >= 0");
    dnd::Check(seed >= 0, "--seed must be >= 0");
  }

  EvaluateOptions ToEvaluateOptions() const {
    EvaluateOptions options;
    options.protocol = ProtocolByName(protocol);
    EvalProtocol& p = options.protocol;
    if (gt_min >= 0) p.gt_min_m = gt_min;
    if (gt_max >= 0) p.gt_max_m = gt_max;
    if (gt_inclusive) p.gt_bounds_inclusive = true;
    if (!clip.empty()) p.clip = clip;
    if (!invalid.empty()) p.invalid_prediction = invalid;
    if (!crop.empty()) p.crop = crop;
    if (!sq_rel.empty()) p.sq_rel = sq_rel;
    if (!rmse_log.empty()) p.rmse_log = rmse_log;
    if (!resize.empty()) p.resize = resize;
    if (!alignment.empty()) p.alignment = alignment;
    if (min_person_pixels >= 0) p.min_person_pixels = min_person_pixels;
    options.method_name = name;
    options.allow_missing = allow_missing;
    options.allow_scale = allow_scale;
    options.threads = threads;
    options.bootstrap.samples = bootstrap;
    options.bootstrap.seed = static_cast<uint64_t>(seed);
    options.depth_bin_edges_m.clear();
    for (const std::string& part : SplitAndTrim(depth_bins, ',')) {
      const std::optional<double> edge = ParseDouble(part);
      dnd::Check(edge.has_value(), "--depth-bins: '", part, "' is not a number");
      options.depth_bin_edges_m.push_back(*edge);
    }
    options.Check();
    return options;
  }
};

namespace fs = std::filesystem;

// A folder that is removed with everything in it when it goes out of scope.
class RemovedOnExit {
 public:
  explicit RemovedOnExit(fs::path dir) : dir_(std::move(dir)) {}
  ~RemovedOnExit() {
    std::error_code error;
    fs::remove_all(dir_, error);
  }
  RemovedOnExit(const RemovedOnExit&) = delete;
  RemovedOnExit& operator=(const RemovedOnExit&) = delete;

 private:
  fs::path dir_;
};

// Evaluates with every test frame's person mask eroded or dilated as `morph_text` says: the
// changed masks are written to `masks_dir` and the in-memory split points at them (the split
// on disk is never rewritten).
EvaluationResult EvaluateWithMorphedMasks(const std::string& split_dir, const std::string& pred,
                                          const std::string& morph_text, const fs::path& masks_dir,
                                          const EvaluateOptions& options) {
  const MaskMorphology morphology = ParseMaskMorphology(morph_text);
  Split split = ReadSplit(split_dir);
  CheckUniqueFrameIds(split);
  CreateDirectories(masks_dir);
  for (FrameRecord& frame : split.frames) {
    if (frame.partition != Partition::kTest || frame.mask.empty()) continue;
    const fs::path morphed = fs::absolute(masks_dir / (frame.id + ".png"));
    WriteInstanceMask(morphed, MorphMask(ReadInstanceMask(split.Resolve(frame.mask)), morphology));
    frame.mask = morphed.string();
  }
  return Evaluate(split, PredictionSource::Open(pred), options);
}

}  // namespace

int RunEvalCommand(const CommandArgs& args) {
  EvalCommandOptions o;
  OptionParser parser(
      "dnd eval --split SPLIT --pred PRED --out RESULT.json [--protocol dnd] [--name METHOD] "
      "[--per-image FILE.csv]",
      "Evaluate predictions (a folder of depth files named by frame id with pred.json, or an "
      "(N, H, W) .npy with its frame_ids) on the test frames of a split, in the regions F "
      "(people), B and F+B; print the paper's table and every convention.");
  parser.AddString("split", &o.split, "The split folder.", true);
  parser.AddString("pred", &o.pred,
                   "Prediction folder (depth files, or pred.json naming a stack in `file`) or "
                   "(N, H, W) .npy stack.",
                   true);
  parser.AddString("out", &o.out, "RESULT.json to write.", true);
  parser.AddChoice("protocol", &o.protocol, SplitAndTrim(ProtocolNames(), ','),
                   "Named conventions (the overrides below change single ones).");
  parser.AddString("name", &o.name, "Method name for the table (empty: pred.json's method).");
  parser.AddString("per-image", &o.per_image, "Also write per-image, per-region metrics as CSV.");
  parser.AddFlag("allow-missing", &o.allow_missing,
                 "Evaluate the frames with predictions and count the missing ones.");
  parser.AddFlag("allow-scale", &o.allow_scale,
                 "Score a metric prediction ~1000x the ground truth instead of refusing it as "
                 "millimetres.");
  parser.AddInt("threads", &o.threads, "Threads over images (0: all cores).");
  parser.AddInt("bootstrap", &o.bootstrap, "Bootstrap resamples for 95 % intervals.");
  parser.AddInt("seed", &o.seed, "Bootstrap seed.");
  parser.AddDouble("gt-min", &o.gt_min,
                   "Override: ground truth valid above this (m; -1: the protocol's).");
  parser.AddDouble("gt-max", &o.gt_max,
                   "Override: ground truth valid below this (m; -1: the protocol's).");
  parser.AddFlag("gt-inclusive", &o.gt_inclusive, "Override: range bounds are valid values.");
  parser.AddChoice("clip", &o.clip, {"none", "gt_range"}, "Override: clip predictions.");
  parser.AddChoice("invalid", &o.invalid, {"clamp", "exclude", "error"},
                   "Override: what NaN/inf/<=0 predictions do.");
  parser.AddChoice("crop", &o.crop, {"none", "eigen_matlab", "eigen_py", "garg"},
                   "Override: the evaluation crop.");
  parser.AddChoice("sq-rel", &o.sq_rel, {"over_gt", "over_gt_squared"},
                   "Override: the Sq Rel denominator.");
  parser.AddChoice("rmse-log", &o.rmse_log, {"ln", "log10", "abs_log10"},
                   "Override: what RMSE log reports (ln: sqrt(mean(ln^2)), log10: "
                   "sqrt(mean(log10^2)), abs_log10: mean(|log10|)).");
  parser.AddChoice("resize", &o.resize, {"none", "nearest", "bilinear"},
                   "Override: predictions of another size (none: an error).");
  parser.AddChoice("alignment", &o.alignment, {"auto", "none", "median", "lsq", "lsq_inverse"},
                   "Override: scale alignment of the predictions.");
  parser.AddInt("min-person-pixels", &o.min_person_pixels,
                "Override: valid person pixels an image needs to enter F (-1: the protocol's).");
  parser.AddString("depth-bins", &o.depth_bins,
                   "Lower edges of the ground-truth depth bins in metres (last bin open) for the "
                   "per-bin metrics in RESULT.json; empty: none.");
  parser.AddString("mask-morph", &o.mask_morph,
                   "Erode or dilate every test frame's person mask before evaluating "
                   "(erode:R | dilate:R, R pixels, square window; metrics/mask_morphology.h): how "
                   "much F depends on mask quality.");
  parser.AddFlag("timings", &o.timings,
                 "Print the CPU seconds of each phase (reading, kernel, bootstrap, JSON writing).");
  if (!parser.Parse(args)) return 0;
  o.Check();
  EvaluateOptions options = o.ToEvaluateOptions();
  EvalPhaseTimes times;
  if (o.timings) options.phase_times = &times;
  EvaluationResult result;
  if (o.mask_morph.empty()) {
    result = Evaluate(o.split, o.pred, options);
  } else {
    const fs::path masks_dir = TemporarySiblingPath(fs::absolute(o.out).string() + ".masks");
    RemovedOnExit remove_masks(masks_dir);
    result = EvaluateWithMorphedMasks(o.split, o.pred, o.mask_morph, masks_dir, options);
  }
  const double write_start = ThreadCpuSeconds();
  WriteResult(o.out, result);
  if (!o.per_image.empty()) WritePerImageCsv(o.per_image, result);
  const double write_s = ThreadCpuSeconds() - write_start;
  std::printf("%s", FormatTable({result}).c_str());
  if (o.timings) {
    std::printf("%s  %-26s %8.4f s\n", times.ToText().c_str(), "write RESULT.json (+ CSV)",
                write_s);
  }
  std::printf("wrote %s%s%s\n", o.out.c_str(), o.per_image.empty() ? "" : " and ",
              o.per_image.c_str());
  return 0;
}

}  // namespace dnd
