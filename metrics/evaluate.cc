#include "metrics/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "metrics/depth_bins.h"
#include "metrics/prediction_checks.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

DepthMap ResizeDepth(DepthMap& depth, int width, int height, const std::string& mode) {
  cv::Mat resized;
  cv::resize(AsCvMat(depth), resized, cv::Size(width, height), 0, 0,
             mode == "nearest" ? cv::INTER_NEAREST_EXACT : cv::INTER_LINEAR);
  return DepthFromCvMat(resized);
}

// Reads the ground truth of `frame` (test frames with a ground-truth file) into `*gt`, reusing
// its buffer.
void ReadFrameGroundTruthInto(const Split& split, const FrameRecord& frame, DepthMap* gt) {
  DepthEncoding gt_encoding;
  gt_encoding.format = "auto";
  auto it = split.info.encodings.find("gt");
  if (it != split.info.encodings.end()) gt_encoding = it->second;
  ReadDepthInto(split.Resolve(frame.gt), gt_encoding, frame.camera.width, frame.camera.height, gt);
}

// Reads the instance mask of `frame` into `*mask`, reusing its buffer, and checks that it has
// the size of its ground truth `gt`.
void ReadFrameMaskInto(const Split& split, const FrameRecord& frame, const DepthMap& gt,
                       InstanceMask* mask) {
  ReadInstanceMaskInto(split.Resolve(frame.mask), mask);
  if (mask->width != gt.width || mask->height != gt.height) {
    Fail("frame ", frame.id, ": mask ", frame.mask, " is ", mask->width, "x", mask->height,
         " but ground truth is ", gt.width, "x", gt.height);
  }
}

// The buffers one image is read into.
struct FrameBuffers {
  DepthMap gt;
  DepthMap pred;
  InstanceMask mask;
};

// Frame buffers for the worker threads of one Evaluate() call, handed from image to image, so
// that a split of same-sized images is read without allocating (and zeroing and faulting in)
// three images' memory per image.
class FrameBufferPool {
 public:
  // Returns a free set of buffers (a new one when none is free).
  std::unique_ptr<FrameBuffers> Take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<FrameBuffers>();
    std::unique_ptr<FrameBuffers> buffers = std::move(free_.back());
    free_.pop_back();
    return buffers;
  }
  // Puts `buffers` back for the next image.
  void Give(std::unique_ptr<FrameBuffers> buffers) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(buffers));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<FrameBuffers>> free_;
};

// The indices of the frames Evaluate() scores when they have a prediction: test frames with
// a ground-truth file.
std::vector<size_t> EvaluatedFrames(const Split& split) {
  std::vector<size_t> indices;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    if (frame.partition == Partition::kTest && !frame.gt.empty()) indices.push_back(i);
  }
  return indices;
}

// Evaluates frame `frame_index` of `split` (thread-safe for distinct `buffers`); its ground
// truth and mask come from `cache` unless null, else are read into `buffers`, as the
// prediction always is.
ImageResult EvaluateFrame(const Split& split, size_t frame_index, const EvalGroundTruth* cache,
                          const PredictionSource& pred, const ResolvedProtocol& protocol,
                          AlignmentMode mode, const std::vector<double>& bin_edges_m,
                          bool allow_scale, FrameBuffers* buffers, bool* resized,
                          EvalPhaseTimes* times) {
  const FrameRecord& frame = split.frames[frame_index];
  ImageResult image;
  double clock = ThreadCpuSeconds();
  // Adds the CPU seconds since the last call to `*phase`.
  auto lap = [&clock](double* phase) {
    const double now = ThreadCpuSeconds();
    *phase += now - clock;
    clock = now;
  };
  image.frame_id = frame.id;
  // The ground truth and mask: from `cache` (decoded beforehand) or read here.
  const DepthMap* gt_ptr = &buffers->gt;
  const InstanceMask* mask_ptr = nullptr;
  if (cache != nullptr) {
    gt_ptr = &cache->depth[frame_index];
    if (!frame.mask.empty()) mask_ptr = &cache->mask[frame_index];
  } else {
    ReadFrameGroundTruthInto(split, frame, &buffers->gt);
    lap(&times->read_gt_s);
    if (!frame.mask.empty()) {
      ReadFrameMaskInto(split, frame, buffers->gt, &buffers->mask);
      mask_ptr = &buffers->mask;
    }
    lap(&times->read_mask_s);
  }
  const DepthMap& gt = *gt_ptr;
  image.has_mask = mask_ptr != nullptr;
  DepthMap& depth = buffers->pred;
  pred.LoadInto(frame.id, gt.width, gt.height, &depth);
  *resized = false;
  if (depth.width != gt.width || depth.height != gt.height) {
    if (protocol.protocol.resize == "none") {
      Fail("frame ", frame.id, ": prediction is ", depth.width, "x", depth.height,
           " but ground truth is ", gt.width, "x", gt.height,
           " (pass --resize nearest or --resize bilinear to resample predictions)");
    }
    depth = ResizeDepth(depth, gt.width, gt.height, protocol.protocol.resize);
    *resized = true;
  }
  CheckPredictionHasValues(depth, frame.id);
  if (pred.info().kind == PredictionKind::kMetricDepth && mode == AlignmentMode::kNone &&
      !allow_scale) {
    CheckMetricPredictionUnits(depth, gt, frame.id);
  }
  lap(&times->read_pred_s);
  const KernelOptions kernel = MakeKernelOptions(protocol, gt.width, gt.height);
  image.alignment = AlignPrediction(&depth, gt, pred.info().kind, mode, kernel);
  // The depth bins in the same pass when the fused kernel holds them (bit for bit the same).
  const bool fused_bins =
      !bin_edges_m.empty() && bin_edges_m.size() <= static_cast<size_t>(kMaxFusedDepthBins);
  std::vector<ImageSums> bin_sums;
  const uint16_t* mask_data = image.has_mask ? mask_ptr->data.data() : nullptr;
  const ImageSums sums =
      fused_bins ? AccumulateImageWithBins(depth.data.data(), gt.data.data(), mask_data, gt.width,
                                           gt.height, kernel, bin_edges_m, &bin_sums)
                 : AccumulateImage(depth.data.data(), gt.data.data(), mask_data, gt.width,
                                   gt.height, kernel);
  image.pred_nan = sums.pred_nan;
  image.pred_inf = sums.pred_inf;
  image.pred_nonpositive = sums.pred_nonpositive;
  if (protocol.protocol.invalid_prediction == "error" &&
      sums.pred_nan + sums.pred_inf + sums.pred_nonpositive > 0) {
    Fail("frame ", frame.id, ": prediction has ", sums.pred_nan, " NaN, ", sums.pred_inf,
         " inf and ", sums.pred_nonpositive,
         " non-positive values at valid ground-truth pixels (protocol invalid_prediction = "
         "error; use clamp or exclude)");
  }
  image.sums[kRegionF] = sums.f;
  image.sums[kRegionB] = sums.b;
  image.sums[kRegionFB] = sums.f;
  image.sums[kRegionFB].Add(sums.b);
  const SqRelVariant variant = SqRelVariantOf(protocol.protocol);
  const RmseLogVariant rmse_log = RmseLogVariantOf(protocol.protocol);
  for (int r = 0; r < kNumRegions; ++r) {
    image.metrics[r] = FinalizeMetrics(image.sums[r], variant, rmse_log);
  }
  lap(&times->kernel_s);
  if (fused_bins) {
    image.depth_bins = DepthBinMetricsFromSums(bin_sums, variant, rmse_log);
  } else if (!bin_edges_m.empty()) {
    image.depth_bins =
        ComputeDepthBinMetrics(depth, gt, mask_data, kernel, bin_edges_m, variant, rmse_log);
  }
  lap(&times->depth_bins_s);
  ++times->images;
  times->pixels += static_cast<int64_t>(gt.width) * gt.height;
  const EvalProtocol& p = protocol.protocol;
  image.in_average[kRegionFB] = image.sums[kRegionFB].n >= p.min_valid_pixels;
  image.in_average[kRegionF] = image.has_mask && image.sums[kRegionF].n >= p.min_person_pixels;
  image.in_average[kRegionB] = image.has_mask && image.sums[kRegionB].n >= p.min_valid_pixels;
  return image;
}

std::string ListIds(const std::vector<std::string>& ids, size_t limit) {
  std::vector<std::string> shown(ids.begin(), ids.begin() + std::min(limit, ids.size()));
  std::string text = Join(shown, ", ");
  if (ids.size() > limit) text += StrCat(", ... and ", ids.size() - limit, " more");
  return text;
}

}  // namespace

void EvaluateOptions::Check() const {
  protocol.Check();
  CheckDepthBinEdges(depth_bin_edges_m);
  dnd::Check(threads >= 0, "--threads must be >= 0, got ", threads);
  dnd::Check(bootstrap.samples >= 0, "--bootstrap must be >= 0, got ", bootstrap.samples);
  dnd::Check(bootstrap.confidence > 0 && bootstrap.confidence < 1,
             "bootstrap confidence must be in (0, 1), got ", bootstrap.confidence);
}

EvalGroundTruth EvalGroundTruth::Read(Split split, int threads) {
  EvalGroundTruth out;
  out.split_hash = fs::exists(split.dir / "frames.jsonl") ? SplitHash(split.dir) : "";
  out.depth.resize(split.frames.size());
  out.mask.resize(split.frames.size());
  const std::vector<size_t> indices = EvaluatedFrames(split);
  ParallelFor(indices.size(), threads, [&](size_t k) {
    const size_t i = indices[k];
    const FrameRecord& frame = split.frames[i];
    ReadFrameGroundTruthInto(split, frame, &out.depth[i]);
    if (!frame.mask.empty()) ReadFrameMaskInto(split, frame, out.depth[i], &out.mask[i]);
  });
  out.split = std::move(split);
  return out;
}

size_t EvalGroundTruth::NumFrames() const {
  size_t n = 0;
  for (const DepthMap& gt : depth) n += gt.data.empty() ? 0 : 1;
  return n;
}

namespace {

// Evaluate() on `split`'s files, or on `cache` (its split) unless null.
EvaluationResult EvaluateSplit(const Split& split, const EvalGroundTruth* cache,
                               const PredictionSource& pred, const EvaluateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const double setup_clock = ThreadCpuSeconds();
  options.Check();
  EvaluationResult result;
  result.split_path = split.dir.string();
  if (cache != nullptr) {
    result.split_hash = cache->split_hash;
  } else {
    result.split_hash = fs::exists(split.dir / "frames.jsonl") ? SplitHash(split.dir) : "";
  }
  result.dataset = split.info.dataset;
  result.prediction_path = pred.path().string();
  result.prediction_kind = PredictionKindName(pred.info().kind);
  result.protocol = ResolveProtocol(options.protocol, split.info.gt_valid_range_m);
  result.bootstrap = options.bootstrap;
  result.depth_bin_edges_m = options.depth_bin_edges_m;
  const AlignmentMode mode = ResolveAlignmentMode(options.protocol.alignment, pred.info().kind);
  result.alignment = AlignmentModeName(mode);
  result.method = options.method_name;
  if (result.method.empty()) result.method = pred.info().method;
  if (result.method.empty()) {
    fs::path p = pred.path();
    if (p.filename().empty()) p = p.parent_path();
    result.method = fs::is_directory(p) ? p.filename().string() : p.stem().string();
  }

  if (!pred.info().split_hash.empty() && pred.info().split_hash != result.split_hash) {
    result.notes.push_back(StrCat("predictions were made for split ",
                                  pred.info().split_hash.substr(0, 12), "..., evaluated on ",
                                  result.split_hash.substr(0, 12), "...: matched by frame id"));
  }
  // Test frames, matched by id.
  std::vector<size_t> todo;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    if (frame.partition != Partition::kTest) continue;
    ++result.counts.test_frames;
    if (frame.gt.empty()) {
      result.no_ground_truth_ids.push_back(frame.id);
      continue;
    }
    if (!pred.Has(frame.id)) {
      result.missing_frame_ids.push_back(frame.id);
      continue;
    }
    todo.push_back(i);
  }
  result.counts.no_ground_truth = static_cast<int64_t>(result.no_ground_truth_ids.size());
  result.counts.missing_predictions = static_cast<int64_t>(result.missing_frame_ids.size());
  if (!result.missing_frame_ids.empty() && !options.allow_missing) {
    Fail(pred.path().string(), ": no prediction for ", result.missing_frame_ids.size(), " of ",
         result.counts.test_frames, " test frames of ", split.dir.string(), ": ",
         ListIds(result.missing_frame_ids, 20), " (pass --allow-missing to evaluate the rest)");
  }
  Check(!todo.empty(), split.dir.string(), ": no test frame with ground truth and a prediction (",
        result.counts.test_frames, " test frames, ", result.counts.no_ground_truth,
        " without ground truth, ", result.counts.missing_predictions, " without prediction)");

  const double setup_s = ThreadCpuSeconds() - setup_clock;
  // Threads over images.
  result.images.resize(todo.size());
  std::vector<char> resized(todo.size(), 0);
  std::vector<EvalPhaseTimes> image_times(todo.size());
  Progress progress("eval " + result.method, static_cast<int64_t>(todo.size()));
  FrameBufferPool buffer_pool;
  ParallelFor(todo.size(), options.threads, [&](size_t k) {
    bool was_resized = false;
    std::unique_ptr<FrameBuffers> buffers = buffer_pool.Take();
    result.images[k] = EvaluateFrame(split, todo[k], cache, pred, result.protocol, mode,
                                     options.depth_bin_edges_m, options.allow_scale,
                                     buffers.get(), &was_resized, &image_times[k]);
    buffer_pool.Give(std::move(buffers));
    resized[k] = was_resized ? 1 : 0;
    progress.Advance();
  });
  progress.Finish();
  EvalPhaseTimes times;
  for (const EvalPhaseTimes& image : image_times) times.AddImagePhases(image);

  for (size_t k = 0; k < result.images.size(); ++k) {
    const ImageResult& image = result.images[k];
    ++result.counts.evaluated;
    if (!image.has_mask) ++result.counts.no_mask;
    if (image.alignment.fell_back_to_median) ++result.counts.alignment_fallbacks;
    result.counts.pred_nan += image.pred_nan;
    result.counts.pred_inf += image.pred_inf;
    result.counts.pred_nonpositive += image.pred_nonpositive;
    result.counts.resized += resized[k];
  }
  double clock = ThreadCpuSeconds();
  SummarizeRegions(&result);
  times.summarize_s = ThreadCpuSeconds() - clock;
  clock = ThreadCpuSeconds();

  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputHash("split", split.dir.string(), result.split_hash);
  provenance.options["protocol"] = result.protocol.protocol.name;
  provenance.options["alignment"] = result.alignment;
  result.provenance = nlohmann::json::parse(provenance.ToJson());
  times.provenance_s = ThreadCpuSeconds() - clock;
  if (options.phase_times != nullptr) {
    times.open_s = setup_s;
    times.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    *options.phase_times = times;
  }
  return result;
}

}  // namespace

EvaluationResult Evaluate(const Split& split, const PredictionSource& pred,
                          const EvaluateOptions& options) {
  return EvaluateSplit(split, nullptr, pred, options);
}

EvaluationResult Evaluate(const EvalGroundTruth& ground_truth, const PredictionSource& pred,
                          const EvaluateOptions& options) {
  return EvaluateSplit(ground_truth.split, &ground_truth, pred, options);
}

EvaluationResult Evaluate(const fs::path& split_dir, const fs::path& pred_path,
                          const EvaluateOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const double clock = ThreadCpuSeconds();
  const Split split = ReadSplit(split_dir);
  CheckUniqueFrameIds(split);
  const PredictionSource pred = PredictionSource::Open(pred_path);
  const double open_s = ThreadCpuSeconds() - clock;
  EvaluationResult result = Evaluate(split, pred, options);
  if (options.phase_times != nullptr) {
    options.phase_times->open_s += open_s;
    options.phase_times->wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return result;
}

void SummarizeRegions(EvaluationResult* result) {
  const SqRelVariant variant = SqRelVariantOf(result->protocol.protocol);
  const RmseLogVariant rmse_log = RmseLogVariantOf(result->protocol.protocol);
  const std::vector<MetricField>& fields = MetricFields();
  for (int r = 0; r < kNumRegions; ++r) {
    RegionSummary summary;
    MetricSums pooled;
    std::vector<std::vector<double>> values(fields.size());
    for (const ImageResult& image : result->images) {
      if (!image.in_average[r]) continue;
      ++summary.num_images;
      summary.num_pixels += image.metrics[r].num_pixels;
      pooled.Add(image.sums[r]);
      for (size_t f = 0; f < fields.size(); ++f) {
        values[f].push_back(image.metrics[r].*fields[f].member);
      }
    }
    summary.pooled = FinalizeMetrics(pooled, variant, rmse_log);
    summary.mean.num_pixels = summary.num_pixels;
    summary.ci_low.num_pixels = summary.ci_high.num_pixels = summary.num_pixels;
    const auto intervals = BootstrapMeanIntervals(values, result->bootstrap);
    for (size_t f = 0; f < fields.size(); ++f) {
      summary.mean.*fields[f].member = MeanIgnoringNaN(values[f]);
      summary.ci_low.*fields[f].member = intervals[f].first;
      summary.ci_high.*fields[f].member = intervals[f].second;
    }
    result->regions[r] = summary;
  }
}

}  // namespace dnd
