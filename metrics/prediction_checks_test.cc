#include "metrics/prediction_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "util/error.h"

namespace dnd {
namespace {

// The reference: both medians by std::nth_element over copies of the usable pixel pairs.
double ReferenceRatio(const DepthMap& pred, const DepthMap& gt) {
  std::vector<float> p, g;
  for (size_t i = 0; i < pred.data.size(); ++i) {
    const float a = pred.data[i], b = gt.data[i];
    if (std::isfinite(a) && a > 0 && std::isfinite(b) && b > 0) {
      p.push_back(a);
      g.push_back(b);
    }
  }
  if (p.empty()) return 0.0;
  auto median = [](std::vector<float>* v) -> double {
    std::nth_element(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(v->size() / 2),
                     v->end());
    return (*v)[v->size() / 2];
  };
  return median(&p) / median(&g);
}

TEST(PredictionChecksTest, MedianRatioEqualsNthElement) {
  std::mt19937 rng(7);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int trial = 0; trial < 40; ++trial) {
    const int width = 1 + trial % 13, height = 1 + trial % 7 + trial;
    DepthMap pred(width, height), gt(width, height);
    std::lognormal_distribution<float> depth(1.0f, trial % 2 ? 1.5f : 0.01f);
    std::uniform_int_distribution<int> kind(0, 9);
    for (size_t i = 0; i < pred.data.size(); ++i) {
      gt.data[i] = depth(rng);
      pred.data[i] = trial % 5 == 0 ? 2.5f : depth(rng);  // some all-equal images
      const int k = kind(rng);
      if (k == 0) pred.data[i] = nan;
      if (k == 1) gt.data[i] = 0;
      if (k == 2) pred.data[i] = -pred.data[i];
      if (k == 3) gt.data[i] = inf;
      if (k == 4 && trial % 3 == 0) pred.data[i] = std::numeric_limits<float>::denorm_min();
    }
    EXPECT_EQ(MedianPredictionOverGroundTruth(pred, gt), ReferenceRatio(pred, gt))
        << "trial " << trial;
  }
  DepthMap none(3, 2, 1, 0.0f), ones(3, 2, 1, 1.0f);
  EXPECT_EQ(MedianPredictionOverGroundTruth(none, ones), 0.0);
}

TEST(PredictionChecksTest, MillimetresAreRefused) {
  DepthMap gt(8, 8, 1, 2.0f), pred(8, 8, 1, 2000.0f);
  EXPECT_THROW(CheckMetricPredictionUnits(pred, gt, "f0"), Error);
  // One near ground-truth pixel puts max(pred) / min(gt) above 300 but not the medians.
  gt.data[0] = 0.001f;
  pred.data.assign(pred.data.size(), 3.0f);
  EXPECT_NO_THROW(CheckMetricPredictionUnits(pred, gt, "f0"));
  pred.data.assign(pred.data.size(), 1500.0f);
  try {
    CheckMetricPredictionUnits(pred, gt, "f7");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame f7: median prediction / ground truth is 750"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dnd
