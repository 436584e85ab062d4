#include "metrics/depth_metrics.h"

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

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

// The float terms summed per region: |rel|, rel*diff, rel^2, diff^2, e^2, e, |e|, |diff|,
// |inv|, inv^2 (rel = (d-g)/g, inv = 1/g - 1/d, e = ln(d/g)).
constexpr int kTerms = 10;
// The exact counts per region: n, delta1, delta2, delta3.
constexpr int kCounts = 4;

// Ground truth is valid when gmin <= g <= gmax (exclusive bounds are moved to the next float
// inside, the same test for floats, so that the kernel has one comparison for both).
struct RowParams {
  float gmin, gmax, lo, hi, cmin, cmax;
  bool clip, exclude;
};

// Float lane partial sums of at most kBlock vectors of N lanes are added to the double sums.
constexpr int kBlock = 16;

// What the row passes add to, per region (0 = F, 1 = B): double sums and exact counts.
struct RowSums {
  double sums[2][kTerms] = {};
  int64_t counts[2][kCounts] = {};
};

// The ground-truth depth bins accumulated in the same pass: bin b holds lo[b] <= g < hi[b].
struct RowBins {
  int num = 0;
  float lo[kMaxFusedDepthBins];
  float hi[kMaxFusedDepthBins];
  RowSums* sums = nullptr;  // [num]
};

#define DND_INLINE inline __attribute__((always_inline))

// The row kernel once per instruction set, each compiled for it.
namespace portable {
#include "metrics/depth_kernel_row.inc"
}  // namespace portable

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define DND_HAVE_AVX2_KERNEL 1
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
namespace avx2 {
#include "metrics/depth_kernel_row.inc"
}  // namespace avx2
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
namespace avx512 {
#include "metrics/depth_kernel_row.inc"
}  // namespace avx512
#pragma GCC pop_options
#endif

using RowFunction = void (*)(const float*, const float*, const uint16_t*, int, int,
                             const RowParams&, RowSums*, int64_t (&)[3], const RowBins*);

struct RowKernel {
  RowFunction function;
  int width;  // pixels per summed vector (rows are processed in multiples of it)
  const char* name;
};

const RowKernel kBaselineKernel = {portable::ProcessRow<4, 4>, 4, "baseline (4 lanes)"};
#ifdef DND_HAVE_AVX2_KERNEL
const RowKernel kAvx2Kernel = {avx2::ProcessRow<8, 8>, 8, "avx2 (8 lanes)"};
// AVX-512 computes 16 pixels per instruction and sums them as two vectors of 8.
const RowKernel kAvx512Kernel = {avx512::ProcessRow<8, 16>, 8, "avx512 (16 lanes, summed as 8)"};
#endif

// The kernels this CPU runs, best first.
std::vector<const RowKernel*> SupportedRowKernels() {
  std::vector<const RowKernel*> kernels;
#ifdef DND_HAVE_AVX2_KERNEL
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq")) {
    kernels.push_back(&kAvx512Kernel);
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    kernels.push_back(&kAvx2Kernel);
  }
#endif
  kernels.push_back(&kBaselineKernel);
  return kernels;
}

std::atomic<const RowKernel*> forced_kernel{nullptr};

const RowKernel& ActiveRowKernel() {
  static const RowKernel* const best = SupportedRowKernels().front();
  const RowKernel* forced = forced_kernel.load();
  return forced != nullptr ? *forced : *best;
}

void AddTerms(const RowSums& s, int r, MetricSums* m) {
  m->n += s.counts[r][0];
  m->abs_rel += s.sums[r][0];
  m->sq_rel_gt += s.sums[r][1];
  m->sq_rel_gt2 += s.sums[r][2];
  m->sq_err += s.sums[r][3];
  m->log_sq += s.sums[r][4];
  m->log_sum += s.sums[r][5];
  m->log_abs += s.sums[r][6];
  m->abs_err += s.sums[r][7];
  m->inv_abs += s.sums[r][8];
  m->inv_sq += s.sums[r][9];
  m->delta1 += s.counts[r][1];
  m->delta2 += s.counts[r][2];
  m->delta3 += s.counts[r][3];
}

}  // namespace

const char* KernelInstructionSet() { return ActiveRowKernel().name; }

void ForceBaselineKernel(bool force) { forced_kernel.store(force ? &kBaselineKernel : nullptr); }

bool ForceKernel(const std::string& name) {
  if (name.empty()) {
    forced_kernel.store(nullptr);
    return true;
  }
  for (const RowKernel* kernel : SupportedRowKernels()) {
    if (std::string(kernel->name).rfind(name + " ", 0) == 0) {
      forced_kernel.store(kernel);
      return true;
    }
  }
  return false;
}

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
  if (!options.gt_bounds_inclusive) {  // g > gmin and g < gmax
    p.gmin = std::nextafter(p.gmin, std::numeric_limits<float>::infinity());
    p.gmax = std::nextafter(p.gmax, -std::numeric_limits<float>::infinity());
  }
  p.lo = static_cast<float>(options.clip_min_m);
  p.hi = static_cast<float>(std::min<double>(options.clip_max_m, FLT_MAX));
  p.cmin = static_cast<float>(options.clamp_min_m);
  p.cmax = static_cast<float>(std::min<double>(options.clamp_max_m, FLT_MAX));
  p.clip = options.clip;
  p.exclude = options.invalid == InvalidPredictionPolicy::kExclude;
  const RowKernel& kernel = ActiveRowKernel();
  RowSums sums;
  int64_t invalid[3] = {0, 0, 0};
  RowBins bins;
  RowSums bsums[kMaxFusedDepthBins];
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
      kernel.function(gt + row, pred + row, mrow, crop.x0, crop.x0 + body, p, &sums, invalid,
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
      kernel.function(gtail, ptail, mrow != nullptr ? mtail : nullptr, 0, kernel.width, p, &sums,
                      invalid, row_bins);
    }
  }
  AddTerms(sums, 0, &out.f);
  AddTerms(sums, 1, &out.b);
  out.pred_nan = invalid[0];
  out.pred_inf = invalid[1];
  out.pred_nonpositive = invalid[2];
  if (bin_sums != nullptr) {
    bin_sums->assign(static_cast<size_t>(bins.num), ImageSums());
    for (int b = 0; b < bins.num; ++b) {
      AddTerms(bsums[b], 0, &(*bin_sums)[b].f);
      AddTerms(bsums[b], 1, &(*bin_sums)[b].b);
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
  portable::Vec<4>::F x;
  std::memcpy(&x, in, sizeof(x));
  const portable::Vec<4>::F r = portable::LogN<4>(x);
  std::memcpy(out, &r, sizeof(r));
}

}  // namespace dnd
