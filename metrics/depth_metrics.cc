#include "metrics/depth_metrics.h"

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>

#include "util/error.h"

// GCC notes that 32-byte vector arguments change the ABI; they never cross a non-inlined
// call here (the AVX2 helpers are always inlined into target-specific functions).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace dnd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kLn10 = 2.302585092994045684;
// The delta thresholds 1.25, 1.25^2 and 1.25^3: exact in binary (5^k / 4^k), and their product
// with a float is exact in double (at most 24 + 7 significant bits).
constexpr double kDelta1 = 1.25;
constexpr double kDelta2 = 1.5625;
constexpr double kDelta3 = 1.953125;

}  // namespace

const std::vector<MetricField>& MetricFields() {
  static const std::vector<MetricField> fields = {
      {"abs_rel", "Abs Rel", &DepthMetrics::abs_rel, false},
      {"sq_rel", "Sq Rel", &DepthMetrics::sq_rel, false},
      {"rmse_m", "RMSE", &DepthMetrics::rmse_m, false},
      {"rmse_log", "RMSE log", &DepthMetrics::rmse_log, false},
      {"delta1", "d1", &DepthMetrics::delta1, true},
      {"delta2", "d2", &DepthMetrics::delta2, true},
      {"delta3", "d3", &DepthMetrics::delta3, true},
      {"mae_m", "MAE", &DepthMetrics::mae_m, false},
      {"imae_per_km", "iMAE", &DepthMetrics::imae_per_km, false},
      {"irmse_per_km", "iRMSE", &DepthMetrics::irmse_per_km, false},
      {"silog", "SILog", &DepthMetrics::silog, false},
      {"log10", "log10", &DepthMetrics::log10, false},
  };
  return fields;
}

void MetricSums::Add(const MetricSums& o) {
  n += o.n;
  abs_rel += o.abs_rel;
  sq_rel_gt += o.sq_rel_gt;
  sq_rel_gt2 += o.sq_rel_gt2;
  sq_err += o.sq_err;
  log_sq += o.log_sq;
  log_sum += o.log_sum;
  log_abs += o.log_abs;
  abs_err += o.abs_err;
  inv_abs += o.inv_abs;
  inv_sq += o.inv_sq;
  delta1 += o.delta1;
  delta2 += o.delta2;
  delta3 += o.delta3;
}

DepthMetrics FinalizeMetrics(const MetricSums& s, SqRelVariant sq_rel, RmseLogVariant rmse_log) {
  DepthMetrics m;
  m.num_pixels = s.n;
  if (s.n == 0) {
    for (const MetricField& field : MetricFields()) m.*field.member = kNaN;
    return m;
  }
  const double n = static_cast<double>(s.n);
  m.abs_rel = s.abs_rel / n;
  m.sq_rel = (sq_rel == SqRelVariant::kOverGt ? s.sq_rel_gt : s.sq_rel_gt2) / n;
  m.rmse_m = std::sqrt(s.sq_err / n);
  m.rmse_log = rmse_log == RmseLogVariant::kLn      ? std::sqrt(s.log_sq / n)
               : rmse_log == RmseLogVariant::kLog10 ? std::sqrt(s.log_sq / n) / kLn10
                                                    : s.log_abs / n / kLn10;
  m.delta1 = static_cast<double>(s.delta1) / n;
  m.delta2 = static_cast<double>(s.delta2) / n;
  m.delta3 = static_cast<double>(s.delta3) / n;
  m.mae_m = s.abs_err / n;
  m.imae_per_km = 1000.0 * s.inv_abs / n;
  m.irmse_per_km = 1000.0 * std::sqrt(s.inv_sq / n);
  const double mean_log = s.log_sum / n;
  m.silog = 100.0 * std::sqrt(std::max(0.0, s.log_sq / n - mean_log * mean_log));
  m.log10 = s.log_abs / n / kLn10;
  return m;
}

void AddPixelReference(double d, double g, MetricSums* s) {
  const double diff = d - g;
  const double e = std::log(d) - std::log(g);
  const double hi = std::max(d, g);
  const double lo = std::min(d, g);
  s->n += 1;
  s->abs_rel += std::abs(diff) / g;
  s->sq_rel_gt += diff * diff / g;
  s->sq_rel_gt2 += diff * diff / (g * g);
  s->sq_err += diff * diff;
  s->log_sq += e * e;
  s->log_sum += e;
  s->log_abs += std::abs(e);
  s->abs_err += std::abs(diff);
  s->inv_abs += std::abs(1.0 / d - 1.0 / g);
  s->inv_sq += (1.0 / d - 1.0 / g) * (1.0 / d - 1.0 / g);
  s->delta1 += hi < kDelta1 * lo ? 1 : 0;
  s->delta2 += hi < kDelta2 * lo ? 1 : 0;
  s->delta3 += hi < kDelta3 * lo ? 1 : 0;
}

namespace {

// N floats / int32 / uint16 as GCC vector extensions: N = 4 is one SSE2 / NEON register,
// N = 8 one AVX2 register (used only in functions compiled for x86-64-v3 or v4).
template <int N>
struct Vec {
  typedef float F __attribute__((vector_size(4 * N)));
  typedef int32_t I __attribute__((vector_size(4 * N)));
  typedef uint16_t U __attribute__((vector_size(2 * N)));
};

#define DND_INLINE inline __attribute__((always_inline))

template <int N>
DND_INLINE typename Vec<N>::F SplatN(float x) {
  typename Vec<N>::F v;
  for (int l = 0; l < N; ++l) v[l] = x;
  return v;
}
template <int N>
DND_INLINE typename Vec<N>::I SplatNi(int32_t x) {
  typename Vec<N>::I v;
  for (int l = 0; l < N; ++l) v[l] = x;
  return v;
}

// ln(x) for positive normal floats: x = m * 2^e with m in [sqrt(1/2), sqrt(2)), then
// ln(1 + y), y = m - 1, by the Cephes single-precision minimax polynomial.
template <int N>
DND_INLINE typename Vec<N>::F LogN(typename Vec<N>::F x) {
  typedef typename Vec<N>::F F;
  typedef typename Vec<N>::I I;
  const I bits = (I)x;
  I exponent = ((bits >> 23) & SplatNi<N>(0xff)) - SplatNi<N>(127);
  F m = (F)((bits & SplatNi<N>(0x007fffff)) | SplatNi<N>(0x3f800000));  // [1, 2)
  const I big = m > SplatN<N>(1.41421356237f);
  m = (F)(((I)(m * SplatN<N>(0.5f)) & big) | ((I)m & ~big));
  exponent = exponent - big;  // big is -1 where true
  const F y = m - SplatN<N>(1.0f);
  const F z = y * y;
  F p = SplatN<N>(7.0376836292e-2f);
  p = p * y + SplatN<N>(-1.1514610310e-1f);
  p = p * y + SplatN<N>(1.1676998740e-1f);
  p = p * y + SplatN<N>(-1.2420140846e-1f);
  p = p * y + SplatN<N>(1.4249322787e-1f);
  p = p * y + SplatN<N>(-1.6668057665e-1f);
  p = p * y + SplatN<N>(2.0000714765e-1f);
  p = p * y + SplatN<N>(-2.4999993993e-1f);
  p = p * y + SplatN<N>(3.3333331174e-1f);
  const F e = __builtin_convertvector(exponent, F);
  F r = y * z * p - SplatN<N>(0.5f) * z;
  r = r + e * SplatN<N>(-2.12194440e-4f);
  return y + r + e * SplatN<N>(0.693359375f);
}

// delta masks: -1 where max(d, g) < 1.25^k * min(d, g), k = 1, 2, 3, decided exactly for float
// d and g, so that a ratio of exactly 1.25^k is never counted and float rounding of a ratio
// cannot move a near-tie across the threshold. With hi = max, lo = min and 1.25^k = num / den
// (5/4, 25/16, 125/64) the sign of den * hi - num * lo is computed without rounding error:
// den * hi is exact (a power of two); lo = lo_h + lo_l with lo_h its top 12 significant bits
// (a bit mask, exact) and lo_l the rest (exact), so num * lo_h and num * lo_l (<= 19 bits) are
// exact; t = den * hi - num * lo_h is exact when the two are within a factor 2 (Sterbenz) and
// otherwise far from 0 with the right sign; and t - num * lo_l rounds to a number of the sign
// of the exact result (0 only for an exact tie). Fused multiply-adds change nothing here, as
// every product is exact.
template <int N>
DND_INLINE void DeltaMasks(typename Vec<N>::F d, typename Vec<N>::F g,
                           typename Vec<N>::I (&masks)[3]) {
  typedef typename Vec<N>::F F;
  typedef typename Vec<N>::I I;
  const I d_above = d > g;
  const F hi = (F)(((I)d & d_above) | ((I)g & ~d_above));
  const F lo = (F)(((I)g & d_above) | ((I)d & ~d_above));
  const F lo_h = (F)((I)lo & SplatNi<N>(static_cast<int32_t>(0xfffff000u)));
  const F lo_l = lo - lo_h;
  const float num[3] = {5.0f, 25.0f, 125.0f};
  const float den[3] = {4.0f, 16.0f, 64.0f};
  for (int k = 0; k < 3; ++k) {
    const F t = hi * SplatN<N>(den[k]) - lo_h * SplatN<N>(num[k]);
    masks[k] = (t - lo_l * SplatN<N>(num[k])) < SplatN<N>(0.0f);
  }
}

// Sums per region: |rel|, rel*diff, rel^2, diff^2, e^2, e, |e|, |diff|, |inv|, inv^2,
// delta1, delta2, delta3 (rel = (d-g)/g, inv = 1/g - 1/d, e = ln(d/g)).
constexpr int kTerms = 13;

struct RowParams {
  float gmin, gmax, lo, hi, cmin, cmax;
  bool inclusive, clip, exclude;
};

// Float lane partial sums of at most kBlock vectors are added to the double sums.
constexpr int kBlock = 16;

// The ground-truth depth bins accumulated in the same pass: bin b holds lo[b] <= g < hi[b].
struct RowBins {
  int num = 0;
  float lo[kMaxFusedDepthBins];
  float hi[kMaxFusedDepthBins];
  double (*sums)[2][kTerms] = nullptr;  // [num][region][term]
  int64_t (*counts)[2] = nullptr;       // [num][region]
};

template <int N>
DND_INLINE void Flush(typename Vec<N>::F (&part)[2][kTerms], double (&sums)[2][kTerms]) {
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k < kTerms; ++k) {
      double total = 0;
      for (int l = 0; l < N; ++l) total += static_cast<double>(part[r][k][l]);
      sums[r][k] += total;
      part[r][k] = SplatN<N>(0.0f);
    }
  }
}

// One fused pass over pixels [x0, x1) of a row (x1 - x0 a multiple of N): ground-truth
// validity, invalid-prediction handling, clipping, region split (mask > 0: region 0 = F,
// else region 1 = B) and all sums. Invalid pixels are processed as d = g = 1 and masked out.
//
// With bins (kBins), each bin's sums are those this pass gives on ground truth that is NaN
// outside the bin, bit for bit: the same terms in the same lanes and blocks; vectors and blocks
// without a pixel of the bin are skipped, which only leaves out additions of +0.
template <int N, bool kBins>
DND_INLINE void ProcessRowN(const float* grow, const float* prow, const uint16_t* mrow, int x0,
                            int x1, const RowParams& p, double (&sums)[2][kTerms],
                            int64_t (&counts)[2], int64_t (&invalid)[3], const RowBins& bins) {
  typedef typename Vec<N>::F F;
  typedef typename Vec<N>::I I;
  typedef typename Vec<N>::U U;
  F part[2][kTerms];
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k < kTerms; ++k) part[r][k] = SplatN<N>(0.0f);
  }
  const F one = SplatN<N>(1.0f);
  const I one_bits = (I)one;
  const I zero_i = SplatNi<N>(0);
  I count_f = zero_i, count_b = zero_i;
  // Per bin: lane partial sums, counts, and whether the block touched it.
  F bpart[kBins ? kMaxFusedDepthBins : 1][2][kTerms];
  I bcount[kBins ? kMaxFusedDepthBins : 1][2];
  bool btouched[kBins ? kMaxFusedDepthBins : 1] = {};
  if constexpr (kBins) {
    for (int b = 0; b < bins.num; ++b) {
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < kTerms; ++k) bpart[b][r][k] = SplatN<N>(0.0f);
        bcount[b][r] = zero_i;
      }
    }
  }
  int in_block = 0;
  for (int x = x0; x < x1; x += N) {
    F g, d;
    std::memcpy(&g, grow + x, sizeof(F));
    std::memcpy(&d, prow + x, sizeof(F));
    const F g_read = g;
    I valid = p.inclusive ? ((g >= SplatN<N>(p.gmin)) & (g <= SplatN<N>(p.gmax)))
                          : ((g > SplatN<N>(p.gmin)) & (g < SplatN<N>(p.gmax)));
    const I bad = valid & ~((d > SplatN<N>(0.0f)) & (d <= SplatN<N>(FLT_MAX)));
    int64_t words[N / 2];
    std::memcpy(words, &bad, sizeof(bad));
    int64_t any = 0;
    for (int w = 0; w < N / 2; ++w) any |= words[w];
    if (any != 0) {  // rare: count and apply the policy lane by lane
      float dl[N];
      int32_t vl[N];
      std::memcpy(dl, &d, sizeof(d));
      std::memcpy(vl, &valid, sizeof(valid));
      for (int l = 0; l < N; ++l) {
        if (vl[l] == 0 || (dl[l] > 0.0f && dl[l] <= FLT_MAX)) continue;
        if (std::isnan(dl[l])) {
          ++invalid[0];
        } else if (std::isinf(dl[l])) {
          ++invalid[1];
        } else {
          ++invalid[2];
        }
        if (p.exclude) {
          vl[l] = 0;
        } else {
          dl[l] = dl[l] > 0.0f ? p.cmax : p.cmin;  // +inf -> max; NaN, <= 0, -inf -> min
        }
      }
      std::memcpy(&d, dl, sizeof(d));
      std::memcpy(&valid, vl, sizeof(valid));
    }
    if (p.clip) {
      const I below = d<SplatN<N>(p.lo), above = d> SplatN<N>(p.hi);
      d = (F)(((I)SplatN<N>(p.lo) & below) | ((I)d & ~below));
      d = (F)(((I)SplatN<N>(p.hi) & above) | ((I)d & ~above));
    }
    g = (F)(((I)g & valid) | ((I)one & ~valid));
    d = (F)(((I)d & valid) | ((I)one & ~valid));
    I fm = zero_i;
    if (mrow != nullptr) {
      U mu;
      std::memcpy(&mu, mrow + x, sizeof(U));
      fm = valid & (__builtin_convertvector(mu, I) != zero_i);
    }
    const I bm = valid & ~fm;
    count_f -= fm;  // masks are -1
    count_b -= bm;
    const F diff = d - g;
    const F rel = diff * (one / g);  // (d - g) / g
    const F ratio = one + rel;       // d / g
    const F inv = rel / d;           // 1/g - 1/d (sign irrelevant: |.| and ^2)
    const F e = LogN<N>(ratio);
    const F abs_mask = (F)SplatNi<N>(0x7fffffff);
    const F terms[kTerms - 3] = {(F)((I)rel & (I)abs_mask),
                                 rel * diff,
                                 rel * rel,
                                 diff * diff,
                                 e * e,
                                 e,
                                 (F)((I)e & (I)abs_mask),
                                 (F)((I)diff & (I)abs_mask),
                                 (F)((I)inv & (I)abs_mask),
                                 inv * inv};
    for (int k = 0; k < kTerms - 3; ++k) {
      part[0][k] += (F)((I)terms[k] & fm);
      part[1][k] += (F)((I)terms[k] & bm);
    }
    I c[3];
    DeltaMasks<N>(d, g, c);
    const I c1 = c[0] & one_bits, c2 = c[1] & one_bits, c3 = c[2] & one_bits;
    part[0][10] += (F)(c1 & fm);
    part[1][10] += (F)(c1 & bm);
    part[0][11] += (F)(c2 & fm);
    part[1][11] += (F)(c2 & bm);
    part[0][12] += (F)(c3 & fm);
    part[1][12] += (F)(c3 & bm);
    if constexpr (kBins) {
      for (int b = 0; b < bins.num; ++b) {
        const I in_bin =
            valid & (g_read >= SplatN<N>(bins.lo[b])) & (g_read < SplatN<N>(bins.hi[b]));
        int64_t bin_words[N / 2];
        std::memcpy(bin_words, &in_bin, sizeof(in_bin));
        int64_t any_in_bin = 0;
        for (int w = 0; w < N / 2; ++w) any_in_bin |= bin_words[w];
        if (any_in_bin == 0) continue;
        btouched[b] = true;
        const I bf = fm & in_bin, bb = bm & in_bin;
        bcount[b][0] -= bf;
        bcount[b][1] -= bb;
        for (int k = 0; k < kTerms - 3; ++k) {
          bpart[b][0][k] += (F)((I)terms[k] & bf);
          bpart[b][1][k] += (F)((I)terms[k] & bb);
        }
        bpart[b][0][10] += (F)(c1 & bf);
        bpart[b][1][10] += (F)(c1 & bb);
        bpart[b][0][11] += (F)(c2 & bf);
        bpart[b][1][11] += (F)(c2 & bb);
        bpart[b][0][12] += (F)(c3 & bf);
        bpart[b][1][12] += (F)(c3 & bb);
      }
    }
    if (++in_block == kBlock) {
      Flush<N>(part, sums);
      if constexpr (kBins) {
        for (int b = 0; b < bins.num; ++b) {
          if (btouched[b]) Flush<N>(bpart[b], bins.sums[b]);
          btouched[b] = false;
        }
      }
      in_block = 0;
    }
  }
  Flush<N>(part, sums);
  for (int l = 0; l < N; ++l) {
    counts[0] += count_f[l];
    counts[1] += count_b[l];
  }
  if constexpr (kBins) {
    for (int b = 0; b < bins.num; ++b) {
      if (btouched[b]) Flush<N>(bpart[b], bins.sums[b]);
      for (int l = 0; l < N; ++l) {
        bins.counts[b][0] += bcount[b][0][l];
        bins.counts[b][1] += bcount[b][1][l];
      }
    }
  }
}

// One row function per instruction set; `bins` null: no bins.
#define DND_ROW_FUNCTION(NAME, N)                                                           \
  void NAME(const float* grow, const float* prow, const uint16_t* mrow, int x0, int x1,     \
            const RowParams& p, double(&sums)[2][kTerms], int64_t(&counts)[2],              \
            int64_t(&invalid)[3], const RowBins* bins) {                                    \
    if (bins == nullptr) {                                                                  \
      ProcessRowN<N, false>(grow, prow, mrow, x0, x1, p, sums, counts, invalid, RowBins()); \
    } else {                                                                                \
      ProcessRowN<N, true>(grow, prow, mrow, x0, x1, p, sums, counts, invalid, *bins);      \
    }                                                                                       \
  }

DND_ROW_FUNCTION(ProcessRowDefault, 4)

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define DND_HAVE_AVX2_KERNEL 1
__attribute__((target("arch=x86-64-v3"))) DND_ROW_FUNCTION(ProcessRowAvx2, 8)
    __attribute__((target("arch=x86-64-v4"))) DND_ROW_FUNCTION(ProcessRowAvx512, 8)
#endif

        using RowFunction = void(*)(const float*, const float*, const uint16_t*, int, int,
                                    const RowParams&, double (&)[2][kTerms], int64_t (&)[2],
                                    int64_t (&)[3], const RowBins*);

struct RowKernel {
  RowFunction function;
  int width;  // pixels per vector
  const char* name;
};

RowKernel SelectRowKernel() {
#ifdef DND_HAVE_AVX2_KERNEL
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq")) {
    return {ProcessRowAvx512, 8, "avx512 (8 lanes)"};
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    return {ProcessRowAvx2, 8, "avx2 (8 lanes)"};
  }
#endif
  return {ProcessRowDefault, 4, "baseline (4 lanes)"};
}

std::atomic<bool> force_baseline_kernel{false};

const RowKernel& ActiveRowKernel() {
  static const RowKernel kernel = SelectRowKernel();
  static const RowKernel baseline = {ProcessRowDefault, 4, "baseline (4 lanes)"};
  return force_baseline_kernel.load() ? baseline : kernel;
}

void AddTerms(const double (&s)[kTerms], int64_t n, MetricSums* m) {
  m->n += n;
  m->abs_rel += s[0];
  m->sq_rel_gt += s[1];
  m->sq_rel_gt2 += s[2];
  m->sq_err += s[3];
  m->log_sq += s[4];
  m->log_sum += s[5];
  m->log_abs += s[6];
  m->abs_err += s[7];
  m->inv_abs += s[8];
  m->inv_sq += s[9];
  m->delta1 += std::llround(s[10]);
  m->delta2 += std::llround(s[11]);
  m->delta3 += std::llround(s[12]);
}

}  // namespace

const char* KernelInstructionSet() { return ActiveRowKernel().name; }

void ForceBaselineKernel(bool force) { force_baseline_kernel.store(force); }

namespace {

// AccumulateImage, and with `bins` (edges, size <= kMaxFusedDepthBins) their sums in `*bin_sums`.
ImageSums AccumulateImageAndBins(const float* pred, const float* gt, const uint16_t* mask,
                                 int width, int height, const KernelOptions& options,
                                 const std::vector<double>* bin_edges_m,
                                 std::vector<ImageSums>* bin_sums) {
  ImageSums out;
  PixelRect crop = options.crop;
  if (crop.x1 == 0) crop = PixelRect{0, 0, width, height};
  crop.x0 = std::clamp(crop.x0, 0, width);
  crop.x1 = std::clamp(crop.x1, crop.x0, width);
  crop.y0 = std::clamp(crop.y0, 0, height);
  crop.y1 = std::clamp(crop.y1, crop.y0, height);
  RowParams p;
  p.gmin = static_cast<float>(options.gt_min_m);
  p.gmax = static_cast<float>(std::min<double>(options.gt_max_m, FLT_MAX));
  p.lo = static_cast<float>(options.clip_min_m);
  p.hi = static_cast<float>(std::min<double>(options.clip_max_m, FLT_MAX));
  p.cmin = static_cast<float>(options.clamp_min_m);
  p.cmax = static_cast<float>(std::min<double>(options.clamp_max_m, FLT_MAX));
  p.inclusive = options.gt_bounds_inclusive;
  p.clip = options.clip;
  p.exclude = options.invalid == InvalidPredictionPolicy::kExclude;
  const RowKernel& kernel = ActiveRowKernel();
  double sums[2][kTerms] = {};
  int64_t counts[2] = {0, 0};
  int64_t invalid[3] = {0, 0, 0};
  RowBins bins;
  double bsums[kMaxFusedDepthBins][2][kTerms] = {};
  int64_t bcounts[kMaxFusedDepthBins][2] = {};
  if (bin_edges_m != nullptr) {
    const std::vector<double>& edges = *bin_edges_m;
    Check(edges.size() <= static_cast<size_t>(kMaxFusedDepthBins), "depth bins: at most ",
          kMaxFusedDepthBins, " bins in the fused pass, got ", edges.size());
    bins.num = static_cast<int>(edges.size());
    for (size_t k = 0; k < edges.size(); ++k) {
      bins.lo[k] = static_cast<float>(edges[k]);
      bins.hi[k] = k + 1 < edges.size() ? static_cast<float>(edges[k + 1])
                                        : std::numeric_limits<float>::infinity();
    }
    bins.sums = bsums;
    bins.counts = bcounts;
  }
  const RowBins* row_bins = bin_edges_m != nullptr ? &bins : nullptr;
  const int cols = crop.x1 - crop.x0;
  const int body = cols - cols % kernel.width;
  // The row tail is copied into 8-pixel buffers padded with "no ground truth".
  float gtail[8], ptail[8];
  uint16_t mtail[8];
  for (int y = crop.y0; y < crop.y1; ++y) {
    const size_t row = static_cast<size_t>(y) * width;
    const uint16_t* mrow = mask != nullptr ? mask + row : nullptr;
    if (body > 0) {
      kernel.function(gt + row, pred + row, mrow, crop.x0, crop.x0 + body, p, sums, counts, invalid,
                      row_bins);
    }
    if (body < cols) {
      for (int l = 0; l < 8; ++l) {
        const int x = crop.x0 + body + l;
        const bool in = x < crop.x1;
        gtail[l] = in ? gt[row + x] : 0.0f;
        ptail[l] = in ? pred[row + x] : 1.0f;
        mtail[l] = in && mrow != nullptr ? mrow[x] : 0;
      }
      kernel.function(gtail, ptail, mrow != nullptr ? mtail : nullptr, 0, kernel.width, p, sums,
                      counts, invalid, row_bins);
    }
  }
  AddTerms(sums[0], counts[0], &out.f);
  AddTerms(sums[1], counts[1], &out.b);
  out.pred_nan = invalid[0];
  out.pred_inf = invalid[1];
  out.pred_nonpositive = invalid[2];
  if (bin_sums != nullptr) {
    bin_sums->assign(static_cast<size_t>(bins.num), ImageSums());
    for (int b = 0; b < bins.num; ++b) {
      AddTerms(bsums[b][0], bcounts[b][0], &(*bin_sums)[b].f);
      AddTerms(bsums[b][1], bcounts[b][1], &(*bin_sums)[b].b);
    }
  }
  return out;
}

}  // namespace

ImageSums AccumulateImage(const float* pred, const float* gt, const uint16_t* mask, int width,
                          int height, const KernelOptions& options) {
  return AccumulateImageAndBins(pred, gt, mask, width, height, options, nullptr, nullptr);
}

ImageSums AccumulateImageWithBins(const float* pred, const float* gt, const uint16_t* mask,
                                  int width, int height, const KernelOptions& options,
                                  const std::vector<double>& bin_edges_m,
                                  std::vector<ImageSums>* bin_sums) {
  return AccumulateImageAndBins(pred, gt, mask, width, height, options, &bin_edges_m, bin_sums);
}

void FastLog4(const float* in, float* out) {
  Vec<4>::F x;
  std::memcpy(&x, in, sizeof(x));
  const Vec<4>::F r = LogN<4>(x);
  std::memcpy(out, &r, sizeof(r));
}

}  // namespace dnd
