#include "metrics/depth_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "metrics/alignment.h"
#include "metrics/bootstrap.h"
#include "metrics/protocol.h"
#include "util/error.h"

namespace dnd {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr float kInff = std::numeric_limits<float>::infinity();

KernelOptions PlainOptions() {
  KernelOptions k;
  k.gt_min_m = 0.1;
  k.gt_max_m = 100.0;
  k.clip = false;
  return k;
}

DepthMetrics Eval(const std::vector<float>& d, const std::vector<float>& g,
                  SqRelVariant variant = SqRelVariant::kOverGt) {
  const ImageSums sums =
      AccumulateImage(d.data(), g.data(), nullptr, static_cast<int>(d.size()), 1, PlainOptions());
  return FinalizeMetrics(sums.b, variant);
}

// d = {1.1, 2, 3, 6}, g = {1, 2, 4, 5}, worked out by hand.
TEST(DepthMetrics, HandComputedValues) {
  const DepthMetrics m = Eval({1.1f, 2.0f, 3.0f, 6.0f}, {1.0f, 2.0f, 4.0f, 5.0f});
  EXPECT_EQ(m.num_pixels, 4);
  EXPECT_NEAR(m.abs_rel, (0.1 + 0.0 + 0.25 + 0.2) / 4, 1e-6);            // 0.1375
  EXPECT_NEAR(m.sq_rel, (0.01 + 0.0 + 0.25 + 0.2) / 4, 1e-6);            // 0.115
  EXPECT_NEAR(m.rmse_m, std::sqrt((0.01 + 0.0 + 1.0 + 1.0) / 4), 1e-6);  // 0.70887
  const double l1 = std::log(1.1), l3 = std::log(0.75), l4 = std::log(1.2);
  EXPECT_NEAR(m.rmse_log, std::sqrt((l1 * l1 + l3 * l3 + l4 * l4) / 4), 1e-6);
  EXPECT_DOUBLE_EQ(m.delta1, 0.75);  // ratios 1.1, 1, 1.333, 1.2
  EXPECT_DOUBLE_EQ(m.delta2, 1.0);
  EXPECT_DOUBLE_EQ(m.delta3, 1.0);
  EXPECT_NEAR(m.mae_m, 0.525, 1e-6);
  EXPECT_NEAR(m.imae_per_km, 1000 * (1 - 1 / 1.1 + 0 + (1.0 / 3 - 0.25) + (0.2 - 1.0 / 6)) / 4,
              1e-3);
  const double i1 = 1 / 1.1 - 1, i3 = 1.0 / 3 - 0.25, i4 = 1.0 / 6 - 0.2;
  EXPECT_NEAR(m.irmse_per_km, 1000 * std::sqrt((i1 * i1 + i3 * i3 + i4 * i4) / 4), 1e-3);
  const double mean_e = (l1 + l3 + l4) / 4, mean_e2 = (l1 * l1 + l3 * l3 + l4 * l4) / 4;
  EXPECT_NEAR(m.silog, 100 * std::sqrt(mean_e2 - mean_e * mean_e), 1e-4);
  EXPECT_NEAR(m.log10, (std::abs(l1) + std::abs(l3) + std::abs(l4)) / 4 / std::log(10.0), 1e-6);

  const DepthMetrics m2 =
      Eval({1.1f, 2.0f, 3.0f, 6.0f}, {1.0f, 2.0f, 4.0f, 5.0f}, SqRelVariant::kOverGtSquared);
  EXPECT_NEAR(m2.sq_rel, (0.01 + 0.0 + 1.0 / 16 + 1.0 / 25) / 4, 1e-6);  // 0.028125 (KITTI)
}

// Known evaluator mistake: RMSE log written into the RMSE slot (or the reverse).
TEST(DepthMetrics, RmseAndRmseLogAreDistinct) {
  // d = 2 g everywhere: RMSE is the mean depth error, RMSE log is ln 2.
  const DepthMetrics m = Eval({2.0f, 4.0f, 8.0f}, {1.0f, 2.0f, 4.0f});
  EXPECT_NEAR(m.rmse_m, std::sqrt((1.0 + 4.0 + 16.0) / 3), 1e-6);
  EXPECT_NEAR(m.rmse_log, std::log(2.0), 1e-6);
  EXPECT_NEAR(m.silog, 0.0, 1e-3);  // a pure scale error
}

// Known evaluator mistake: delta1's count reused for delta2 and delta3.
TEST(DepthMetrics, DeltaThresholdsAreSeparate) {
  // Ratios 1.2 (< 1.25), 1.5 (< 1.5625), 1.9 (< 1.953125), 2.5 (none).
  const DepthMetrics m = Eval({1.2f, 1.5f, 1.9f, 2.5f}, {1.0f, 1.0f, 1.0f, 1.0f});
  EXPECT_DOUBLE_EQ(m.delta1, 0.25);
  EXPECT_DOUBLE_EQ(m.delta2, 0.5);
  EXPECT_DOUBLE_EQ(m.delta3, 0.75);
  // The ratio is symmetric: under-estimates count as well.
  const DepthMetrics u = Eval({1.0f, 1.0f, 1.0f, 1.0f}, {1.2f, 1.5f, 1.9f, 2.5f});
  EXPECT_DOUBLE_EQ(u.delta1, 0.25);
  EXPECT_DOUBLE_EQ(u.delta2, 0.5);
  EXPECT_DOUBLE_EQ(u.delta3, 0.75);
}

TEST(DepthMetrics, DeltaThresholdIsStrict) {
  const DepthMetrics m = Eval({1.25f, 1.0f}, {1.0f, 1.0f});
  EXPECT_DOUBLE_EQ(m.delta1, 0.5);  // exactly 1.25 is outside delta1
}

TEST(DepthMetrics, EmptyRegionGivesNaN) {
  const DepthMetrics m = FinalizeMetrics(MetricSums(), SqRelVariant::kOverGt);
  EXPECT_EQ(m.num_pixels, 0);
  EXPECT_TRUE(std::isnan(m.abs_rel));
  EXPECT_TRUE(std::isnan(m.delta1));
}

TEST(DepthMetrics, FastLogMatchesStdLog) {
  std::mt19937 rng(3);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    float in[4], out[4];
    for (float& v : in) v = std::exp(std::uniform_real_distribution<float>(-20, 20)(rng));
    FastLog4(in, out);
    for (int k = 0; k < 4; ++k) {
      worst = std::max(worst, std::abs(out[k] - std::log(static_cast<double>(in[k]))));
    }
  }
  EXPECT_LT(worst, 5e-6);  // absolute error for |ln x| <= 20
  float in[4] = {1.0f, 2.0f, 0.5f, 1.41421356f}, out[4];
  FastLog4(in, out);
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_NEAR(out[1], std::log(2.0), 1e-7);
  EXPECT_NEAR(out[2], -std::log(2.0), 1e-7);
  EXPECT_NEAR(out[3], 0.5 * std::log(2.0), 1e-7);
}

// An independent implementation of the same definitions: one vector per region, every metric
// with its own loop, long double, ratio via max(d/g, g/d).
struct ReferenceRegion {
  std::vector<long double> d, g;
  DepthMetrics Metrics(bool sq_over_gt2) const {
    DepthMetrics m;
    const size_t n = d.size();
    m.num_pixels = static_cast<int64_t>(n);
    long double a = 0, sq = 0, se = 0, le = 0, lsum = 0, l10 = 0, mae = 0, ia = 0, is = 0;
    int64_t c1 = 0, c2 = 0, c3 = 0;
    for (size_t i = 0; i < n; ++i) a += std::fabs(d[i] - g[i]) / g[i];
    for (size_t i = 0; i < n; ++i) {
      sq += (d[i] - g[i]) * (d[i] - g[i]) / (sq_over_gt2 ? g[i] * g[i] : g[i]);
    }
    for (size_t i = 0; i < n; ++i) se += (d[i] - g[i]) * (d[i] - g[i]);
    for (size_t i = 0; i < n; ++i) {
      const long double e = std::log(d[i]) - std::log(g[i]);
      le += e * e;
      lsum += e;
    }
    for (size_t i = 0; i < n; ++i) l10 += std::fabs(std::log10(d[i]) - std::log10(g[i]));
    for (size_t i = 0; i < n; ++i) mae += std::fabs(d[i] - g[i]);
    for (size_t i = 0; i < n; ++i) {
      const long double x = 1 / d[i] - 1 / g[i];
      ia += std::fabs(x);
      is += x * x;
    }
    for (size_t i = 0; i < n; ++i) {
      const long double t = std::max(d[i] / g[i], g[i] / d[i]);
      c1 += t < 1.25L;
      c2 += t < 1.25L * 1.25L;
      c3 += t < 1.25L * 1.25L * 1.25L;
    }
    const long double nn = static_cast<long double>(n);
    m.abs_rel = static_cast<double>(a / nn);
    m.sq_rel = static_cast<double>(sq / nn);
    m.rmse_m = static_cast<double>(std::sqrt(se / nn));
    m.rmse_log = static_cast<double>(std::sqrt(le / nn));
    m.delta1 = static_cast<double>(c1 / nn);
    m.delta2 = static_cast<double>(c2 / nn);
    m.delta3 = static_cast<double>(c3 / nn);
    m.mae_m = static_cast<double>(mae / nn);
    m.imae_per_km = static_cast<double>(1000 * ia / nn);
    m.irmse_per_km = static_cast<double>(1000 * std::sqrt(is / nn));
    m.silog = static_cast<double>(100 * std::sqrt(le / nn - (lsum / nn) * (lsum / nn)));
    m.log10 = static_cast<double>(l10 / nn);
    return m;
  }
};

void ExpectClose(const DepthMetrics& got, const DepthMetrics& want, const char* what) {
  EXPECT_EQ(got.num_pixels, want.num_pixels) << what;
  for (const MetricField& field : MetricFields()) {
    const double a = got.*field.member, b = want.*field.member;
    const double tolerance = field.higher_is_better ? 2.0 / std::max<int64_t>(1, want.num_pixels)
                                                    : 2e-5 * std::abs(b) + 1e-6;
    EXPECT_NEAR(a, b, tolerance) << what << " " << field.name;
  }
}

// Cross-check of the fused kernel against the reference over random images with holes,
// invalid predictions, masks, crops and clipping.
class FusedKernel : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override { ForceBaselineKernel(GetParam()); }
  void TearDown() override { ForceBaselineKernel(false); }
};

INSTANTIATE_TEST_SUITE_P(BothKernels, FusedKernel, ::testing::Values(false, true));

TEST_P(FusedKernel, MatchesIndependentReference) {
  SCOPED_TRACE(KernelInstructionSet());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    const int w = 37 + 13 * trial, h = 23 + 7 * trial;  // odd sizes exercise the tails
    std::vector<float> g(w * h), d(w * h);
    std::vector<uint16_t> mask(w * h);
    std::uniform_real_distribution<float> depth(0.05f, 12.0f), noise(-0.8f, 0.8f), unit(0.0f, 1.0f);
    for (int i = 0; i < w * h; ++i) {
      g[i] = unit(rng) < 0.2f ? 0.0f : depth(rng);
      d[i] = std::max(0.01f, g[i] * std::exp(noise(rng)) + 0.02f);
      const float u = unit(rng);
      if (u < 0.01f)
        d[i] = kNaNf;
      else if (u < 0.02f)
        d[i] = kInff;
      else if (u < 0.03f)
        d[i] = -1.0f;
      else if (u < 0.04f)
        d[i] = 0.0f;
      mask[i] = unit(rng) < 0.3f ? 1 + trial : 0;
    }
    KernelOptions k;
    k.gt_min_m = 0.1;
    k.gt_max_m = trial % 2 ? 10.0 : 100.0;
    k.gt_bounds_inclusive = trial == 3;
    k.clip = trial % 3 != 0;
    k.clip_min_m = k.gt_min_m;
    k.clip_max_m = k.gt_max_m;
    k.invalid = trial % 2 ? InvalidPredictionPolicy::kExclude : InvalidPredictionPolicy::kClamp;
    k.clamp_min_m = 0.1;
    k.clamp_max_m = k.gt_max_m;
    if (trial >= 4) k.crop = PixelRect{3, 2, w - 5, h - 1};
    const ImageSums sums = AccumulateImage(d.data(), g.data(), mask.data(), w, h, k);

    ReferenceRegion ref_f, ref_b;
    int64_t nan = 0, inf = 0, nonpos = 0;
    const PixelRect crop = k.crop.x1 == 0 ? PixelRect{0, 0, w, h} : k.crop;
    for (int y = crop.y0; y < crop.y1; ++y) {
      for (int x = crop.x0; x < crop.x1; ++x) {
        const int i = y * w + x;
        const double gv = g[i];
        const bool ok = k.gt_bounds_inclusive ? (gv >= k.gt_min_m && gv <= k.gt_max_m)
                                              : (gv > k.gt_min_m && gv < k.gt_max_m);
        if (!ok) continue;
        double dv = d[i];
        if (std::isnan(dv) || std::isinf(dv) || dv <= 0) {
          if (std::isnan(dv))
            ++nan;
          else if (std::isinf(dv))
            ++inf;
          else
            ++nonpos;
          if (k.invalid == InvalidPredictionPolicy::kExclude) continue;
          dv = (std::isinf(dv) && dv > 0) ? k.clamp_max_m : k.clamp_min_m;
        }
        if (k.clip) dv = std::min(std::max(dv, k.clip_min_m), k.clip_max_m);
        ReferenceRegion& region = mask[i] > 0 ? ref_f : ref_b;
        region.d.push_back(static_cast<float>(dv));
        region.g.push_back(gv);
      }
    }
    EXPECT_EQ(sums.pred_nan, nan);
    EXPECT_EQ(sums.pred_inf, inf);
    EXPECT_EQ(sums.pred_nonpositive, nonpos);
    const bool sq2 = trial == 2;
    const SqRelVariant variant = sq2 ? SqRelVariant::kOverGtSquared : SqRelVariant::kOverGt;
    ExpectClose(FinalizeMetrics(sums.f, variant), ref_f.Metrics(sq2), "F");
    ExpectClose(FinalizeMetrics(sums.b, variant), ref_b.Metrics(sq2), "B");
    MetricSums fb = sums.f;
    fb.Add(sums.b);
    ReferenceRegion ref_fb = ref_f;
    ref_fb.d.insert(ref_fb.d.end(), ref_b.d.begin(), ref_b.d.end());
    ref_fb.g.insert(ref_fb.g.end(), ref_b.g.begin(), ref_b.g.end());
    ExpectClose(FinalizeMetrics(fb, variant), ref_fb.Metrics(sq2), "F+B");
  }
}

TEST_P(FusedKernel, HandComputedValuesOnBothKernels) {
  const DepthMetrics m = Eval({1.1f, 2.0f, 3.0f, 6.0f, 1.25f}, {1.0f, 2.0f, 4.0f, 5.0f, 1.0f});
  EXPECT_EQ(m.num_pixels, 5);
  EXPECT_NEAR(m.abs_rel, (0.1 + 0.0 + 0.25 + 0.2 + 0.25) / 5, 1e-6);
  EXPECT_DOUBLE_EQ(m.delta1, 0.6);
}

// Exact rational test of max(a, b) < (num / den) * min(a, b) for positive floats: both are
// m * 2^e with 24-bit integer m, compared as integers at a common exponent.
bool ExactlyWithin(float a, float b, uint64_t num, uint64_t den) {
  const float hi = std::max(a, b), lo = std::min(a, b);
  int e_hi = 0, e_lo = 0;
  const uint64_t m_hi = static_cast<uint64_t>(std::ldexp(std::frexp(hi, &e_hi), 24));
  const uint64_t m_lo = static_cast<uint64_t>(std::ldexp(std::frexp(lo, &e_lo), 24));
  const int shift = e_hi - e_lo;  // >= 0 since hi >= lo; the values here are within 2^3
  EXPECT_LT(shift, 8);
  return (den * m_hi) << shift < num * m_lo;
}

// Quantised depth as on TUM (PNG / 5000) with nearest-fill-like predictions that copy other
// quantised values: many ratios are 5/4 (and 25/16, 125/64) of the stored integers. The count
// must be the exact one on the decoded floats, on both kernels; a float ratio rounds many
// near-ties onto 1.25f and drops or keeps them by accident.
TEST_P(FusedKernel, DeltaIsExactOnQuantisedTumDepth) {
  SCOPED_TRACE(KernelInstructionSet());
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> base(400, 3000), pick(0, 6);  // values <= 46875
  std::vector<float> g, d;
  int exact_ties = 0;
  for (int i = 0; i < 3001; ++i) {  // odd: the row tail is exercised too
    const int k = base(rng);
    int vg = 0, vd = 0;
    switch (pick(rng)) {
      case 0:
        vg = 4 * k, vd = 5 * k;
        break;  // d / g = 5/4
      case 1:
        vg = 5 * k, vd = 4 * k;
        break;  // g / d = 5/4
      case 2:
        vg = 16 * k / 4, vd = 25 * k / 4;
        break;
      case 3:
        vg = 64 * k / 8, vd = 125 * k / 8;
        break;
      case 4:
        vg = 4 * k, vd = 5 * k - 1;
        break;  // just inside
      case 5:
        vg = 4 * k, vd = 5 * k + 1;
        break;  // just outside
      default:
        vg = 4 * k, vd = 4 * k + pick(rng);
        break;
    }
    // Decoded as core_io decodes png16: float(value / 5000.0).
    g.push_back(static_cast<float>(vg / 5000.0));
    d.push_back(static_cast<float>(vd / 5000.0));
    exact_ties +=
        4.0 * std::max<double>(g.back(), d.back()) == 5.0 * std::min<double>(g.back(), d.back());
  }
  EXPECT_GT(exact_ties, 50);  // the decoded floats themselves are often exactly 5/4 apart
  int64_t want1 = 0, want2 = 0, want3 = 0;
  for (size_t i = 0; i < g.size(); ++i) {
    want1 += ExactlyWithin(d[i], g[i], 5, 4);
    want2 += ExactlyWithin(d[i], g[i], 25, 16);
    want3 += ExactlyWithin(d[i], g[i], 125, 64);
  }
  const KernelOptions k = PlainOptions();
  const ImageSums sums =
      AccumulateImage(d.data(), g.data(), nullptr, static_cast<int>(g.size()), 1, k);
  EXPECT_EQ(sums.b.n, static_cast<int64_t>(g.size()));
  EXPECT_EQ(sums.b.delta1, want1);
  EXPECT_EQ(sums.b.delta2, want2);
  EXPECT_EQ(sums.b.delta3, want3);
  MetricSums reference;
  for (size_t i = 0; i < g.size(); ++i) AddPixelReference(d[i], g[i], &reference);
  EXPECT_EQ(reference.delta1, want1);
  EXPECT_EQ(reference.delta2, want2);
  EXPECT_EQ(reference.delta3, want3);
  // Exact ties are outside: d = 1.25 g and g = 1.25 d, and 1.25^2, 1.25^3, on both kernels.
  const DepthMetrics m =
      Eval({1.25f, 1.0f, 2.0f, 1.5625f, 1.953125f, 1.0f}, {1.0f, 1.25f, 2.5f, 1.0f, 1.0f, 1.0f});
  EXPECT_DOUBLE_EQ(m.delta1, 1.0 / 6);  // only 1 / 1
  EXPECT_DOUBLE_EQ(m.delta2, 4.0 / 6);  // not 1.5625 and 1.953125
  EXPECT_DOUBLE_EQ(m.delta3, 5.0 / 6);  // not 1.953125
}

// Floats a few ulps either side of each threshold, over many magnitudes: the kernel's count is
// the exact one.
TEST_P(FusedKernel, DeltaIsExactNearEveryThreshold) {
  SCOPED_TRACE(KernelInstructionSet());
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> depth(0.11f, 70.0f);
  std::uniform_int_distribution<int> ulps(-3, 3), which(0, 5);
  const double thresholds[3] = {1.25, 1.5625, 1.953125};
  std::vector<float> g, d;
  for (int i = 0; i < 4099; ++i) {
    const float base = depth(rng);
    const int w = which(rng);
    float other = static_cast<float>(base * thresholds[w % 3]);
    for (int u = ulps(rng); u != 0; u += u > 0 ? -1 : 1) {
      other = std::nextafter(other, u > 0 ? 1e9f : 0.0f);
    }
    if (other >= 99.0f) other = base;
    (w < 3 ? g : d).push_back(base);
    (w < 3 ? d : g).push_back(other);
  }
  int64_t want[3] = {0, 0, 0};
  for (size_t i = 0; i < g.size(); ++i) {
    want[0] += ExactlyWithin(d[i], g[i], 5, 4);
    want[1] += ExactlyWithin(d[i], g[i], 25, 16);
    want[2] += ExactlyWithin(d[i], g[i], 125, 64);
  }
  const ImageSums sums =
      AccumulateImage(d.data(), g.data(), nullptr, static_cast<int>(g.size()), 1, PlainOptions());
  ASSERT_EQ(sums.b.n, static_cast<int64_t>(g.size()));
  EXPECT_EQ(sums.b.delta1, want[0]);
  EXPECT_EQ(sums.b.delta2, want[1]);
  EXPECT_EQ(sums.b.delta3, want[2]);
}

TEST_P(FusedKernel, DoubleSumsStayAccurateOverManyPixels) {
  // 4 Mpixel of constant error: float accumulation would drift by ~1e-2 relative.
  const int w = 2048, h = 2048;
  std::vector<float> g(static_cast<size_t>(w) * h, 3.0f), d(g.size(), 3.3f);
  const ImageSums sums = AccumulateImage(d.data(), g.data(), nullptr, w, h, PlainOptions());
  const DepthMetrics m = FinalizeMetrics(sums.b, SqRelVariant::kOverGt);
  EXPECT_EQ(m.num_pixels, static_cast<int64_t>(w) * h);
  EXPECT_NEAR(m.abs_rel, 0.1, 1e-6);
  EXPECT_NEAR(m.mae_m, 0.3, 1e-6);
}

// The AVX-512 kernel computes 16 pixels at a time and sums them as two vectors of 8: the sums
// must be those of the AVX2 kernel bit for bit, with and without bins, on rows whose length
// leaves an odd vector of 8 and a tail.
TEST(FusedKernel, Avx512SumsEqualAvx2BitForBit) {
  if (!ForceKernel("avx512") || !ForceKernel("avx2")) {
    ForceKernel("");
    GTEST_SKIP() << "this CPU lacks AVX2 or AVX-512";
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> depth(0.05f, 12.0f), noise(-0.5f, 0.5f), unit(0.0f, 1.0f);
  const std::vector<double> edges = {0.5, 2.0, 4.0, 8.0};
  for (const int w : {8, 24, 41, 203, 640}) {
    const int h = 13;
    std::vector<float> g(w * h), d(w * h);
    std::vector<uint16_t> mask(w * h);
    for (int i = 0; i < w * h; ++i) {
      g[i] = unit(rng) < 0.1f ? 0.0f : depth(rng);
      d[i] = unit(rng) < 0.02f ? (unit(rng) < 0.5f ? kNaNf : -1.0f) : g[i] * std::exp(noise(rng));
      mask[i] = (i % w) > w / 3 && (i % w) < w / 2 + 3 ? 1 : 0;  // F in part of each row
    }
    KernelOptions k;
    k.crop = w > 100 ? PixelRect{3, 1, w - 2, h} : PixelRect{};
    ImageSums sums[2];
    std::vector<ImageSums> bins[2];
    for (int kernel = 0; kernel < 2; ++kernel) {
      ASSERT_TRUE(ForceKernel(kernel == 0 ? "avx2" : "avx512"));
      sums[kernel] = AccumulateImageWithBins(d.data(), g.data(), mask.data(), w, h, k, edges,
                                             &bins[kernel]);
    }
    ForceKernel("");
    const auto same = [](const MetricSums& a, const MetricSums& b) {
      return std::memcmp(&a, &b, sizeof(MetricSums)) == 0;
    };
    EXPECT_TRUE(same(sums[0].f, sums[1].f)) << "width " << w << " F";
    EXPECT_TRUE(same(sums[0].b, sums[1].b)) << "width " << w << " B";
    EXPECT_EQ(sums[0].pred_nan, sums[1].pred_nan) << "width " << w;
    for (size_t b = 0; b < edges.size(); ++b) {
      EXPECT_TRUE(same(bins[0][b].f, bins[1][b].f)) << "width " << w << " bin " << b << " F";
      EXPECT_TRUE(same(bins[0][b].b, bins[1][b].b)) << "width " << w << " bin " << b << " B";
    }
  }
}

TEST(Protocol, Crops) {
  const PixelRect matlab = CropRectangle("eigen_matlab", 640, 480);
  EXPECT_EQ(matlab.x1 - matlab.x0, 561);
  EXPECT_EQ(matlab.y1 - matlab.y0, 427);
  EXPECT_EQ(matlab.x0, 40);
  EXPECT_EQ(matlab.y0, 44);
  const PixelRect py = CropRectangle("eigen_py", 640, 480);
  EXPECT_EQ(py.x1 - py.x0, 560);
  EXPECT_EQ(py.y1 - py.y0, 426);
  EXPECT_EQ(py.x0, 41);
  EXPECT_EQ(py.y0, 45);
  // monodepth2's KITTI crop at 375x1242: rows 153..371, cols 44..1197.
  const PixelRect garg = CropRectangle("garg", 1242, 375);
  EXPECT_EQ(garg.y0, 153);
  EXPECT_EQ(garg.y1, 371);
  EXPECT_EQ(garg.x0, 44);
  EXPECT_EQ(garg.x1, 1197);
  EXPECT_THROW(CropRectangle("eigen_py", 320, 240), Error);
}

TEST(Protocol, NamedProtocolsAndResolution) {
  const ResolvedProtocol dnd = ResolveProtocol(ProtocolByName("dnd"), {0.2, 20.0});
  EXPECT_EQ(dnd.gt_min_m, 0.2);
  EXPECT_EQ(dnd.gt_max_m, 20.0);
  EXPECT_EQ(dnd.gt_range_source, "split.json");
  const ResolvedProtocol bts = ResolveProtocol(ProtocolByName("bts_nyu"), {0.2, 20.0});
  EXPECT_EQ(bts.gt_min_m, 1e-3);
  EXPECT_EQ(bts.gt_max_m, 10.0);
  EXPECT_EQ(bts.protocol.crop, "eigen_py");
  const ResolvedProtocol kitti = ResolveProtocol(ProtocolByName("kitti_devkit"), {0.2, 20.0});
  EXPECT_EQ(kitti.protocol.sq_rel, "over_gt_squared");
  EXPECT_TRUE(std::isinf(kitti.gt_max_m));
  EXPECT_EQ(ProtocolByName("monodepth2").crop, "garg");
  EXPECT_EQ(ProtocolByName("void").gt_max_m, 5.0);
  EXPECT_THROW(ProtocolByName("nyu"), Error);
  // JSON round trip keeps every field.
  const ResolvedProtocol back = ResolvedProtocolFromJson(ResolvedProtocolToJson(kitti), "test");
  EXPECT_EQ(ResolvedProtocolToJson(back), ResolvedProtocolToJson(kitti));
  EXPECT_NE(DescribeProtocol(kitti).find("(d-g)^2 / g^2"), std::string::npos);
  EvalProtocol bad;
  bad.crop = "eigen";
  EXPECT_THROW(bad.Check(), Error);
}

// --rmse-log: the three definitions give their own numbers from the same sums, and dnd_paper
// names the definitions the paper's values fit.
TEST(Protocol, RmseLogVariants) {
  MetricSums sums;
  AddPixelReference(2.0, 1.0, &sums);   // e = ln 2
  AddPixelReference(1.0, 1.0, &sums);   // e = 0
  AddPixelReference(1.0, 10.0, &sums);  // e = -ln 10
  const double ln2 = std::log(2.0), ln10 = std::log(10.0);
  const double rms_ln = std::sqrt((ln2 * ln2 + ln10 * ln10) / 3);
  EXPECT_NEAR(FinalizeMetrics(sums, SqRelVariant::kOverGt).rmse_log, rms_ln, 1e-12);
  EXPECT_NEAR(FinalizeMetrics(sums, SqRelVariant::kOverGt, RmseLogVariant::kLog10).rmse_log,
              rms_ln / ln10, 1e-12);
  const DepthMetrics abs10 =
      FinalizeMetrics(sums, SqRelVariant::kOverGt, RmseLogVariant::kAbsLog10);
  EXPECT_NEAR(abs10.rmse_log, (std::log10(2.0) + 1.0) / 3, 1e-12);
  EXPECT_DOUBLE_EQ(abs10.rmse_log, abs10.log10);
  EXPECT_NEAR(abs10.silog, FinalizeMetrics(sums, SqRelVariant::kOverGt).silog, 1e-12);

  EXPECT_EQ(ProtocolByName("dnd").rmse_log, "ln");
  const EvalProtocol paper = ProtocolByName("dnd_paper");
  EXPECT_EQ(paper.rmse_log, "abs_log10");
  EXPECT_EQ(paper.sq_rel, "over_gt_squared");
  EXPECT_EQ(RmseLogVariantOf(paper), RmseLogVariant::kAbsLog10);
  const ResolvedProtocol resolved = ResolveProtocol(paper, {0.1, 50.0});
  EXPECT_NE(DescribeProtocol(resolved).find("RMSE log: mean(|log10 d - log10 g|)"),
            std::string::npos);
  nlohmann::json json = ResolvedProtocolToJson(resolved);
  EXPECT_EQ(json.at("rmse_log"), "abs_log10");
  EXPECT_EQ(ResolvedProtocolFromJson(json, "t").protocol.rmse_log, "abs_log10");
  json.erase("rmse_log");  // a RESULT.json from before the field existed
  EXPECT_EQ(ResolvedProtocolFromJson(json, "t").protocol.rmse_log, "ln");
  json["rmse_log"] = "log2";
  EXPECT_THROW(ResolvedProtocolFromJson(json, "t"), Error);
  EvalProtocol bad;
  bad.rmse_log = "log";
  EXPECT_THROW(bad.Check(), Error);
}

// Known evaluator mistake: an alignment mode that is documented but not implemented. Each
// mode must recover the transform it claims to fit.
TEST(Alignment, EveryModeDoesWhatItSays) {
  const int w = 16, h = 8;
  DepthMap gt(w, h, 1, 0.0f);
  for (int i = 0; i < w * h; ++i) gt.data[i] = 1.0f + 0.05f * i;
  KernelOptions k = PlainOptions();
  // median: prediction = gt / 3.
  DepthMap pred = gt;
  for (float& v : pred.data) v /= 3.0f;
  AlignmentResult a =
      AlignPrediction(&pred, gt, PredictionKind::kRelativeDepth, AlignmentMode::kMedian, k);
  EXPECT_NEAR(a.scale, 3.0, 1e-5);
  EXPECT_EQ(a.num_pixels, w * h);
  for (int i = 0; i < w * h; ++i) EXPECT_NEAR(pred.data[i], gt.data[i], 1e-4);
  // lsq in depth: prediction = (gt - 0.5) / 2.
  pred = gt;
  for (float& v : pred.data) v = (v - 0.5f) / 2.0f;
  a = AlignPrediction(&pred, gt, PredictionKind::kRelativeDepth, AlignmentMode::kLeastSquaresDepth,
                      k);
  EXPECT_NEAR(a.scale, 2.0, 1e-4);
  EXPECT_NEAR(a.shift, 0.5, 1e-4);
  for (int i = 0; i < w * h; ++i) EXPECT_NEAR(pred.data[i], gt.data[i], 1e-4);
  // lsq_inverse: an inverse-depth prediction q = 4 / gt + 0.1.
  pred = gt;
  for (float& v : pred.data) v = 4.0f / v + 0.1f;
  a = AlignPrediction(&pred, gt, PredictionKind::kRelativeInverseDepth,
                      AlignmentMode::kLeastSquaresInverse, k);
  EXPECT_NEAR(a.scale, 0.25, 1e-4);
  EXPECT_NEAR(a.shift, -0.025, 1e-4);
  for (int i = 0; i < w * h; ++i) EXPECT_NEAR(pred.data[i], gt.data[i], 1e-3);
  // none on inverse depth: just inverts.
  pred = gt;
  for (float& v : pred.data) v = 1.0f / v;
  a = AlignPrediction(&pred, gt, PredictionKind::kRelativeInverseDepth, AlignmentMode::kNone, k);
  EXPECT_EQ(a.scale, 1.0);
  for (int i = 0; i < w * h; ++i) EXPECT_NEAR(pred.data[i], gt.data[i], 1e-4);
  // auto picks by kind.
  EXPECT_EQ(ResolveAlignmentMode("auto", PredictionKind::kMetricDepth), AlignmentMode::kNone);
  EXPECT_EQ(ResolveAlignmentMode("auto", PredictionKind::kRelativeDepth), AlignmentMode::kMedian);
  EXPECT_EQ(ResolveAlignmentMode("auto", PredictionKind::kRelativeInverseDepth),
            AlignmentMode::kLeastSquaresInverse);
}

TEST(Alignment, FitsOnlyValidPixelsAndKeepsInvalidOnes) {
  DepthMap gt(4, 1, 1, 2.0f), pred(4, 1, 1, 1.0f);
  gt.data[3] = 0.0f;     // no ground truth: ignored by the fit
  pred.data[3] = 50.0f;  // would pull the median if it were used
  pred.data[2] = kNaNf;  // invalid stays invalid for the kernel to count
  const AlignmentResult a = AlignPrediction(&pred, gt, PredictionKind::kRelativeDepth,
                                            AlignmentMode::kMedian, PlainOptions());
  EXPECT_EQ(a.num_pixels, 2);
  EXPECT_NEAR(a.scale, 2.0, 1e-6);
  EXPECT_TRUE(std::isnan(pred.data[2]));
}

TEST(Bootstrap, SeededAndSensible) {
  std::vector<std::vector<double>> values(1);
  for (int i = 0; i < 200; ++i) values[0].push_back(i % 10);
  BootstrapOptions options;
  options.samples = 500;
  options.seed = 7;
  const auto a = BootstrapMeanIntervals(values, options);
  const auto b = BootstrapMeanIntervals(values, options);
  EXPECT_EQ(a[0], b[0]);  // same seed, same interval
  EXPECT_LT(a[0].first, 4.5);
  EXPECT_GT(a[0].second, 4.5);
  EXPECT_GT(a[0].first, 3.5);
  EXPECT_LT(a[0].second, 5.5);
  options.seed = 8;
  EXPECT_NE(BootstrapMeanIntervals(values, options)[0], a[0]);
  options.samples = 0;
  EXPECT_TRUE(std::isnan(BootstrapMeanIntervals(values, options)[0].first));
}

}  // namespace
}  // namespace dnd
