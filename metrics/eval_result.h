// The result of an evaluation (per image, per region, counts) and RESULT.json, its file.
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

//   depth_bins, images.<id>.depth_bins   per-image metrics per depth bin (metrics/depth_bins.h)
//   provenance             the provenance record (util/provenance.h)
// Metric names are those of MetricFields(); values that are undefined are null.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "metrics/alignment.h"
#include "metrics/bootstrap.h"
#include "metrics/depth_metrics.h"
#include "metrics/protocol.h"

namespace dnd {

// The three regions, in the order of every per-region array.
enum Region { kRegionFB = 0, kRegionF = 1, kRegionB = 2 };
inline constexpr int kNumRegions = 3;

// Returns "FB", "F" or "B".
const char* RegionName(int region);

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
  // Per depth bin of EvaluationResult::depth_bin_edges_m: the metrics of each region.
  std::vector<std::array<DepthMetrics, kNumRegions>> depth_bins;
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
  // Lower edges of the depth bins (metres, the last bin open); empty: no per-bin metrics.
  std::vector<double> depth_bin_edges_m;
  nlohmann::json provenance = nlohmann::json::object();
};

// Converts a result to RESULT.json contents and back (FromJson throws dnd::Error naming
// `source` for missing or mistyped fields).
nlohmann::json ResultToJson(const EvaluationResult& result);
EvaluationResult ResultFromJson(const nlohmann::json& json, const std::string& source);

// Converts one set of metrics to {metric: value} (null where undefined) and back.
nlohmann::json MetricsToJson(const DepthMetrics& metrics);
DepthMetrics MetricsFromJson(const nlohmann::json& json);

// Writes RESULT.json atomically; reads one.
void WriteResult(const std::filesystem::path& path, const EvaluationResult& result);
EvaluationResult ReadResult(const std::filesystem::path& path);

}  // namespace dnd
