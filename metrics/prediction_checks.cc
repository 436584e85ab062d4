#include "metrics/prediction_checks.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

bool Usable(float v) { return std::isfinite(v) && v > 0; }

double Median(std::vector<float>* values) {
  const size_t mid = values->size() / 2;
  std::nth_element(values->begin(), values->begin() + static_cast<std::ptrdiff_t>(mid),
                   values->end());
  return (*values)[mid];
}

}  // namespace

void CheckPredictionHasValues(const DepthMap& pred, const std::string& frame_id) {
  int64_t nan = 0, inf = 0, nonpositive = 0;
  for (float v : pred.data) {
    if (Usable(v)) return;
    if (std::isnan(v)) {
      ++nan;
    } else if (std::isinf(v)) {
      ++inf;
    } else {
      ++nonpositive;
    }
  }
  Fail("frame ", frame_id, ": prediction has no finite positive value (", nan, " NaN, ", inf,
       " inf, ", nonpositive, " <= 0 of ", pred.data.size(), " pixels)");
}

double MedianPredictionOverGroundTruth(const DepthMap& pred, const DepthMap& gt) {
  std::vector<float> p, g;
  const size_t n = std::min(pred.data.size(), gt.data.size());
  for (size_t i = 0; i < n; ++i) {
    if (Usable(pred.data[i]) && Usable(gt.data[i])) {
      p.push_back(pred.data[i]);
      g.push_back(gt.data[i]);
    }
  }
  if (p.empty()) return 0.0;
  return Median(&p) / Median(&g);
}

void CheckMetricPredictionUnits(const DepthMap& pred, const DepthMap& gt,
                                const std::string& frame_id) {
  const double ratio = MedianPredictionOverGroundTruth(pred, gt);
  if (ratio >= 300.0 && ratio <= 3000.0) {
    Fail("frame ", frame_id, ": median prediction / ground truth is ", ratio,
         ": the prediction looks like millimetres, not metres (write metres, give pred.json a "
         "\"scale\" of 1000 for integer files, or pass --allow-scale to score it as it is)");
  }
}

}  // namespace dnd
