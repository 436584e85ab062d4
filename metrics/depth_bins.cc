#include "metrics/depth_bins.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

void CheckDepthBinEdges(const std::vector<double>& edges_m) {
  for (size_t k = 0; k < edges_m.size(); ++k) {
    Check(std::isfinite(edges_m[k]) && edges_m[k] >= 0, "depth bins: edge ", edges_m[k],
          " is not a finite depth >= 0 m");
    Check(k == 0 || edges_m[k] > edges_m[k - 1], "depth bins: edges must increase, got ",
          edges_m[k - (k > 0 ? 1 : 0)], " then ", edges_m[k]);
  }
}

std::string DepthBinLabel(const std::vector<double>& edges_m, size_t k) {
  char buffer[64];
  if (k + 1 < edges_m.size()) {
    std::snprintf(buffer, sizeof(buffer), "%g-%g m", edges_m[k], edges_m[k + 1]);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%g+ m", k < edges_m.size() ? edges_m[k] : 0.0);
  }
  return buffer;
}

std::vector<std::array<DepthMetrics, kNumRegions>> ComputeDepthBinMetrics(
    const DepthMap& pred, const DepthMap& gt, const uint16_t* mask, const KernelOptions& kernel,
    const std::vector<double>& edges_m, SqRelVariant variant, RmseLogVariant rmse_log) {
  Check(pred.width == gt.width && pred.height == gt.height, "depth bins: prediction is ",
        pred.width, "x", pred.height, " but ground truth is ", gt.width, "x", gt.height);
  std::vector<ImageSums> bin_sums;
  // Ground truth outside the bin becomes NaN, which no validity range admits; everything else
  // (range, crop, invalid predictions, clipping) is the kernel's, as for the whole image.
  std::vector<float> binned(gt.data.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t k = 0; k < edges_m.size(); ++k) {
    const float lo = static_cast<float>(edges_m[k]);
    const float hi = k + 1 < edges_m.size() ? static_cast<float>(edges_m[k + 1])
                                            : std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < binned.size(); ++i) {
      const float g = gt.data[i];
      binned[i] = g >= lo && g < hi ? g : nan;
    }
    bin_sums.push_back(
        AccumulateImage(pred.data.data(), binned.data(), mask, gt.width, gt.height, kernel));
  }
  return DepthBinMetricsFromSums(bin_sums, variant, rmse_log);
}

std::vector<std::array<DepthMetrics, kNumRegions>> DepthBinMetricsFromSums(
    const std::vector<ImageSums>& bin_sums, SqRelVariant variant, RmseLogVariant rmse_log) {
  std::vector<std::array<DepthMetrics, kNumRegions>> bins(bin_sums.size());
  for (size_t k = 0; k < bin_sums.size(); ++k) {
    MetricSums fb = bin_sums[k].f;
    fb.Add(bin_sums[k].b);
    bins[k][kRegionFB] = FinalizeMetrics(fb, variant, rmse_log);
    bins[k][kRegionF] = FinalizeMetrics(bin_sums[k].f, variant, rmse_log);
    bins[k][kRegionB] = FinalizeMetrics(bin_sums[k].b, variant, rmse_log);
  }
  return bins;
}

std::vector<DepthBinSummary> SummarizeDepthBins(const EvaluationResult& result, int region) {
  const size_t num_bins = result.depth_bin_edges_m.size();
  std::vector<DepthBinSummary> summary(num_bins);
  const EvalProtocol& p = result.protocol.protocol;
  const int64_t min_pixels = region == kRegionF ? p.min_person_pixels : p.min_valid_pixels;
  const std::vector<MetricField>& fields = MetricFields();
  for (size_t k = 0; k < num_bins; ++k) {
    std::vector<std::vector<double>> values(fields.size());
    for (const ImageResult& image : result.images) {
      if (k >= image.depth_bins.size()) continue;
      const DepthMetrics& m = image.depth_bins[k][region];
      if (m.num_pixels < min_pixels || (region != kRegionFB && !image.has_mask)) continue;
      ++summary[k].num_images;
      summary[k].mean.num_pixels += m.num_pixels;
      for (size_t f = 0; f < fields.size(); ++f) values[f].push_back(m.*fields[f].member);
    }
    for (size_t f = 0; f < fields.size(); ++f) {
      summary[k].mean.*fields[f].member = MeanIgnoringNaN(values[f]);
    }
  }
  return summary;
}

nlohmann::json DepthBinsToJson(const EvaluationResult& result) {
  nlohmann::json j;
  j["edges_m"] = result.depth_bin_edges_m;
  nlohmann::json labels = nlohmann::json::array();
  for (size_t k = 0; k < result.depth_bin_edges_m.size(); ++k) {
    labels.push_back(DepthBinLabel(result.depth_bin_edges_m, k));
  }
  j["labels"] = labels;
  nlohmann::json summary = nlohmann::json::object();
  for (int r = 0; r < kNumRegions; ++r) {
    nlohmann::json bins = nlohmann::json::array();
    for (const DepthBinSummary& bin : SummarizeDepthBins(result, r)) {
      bins.push_back({{"num_images", bin.num_images}, {"mean", MetricsToJson(bin.mean)}});
    }
    summary[RegionName(r)] = bins;
  }
  j["summary"] = summary;
  return j;
}

nlohmann::json ImageDepthBinsToJson(const ImageResult& image) {
  nlohmann::json bins = nlohmann::json::array();
  for (const auto& bin : image.depth_bins) {
    nlohmann::json regions;
    for (int r = 0; r < kNumRegions; ++r) {
      nlohmann::json m = MetricsToJson(bin[r]);
      m["num_pixels"] = bin[r].num_pixels;
      regions[RegionName(r)] = m;
    }
    bins.push_back(regions);
  }
  return bins;
}

void DepthBinsFromJson(const nlohmann::json& j, const std::string& source,
                       EvaluationResult* result) {
  if (!j.contains("depth_bins")) return;
  result->depth_bin_edges_m = j.at("depth_bins").at("edges_m").get<std::vector<double>>();
  const size_t num_bins = result->depth_bin_edges_m.size();
  const nlohmann::json& images = j.at("images");
  for (ImageResult& image : result->images) {
    const nlohmann::json& bins = images.at(image.frame_id).at("depth_bins");
    Check(bins.size() == num_bins, source, ": frame ", image.frame_id, " has ", bins.size(),
          " depth bins but depth_bins.edges_m lists ", num_bins);
    image.depth_bins.resize(num_bins);
    for (size_t k = 0; k < num_bins; ++k) {
      for (int r = 0; r < kNumRegions; ++r) {
        const nlohmann::json& m = bins[k].at(RegionName(r));
        image.depth_bins[k][r] = MetricsFromJson(m);
        image.depth_bins[k][r].num_pixels = m.at("num_pixels").get<int64_t>();
      }
    }
  }
}

}  // namespace dnd
