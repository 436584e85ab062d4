// Per-image depth error metrics and the fused kernel that accumulates them.
//
// Definitions (d = prediction, g = ground truth, both z-depth in metres, over the valid pixels
// of one region; e = ln d - ln g):
//   abs_rel       mean(|d - g| / g)
//   sq_rel        mean((d - g)^2 / g)  (SqRelVariant::kOverGt, monodepth2, BTS, ...) or
//                 mean((d - g)^2 / g^2) (SqRelVariant::kOverGtSquared, the KITTI devkit)
//   rmse_m        sqrt(mean((d - g)^2)), metres
//   rmse_log      sqrt(mean(e^2)) (RmseLogVariant::kLn, the default), sqrt(mean((e / ln 10)^2))
//                 (kLog10) or mean(|e| / ln 10) (kAbsLog10, the same number as log10)
//   delta1/2/3    share of pixels with max(d / g, g / d) < 1.25^k, k = 1, 2, 3, strict as
//                 Eigen et al. and monodepth2 write it, and decided exactly on the values as
//                 evaluated (float): max(d, g) < 1.25^k min(d, g) as in exact (or double)
//                 arithmetic, so a ratio of exactly 1.25^k (quantised depth such as TUM's
//                 PNG / 5000, with predictions that copy quantised values) is never counted and
//                 float rounding of a ratio cannot move a near-tie across the threshold. This
//                 agrees with a float64 NumPy evaluation of the same float32 arrays
//   mae_m         mean(|d - g|), metres
//   imae_per_km   1000 * mean(|1/d - 1/g|), 1/km
//   irmse_per_km  1000 * sqrt(mean((1/d - 1/g)^2)), 1/km
//   silog         100 * sqrt(mean(e^2) - mean(e)^2) (lambda = 1, x100 as BTS and DDAD)
//   log10         mean(|log10 d - log10 g|)
// Other terms are computed per pixel in float; sums are kept in double precision (float partial
// sums over at most 16 pixels per SIMD lane, then added to double accumulators).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dnd {

// Which Sq Rel definition is reported.
enum class SqRelVariant { kOverGt, kOverGtSquared };

// Which definition the RMSE log field reports (protocol field rmse_log: ln | log10 | abs_log10).
enum class RmseLogVariant { kLn, kLog10, kAbsLog10 };

// The metrics of one region of one image (or of an aggregate); NaN when num_pixels is 0.
struct DepthMetrics {
  // Valid pixels the metrics were computed over (for means over images: the pixel total).
  int64_t num_pixels = 0;
  double abs_rel = 0;
  double sq_rel = 0;
  double rmse_m = 0;
  double rmse_log = 0;
  double delta1 = 0;
  double delta2 = 0;
  double delta3 = 0;
  double mae_m = 0;
  double imae_per_km = 0;
  double irmse_per_km = 0;
  double silog = 0;
  double log10 = 0;
};

// Describes one metric field for generic code (JSON, CSV, bootstrap, tables).
struct MetricField {
  // Field name as in DepthMetrics and in RESULT.json ("abs_rel", ...).
  const char* name;
  // Column heading in tables ("Abs Rel", ...).
  const char* heading;
  // Pointer to the member.
  double DepthMetrics::*member;
  // True for delta thresholds (higher is better).
  bool higher_is_better;
};

// Returns the twelve metric fields in table order (the paper's seven first).
const std::vector<MetricField>& MetricFields();

// Double-precision sums from which DepthMetrics are finalised; sums of regions add up.
struct MetricSums {
  int64_t n = 0;
  double abs_rel = 0;     // sum |d - g| / g
  double sq_rel_gt = 0;   // sum (d - g)^2 / g
  double sq_rel_gt2 = 0;  // sum (d - g)^2 / g^2
  double sq_err = 0;      // sum (d - g)^2
  double log_sq = 0;      // sum e^2
  double log_sum = 0;     // sum e
  double log_abs = 0;     // sum |e|
  double abs_err = 0;     // sum |d - g|
  double inv_abs = 0;     // sum |1/d - 1/g| (1/m)
  double inv_sq = 0;      // sum (1/d - 1/g)^2 (1/m^2)
  int64_t delta1 = 0;
  int64_t delta2 = 0;
  int64_t delta3 = 0;

  // Adds another region's or image's sums.
  void Add(const MetricSums& other);
};

// Turns sums into metrics (NaN metrics when sums.n == 0).
DepthMetrics FinalizeMetrics(const MetricSums& sums, SqRelVariant sq_rel,
                             RmseLogVariant rmse_log = RmseLogVariant::kLn);

// Adds one pixel pair to `sums` in double precision (the reference path, used for tests and
// for scalar tails; AccumulateImage gives the same sums up to float rounding of the terms).
void AddPixelReference(double d, double g, MetricSums* sums);

// How the kernel treats a prediction that is NaN, +-inf or <= 0 at a valid ground-truth pixel.
enum class InvalidPredictionPolicy {
  // NaN and values <= 0 (and -inf) become `clamp_min_m`, +inf becomes `clamp_max_m`.
  kClamp,
  // The pixel is left out of every region (it is still counted).
  kExclude,
};

// A half-open pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0;
  int y0 = 0;
  int x1 = 0;
  int y1 = 0;
};

// Per-pixel conventions applied by the kernel.
struct KernelOptions {
  // Ground truth is valid when gt_min_m < g < gt_max_m (or <= both with gt_bounds_inclusive).
  double gt_min_m = 0.1;
  double gt_max_m = 100.0;
  bool gt_bounds_inclusive = false;
  // Valid predictions are clipped to [clip_min_m, clip_max_m] when clip is true.
  bool clip = true;
  double clip_min_m = 0.1;
  double clip_max_m = 100.0;
  // Treatment of NaN / inf / non-positive predictions, and the values used by kClamp.
  InvalidPredictionPolicy invalid = InvalidPredictionPolicy::kClamp;
  double clamp_min_m = 0.1;
  double clamp_max_m = 100.0;
  // Only pixels inside this rectangle are evaluated (x1 = 0 means the whole image).
  PixelRect crop;
};

// The result of one fused pass over an image.
struct ImageSums {
  // Person region (mask > 0) and background (mask == 0, or every pixel without a mask).
  MetricSums f;
  MetricSums b;
  // Invalid predictions at evaluated pixels (valid ground truth inside the crop).
  int64_t pred_nan = 0;
  int64_t pred_inf = 0;
  int64_t pred_nonpositive = 0;
};

// One fused pass over an image: ground-truth validity, prediction handling, region split and
// all sums, branch-free in SIMD registers (invalid pixels are computed and masked out).
// `mask` may be null (every pixel counts as background). Sums 8 lanes (AVX2, and AVX-512,
// which computes 16 pixels at a time and gives the AVX2 sums bit for bit) when the CPU has
// them, else 4 (SSE2 / NEON); the 4- and 8-lane results agree to float rounding.
ImageSums AccumulateImage(const float* pred, const float* gt, const uint16_t* mask, int width,
                          int height, const KernelOptions& options);

// The most ground-truth depth bins AccumulateImageWithBins takes.
inline constexpr int kMaxFusedDepthBins = 8;

// AccumulateImage, and in the same pass the sums of each ground-truth depth bin k
// [bin_edges_m[k], bin_edges_m[k + 1]) (the last bin open) into `bin_sums`: bit for bit what
// AccumulateImage returns on ground truth set to NaN outside the bin (invalid-prediction
// counts are those of the whole image only). Throws dnd::Error for more than
// kMaxFusedDepthBins bins.
ImageSums AccumulateImageWithBins(const float* pred, const float* gt, const uint16_t* mask,
                                  int width, int height, const KernelOptions& options,
                                  const std::vector<double>& bin_edges_m,
                                  std::vector<ImageSums>* bin_sums);

// Returns which kernel AccumulateImage uses on this CPU ("avx2 (8 lanes)", ...).
const char* KernelInstructionSet();

// Forces the portable 4-lane kernel even where AVX2 is available (tests check both paths).
void ForceBaselineKernel(bool force);

// Forces the kernel whose KernelInstructionSet() name begins with `name` ("baseline", "avx2",
// "avx512"; "" for this CPU's best); returns false, changing nothing, when this CPU lacks it.
bool ForceKernel(const std::string& name);

// Natural logarithm of four floats at once (relative error below 2e-7 for normal inputs); the
// kernel's vectorised logarithm, exposed for tests.
void FastLog4(const float* in, float* out);

}  // namespace dnd
