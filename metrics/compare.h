// Paired comparison of two evaluation results (`dnd compare A.json B.json`).
//
// Images are paired by frame id. The comparison refuses results made with different
// protocols, on different splits (split hash), or on different image sets (per region).
// For every region and metric it reports mean(B) - mean(A) over the paired images with a
// paired percentile bootstrap interval (images resampled jointly, seeded).
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

#include "metrics/bootstrap.h"
#include "metrics/evaluate.h"

namespace dnd {

// One metric of one region.
struct MetricDifference {
  std::string metric;
  double mean_a = 0;
  double mean_b = 0;
  // mean over images of (b - a).
  double difference = 0;
  double ci_low = 0;
  double ci_high = 0;
  // True when the interval excludes 0.
  bool significant = false;
  // True when b is better than a (lower error, higher delta).
  bool b_better = false;
};

// The comparison of all regions.
struct Comparison {
  std::string method_a;
  std::string method_b;
  BootstrapOptions bootstrap;
  std::array<int64_t, kNumRegions> num_images = {0, 0, 0};
  std::array<std::vector<MetricDifference>, kNumRegions> differences;
};

// Compares `a` and `b`; throws dnd::Error when protocols, splits or image sets differ.
Comparison CompareResults(const EvaluationResult& a, const EvaluationResult& b,
                          const BootstrapOptions& bootstrap);

// Returns the comparison as a table (one block per region).
std::string FormatComparison(const Comparison& comparison);

// Returns the comparison as JSON.
nlohmann::json ComparisonToJson(const Comparison& comparison);

}  // namespace dnd
