// Turning a raw prediction into metric depth: inversion and per-image alignment.
#pragma once

#include <string>

#include "core/image.h"
#include "metrics/depth_metrics.h"
#include "metrics/prediction.h"

namespace dnd {

// How a raw prediction is fitted to the ground truth of its image.
enum class AlignmentMode {
  // Values are used as they are (metric depth).
  kNone,
  // depth *= median(g) / median(depth) (monodepth2, Metric3D).
  kMedian,
  // depth = s * depth + t, least squares in depth.
  kLeastSquaresDepth,
  // depth = 1 / (s * inverse + t), least squares in inverse depth (robustmvd).
  kLeastSquaresInverse,
};

// Returns "none", "median", "lsq" or "lsq_inverse".
std::string AlignmentModeName(AlignmentMode mode);

// Resolves a protocol's alignment name ("auto" uses `kind`); throws dnd::Error for unknown.
AlignmentMode ResolveAlignmentMode(const std::string& name, PredictionKind kind);

// What the alignment of one image did.
struct AlignmentResult {
  AlignmentMode mode = AlignmentMode::kNone;
  double scale = 1.0;
  double shift = 0.0;
  // Pixels the fit used (valid ground truth in the crop, finite positive prediction).
  int64_t num_pixels = 0;
  // True when a least-squares fit was degenerate and median scaling was used instead.
  bool fell_back_to_median = false;
};

// Converts `pred` in place from `kind` to metric depth and aligns it with `mode`, fitting over
// the pixels the kernel would evaluate (valid ground truth inside the crop, both regions).
// Non-finite or non-positive values stay invalid (the kernel counts them). With no usable
// pixel the prediction is left unscaled (scale 1).
AlignmentResult AlignPrediction(DepthMap* pred, const DepthMap& gt, PredictionKind kind,
                                AlignmentMode mode, const KernelOptions& options);

}  // namespace dnd
