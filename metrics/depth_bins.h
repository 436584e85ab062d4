// Per-image metrics per ground-truth depth bin, computed by Evaluate() in its one pass over the
// images (the depth maps are in memory) and written into RESULT.json, so that reports can plot
// error against depth without rereading any depth map.
//
// Bins are given by their lower edges in metres, increasing; the last bin is open: {0, 5, 10,
// 20} gives [0, 5), [5, 10), [10, 20) and [20, inf). A pixel enters bin k when its ground truth
// g lies in the bin and the pixel is valid under the protocol (range, crop, invalid predictions
// and clipping exactly as for the whole image; the prediction is already aligned).
//
// RESULT.json additions (absent when no bins were asked for):
//   depth_bins             {edges_m: [lower edges], labels: ["0-5 m", ...],
//                           summary: {"FB"|"F"|"B": [{num_images, mean: {metric: value}}]}}
//   images.<id>.depth_bins [per bin: {"FB"|"F"|"B": {num_pixels, metric: value...}}]
// summary[region][k] is the mean over the images whose bin k has at least the protocol's
// minimum pixels for that region (min_person_pixels for F, min_valid_pixels otherwise).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "core/image.h"
#include "metrics/eval_result.h"

namespace dnd {

// Throws dnd::Error unless `edges_m` is empty or increasing, finite and >= 0.
void CheckDepthBinEdges(const std::vector<double>& edges_m);

// Returns the label of bin `k` ("0-5 m", "20+ m").
std::string DepthBinLabel(const std::vector<double>& edges_m, size_t k);

// Metrics of every bin and region of one image: `pred` (aligned) against `gt`, `mask` may be
// null (every pixel is background). Sizes must agree. One pass over the image per bin: the
// reference of AccumulateImageWithBins, which evaluation uses.
std::vector<std::array<DepthMetrics, kNumRegions>> ComputeDepthBinMetrics(
    const DepthMap& pred, const DepthMap& gt, const uint16_t* mask, const KernelOptions& kernel,
    const std::vector<double>& edges_m, SqRelVariant variant,
    RmseLogVariant rmse_log = RmseLogVariant::kLn);

// Metrics of every bin and region from the bins' sums (AccumulateImageWithBins).
std::vector<std::array<DepthMetrics, kNumRegions>> DepthBinMetricsFromSums(
    const std::vector<ImageSums>& bin_sums, SqRelVariant variant,
    RmseLogVariant rmse_log = RmseLogVariant::kLn);

// The mean of one bin and region over the images that have enough pixels there.
struct DepthBinSummary {
  int64_t num_images = 0;
  DepthMetrics mean;
};

// Returns summary[k] of `region` for every bin of `result` (empty without bins).
std::vector<DepthBinSummary> SummarizeDepthBins(const EvaluationResult& result, int region);

// The top-level "depth_bins" object, and one image's "depth_bins" array.
nlohmann::json DepthBinsToJson(const EvaluationResult& result);
nlohmann::json ImageDepthBinsToJson(const ImageResult& image);

// Reads both back into `result` from RESULT.json `j` (no-op when it has no depth bins).
void DepthBinsFromJson(const nlohmann::json& j, const std::string& source,
                       EvaluationResult* result);

}  // namespace dnd
