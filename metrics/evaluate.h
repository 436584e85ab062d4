// Evaluation of a prediction against a split's ground truth, and RESULT.json.
//
// Only frames with `partition: test` and a ground-truth file are evaluated; predictions are
// matched by frame id. Per image, one fused pass gives the sums of the regions F (mask > 0),
// B (mask == 0) and F+B; images without a mask enter F+B only.
//
// RESULT.json (schema "dnd.eval_result", version 1):
//   schema, schema_version
//   method                 name of the method (row label of the table)
//   split                  {path, hash (SplitHash), dataset}
//   prediction             {path, kind, alignment (resolved mode name)}
//   protocol               every convention (see ResolvedProtocolToJson)
//   conventions_text       the same conventions as printed
//   bootstrap              {samples, seed, confidence}
//   counts                 {test_frames, evaluated, missing_predictions, no_ground_truth,
//                           no_mask, alignment_fallbacks, pred_nan, pred_inf,
//                           pred_nonpositive, resized}
//   missing_frame_ids      [ids of test frames without a prediction (with --allow-missing)]
//   no_ground_truth_ids    [ids of test frames without a gt file]
//   notes                  [remarks, e.g. a prediction stack made for another split]
//   regions                {"FB"|"F"|"B": {num_images, num_pixels,
//                           mean: {metric: value}, ci_low: {...}, ci_high: {...},
//                           pooled: {metric: value}}}
//   frame_ids              [evaluated frame ids in split order]
//   images                 {frame_id: {has_mask, alignment: {scale, shift, num_pixels},
//                           pred_nan, pred_inf, pred_nonpositive,
//                           "FB"|"F"|"B": {num_pixels, in_average, metric: value...}}}
//   provenance             the provenance record (util/provenance.h)
// Metric names are those of MetricFields(); values that are undefined are null.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/alignment.h"
#include "metrics/bootstrap.h"
#include "metrics/depth_metrics.h"
#include "metrics/prediction.h"
#include "metrics/protocol.h"

namespace dnd {

// The three regions, in the order of every per-region array.
enum Region { kRegionFB = 0, kRegionF = 1, kRegionB = 2 };
inline constexpr int kNumRegions = 3;

// Returns "FB", "F" or "B".
const char* RegionName(int region);

// Options of Evaluate().
struct EvaluateOptions {
  EvalProtocol protocol;
  // Row label; empty: pred.json's `method`, else the prediction's file or folder name.
  std::string method_name;
  // Evaluate the frames that have predictions and count the others instead of failing.
  bool allow_missing = false;
  // Worker threads over images (0: hardware concurrency).
  int threads = 0;
  BootstrapOptions bootstrap;

  // Throws dnd::Error naming the first bad option.
  void Check() const;
};

// The result of one image.
struct ImageResult {
  std::string frame_id;
  bool has_mask = false;
  AlignmentResult alignment;
  int64_t pred_nan = 0;
  int64_t pred_inf = 0;
  int64_t pred_nonpositive = 0;
  // Per region: metrics, whether the image entered that region's average, and the sums
  // (sums are not stored in RESULT.json; they are zero after ReadResult).
  std::array<DepthMetrics, kNumRegions> metrics;
  std::array<bool, kNumRegions> in_average = {false, false, false};
  std::array<MetricSums, kNumRegions> sums;
};

// Aggregates of one region.
struct RegionSummary {
  // Images that entered the average, and their valid pixels.
  int64_t num_images = 0;
  int64_t num_pixels = 0;
  // Mean over images of the per-image metrics, with its bootstrap interval.
  DepthMetrics mean;
  DepthMetrics ci_low;
  DepthMetrics ci_high;
  // Metrics of all pixels of the images in the average pooled together.
  DepthMetrics pooled;
};

// Counts of an evaluation (what was skipped and why).
struct EvaluationCounts {
  int64_t test_frames = 0;
  int64_t evaluated = 0;
  int64_t missing_predictions = 0;
  int64_t no_ground_truth = 0;
  int64_t no_mask = 0;
  int64_t alignment_fallbacks = 0;
  int64_t pred_nan = 0;
  int64_t pred_inf = 0;
  int64_t pred_nonpositive = 0;
  int64_t resized = 0;
};

// Everything RESULT.json holds.
struct EvaluationResult {
  std::string method;
  std::string split_path;
  std::string split_hash;
  std::string dataset;
  std::string prediction_path;
  std::string prediction_kind;
  std::string alignment;
  ResolvedProtocol protocol;
  BootstrapOptions bootstrap;
  EvaluationCounts counts;
  std::vector<std::string> missing_frame_ids;
  std::vector<std::string> no_ground_truth_ids;
  // Remarks printed with the counts (e.g. a stack made for another split, matched by id).
  std::vector<std::string> notes;
  std::array<RegionSummary, kNumRegions> regions;
  // In split order.
  std::vector<ImageResult> images;
  nlohmann::json provenance = nlohmann::json::object();
};

// Evaluates `pred` on the test frames of `split`. Throws dnd::Error for bad input: a missing
// prediction (unless allow_missing; the message lists them), unreadable files, size mismatches
// without resizing, invalid predictions under invalid_prediction = error.
EvaluationResult Evaluate(const Split& split, const PredictionSource& pred,
                          const EvaluateOptions& options);

// Reads the split and the prediction, then evaluates (the API behind `dnd eval`).
EvaluationResult Evaluate(const std::filesystem::path& split_dir,
                          const std::filesystem::path& pred_path, const EvaluateOptions& options);

// Computes the region summaries of `result` from its images (per-image mean, bootstrap
// interval, pooled); Evaluate() calls it.
void SummarizeRegions(EvaluationResult* result);

// Converts a result to RESULT.json contents and back (FromJson throws dnd::Error naming
// `source` for missing or mistyped fields).
nlohmann::json ResultToJson(const EvaluationResult& result);
EvaluationResult ResultFromJson(const nlohmann::json& json, const std::string& source);

// Writes RESULT.json atomically; reads one.
void WriteResult(const std::filesystem::path& path, const EvaluationResult& result);
EvaluationResult ReadResult(const std::filesystem::path& path);

// Returns the paper's table: one row per result, columns Abs Rel, Sq Rel, RMSE, RMSE log,
// delta1..3, each cell "F+B / F" (per-image means), then the conventions of the first result
// and each result's image counts. Results with different protocols are flagged.
std::string FormatTable(const std::vector<EvaluationResult>& results);

// Returns the counts as printed after a table (evaluated, missing, invalid predictions...).
std::string FormatCounts(const EvaluationResult& result);

// Writes one CSV row per image and region: frame_id, region, in_average, num_pixels, metrics.
void WritePerImageCsv(const std::filesystem::path& path, const EvaluationResult& result);

}  // namespace dnd
