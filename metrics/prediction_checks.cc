#include "metrics/prediction_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

bool Usable(float v) { return std::isfinite(v) && v > 0; }

// The bit pattern of a float; for positive finite floats it orders them as their values.
uint32_t Bits(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof(bits));
  return bits;
}

// Both values usable, without branches (NaN fails every comparison, inf exceeds FLT_MAX).
bool BothUsable(float a, float b) {
  return (a > 0) & (a <= std::numeric_limits<float>::max()) & (b > 0) &
         (b <= std::numeric_limits<float>::max());
}

// High 16 bits of a usable float: 0x7f7f at most.
constexpr size_t kHighBins = 0x7f80;

// The bin of a histogram over the high bits that holds the value of rank `rank` (0-based, in
// ascending order), and the rank of that value among the bin's values.
std::pair<uint32_t, size_t> FindRankBin(const std::vector<uint32_t>& histogram, size_t rank) {
  size_t below = 0;
  uint32_t bin = 0;
  while (below + histogram[bin] <= rank) below += histogram[bin++];
  return {bin, rank - below};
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
  // Exact medians (the value of rank n / 2, as std::nth_element gives) without copying the
  // image: a histogram of the high 16 bits of the values finds the bin that holds the median,
  // then only that bin's values are selected among.
  const size_t n = std::min(pred.data.size(), gt.data.size());
  const float* p = pred.data.data();
  const float* g = gt.data.data();
  std::vector<uint32_t> histogram_p(kHighBins, 0), histogram_g(kHighBins, 0);
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!BothUsable(p[i], g[i])) continue;
    ++histogram_p[Bits(p[i]) >> 16];
    ++histogram_g[Bits(g[i]) >> 16];
    ++count;
  }
  if (count == 0) return 0.0;
  const auto [bin_p, rank_p] = FindRankBin(histogram_p, count / 2);
  const auto [bin_g, rank_g] = FindRankBin(histogram_g, count / 2);
  std::vector<float> in_bin_p, in_bin_g;
  in_bin_p.reserve(histogram_p[bin_p]);
  in_bin_g.reserve(histogram_g[bin_g]);
  for (size_t i = 0; i < n; ++i) {
    if (!BothUsable(p[i], g[i])) continue;
    if ((Bits(p[i]) >> 16) == bin_p) in_bin_p.push_back(p[i]);
    if ((Bits(g[i]) >> 16) == bin_g) in_bin_g.push_back(g[i]);
  }
  auto select = [](std::vector<float>* values, size_t rank) -> double {
    std::nth_element(values->begin(), values->begin() + static_cast<std::ptrdiff_t>(rank),
                     values->end());
    return (*values)[rank];
  };
  return select(&in_bin_p, rank_p) / select(&in_bin_g, rank_g);
}

void CheckMetricPredictionUnits(const DepthMap& pred, const DepthMap& gt,
                                const std::string& frame_id) {
  // The ratio of the medians is at most max(pred) / min(gt) over the same pixels: when that is
  // below 300 the medians are not needed (one pass the compiler vectorizes).
  float max_p = 0, min_g = std::numeric_limits<float>::max();
  const size_t n = std::min(pred.data.size(), gt.data.size());
  const float* p = pred.data.data();
  const float* g = gt.data.data();
  for (size_t i = 0; i < n; ++i) {
    const bool usable = BothUsable(p[i], g[i]);
    max_p = std::max(max_p, usable ? p[i] : 0.0f);
    min_g = std::min(min_g, usable ? g[i] : std::numeric_limits<float>::max());
  }
  if (static_cast<double>(max_p) / min_g < 300.0) return;
  const double ratio = MedianPredictionOverGroundTruth(pred, gt);
  if (ratio >= 300.0 && ratio <= 3000.0) {
    Fail("frame ", frame_id, ": median prediction / ground truth is ", ratio,
         ": the prediction looks like millimetres, not metres (write metres, give pred.json a "
         "\"scale\" of 1000 for integer files, or pass --allow-scale to score it as it is)");
  }
}

}  // namespace dnd
