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

// The largest p[i] and the smallest g[i] over the pixels where both are usable (0 and FLT_MAX
// when there is none), in one pass on the bit patterns, which the compiler vectorizes (a float
// max/min reduction it would not): a float is usable when its pattern lies in [1, kMaxBits]
// (positive, finite, not zero), where patterns order as the floats. Unsigned max/min need
// SSE4.1, hence a clone for x86-64-v3 beside the baseline one.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void UsableBounds(const float* p, const float* g, size_t n, float* max_p, float* min_g) {
  constexpr uint32_t kMaxBits = 0x7f7fffff;  // FLT_MAX
  constexpr size_t kBlock = 256;
  uint32_t block_p[kBlock], block_g[kBlock];
  uint32_t max_bits = 0, min_bits = kMaxBits;
  for (size_t start = 0; start < n; start += kBlock) {
    const size_t size = std::min(kBlock, n - start);
    std::memcpy(block_p, p + start, size * sizeof(float));
    std::memcpy(block_g, g + start, size * sizeof(float));
    for (size_t i = 0; i < size; ++i) {
      const uint32_t usable = 0u - static_cast<uint32_t>((block_p[i] - 1u < kMaxBits) &
                                                         (block_g[i] - 1u < kMaxBits));
      max_bits = std::max(max_bits, block_p[i] & usable);
      min_bits = std::min(min_bits, (block_g[i] & usable) | (kMaxBits & ~usable));
    }
  }
  std::memcpy(max_p, &max_bits, sizeof(float));
  std::memcpy(min_g, &min_bits, sizeof(float));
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
  // below 300 the medians are not needed.
  float max_pred, min_gt;
  UsableBounds(pred.data.data(), gt.data.data(), std::min(pred.data.size(), gt.data.size()),
               &max_pred, &min_gt);
  if (static_cast<double>(max_pred) / min_gt < 300.0) return;
  const double ratio = MedianPredictionOverGroundTruth(pred, gt);
  if (ratio >= 300.0 && ratio <= 3000.0) {
    Fail("frame ", frame_id, ": median prediction / ground truth is ", ratio,
         ": the prediction looks like millimetres, not metres (write metres, give pred.json a "
         "\"scale\" of 1000 for integer files, or pass --allow-scale to score it as it is)");
  }
}

}  // namespace dnd
