#include "metrics/alignment.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <vector>

#include "util/error.h"
#include "util/statistics.h"

namespace dnd {

namespace {

bool PredOk(float p) { return p > 0.0f && p <= FLT_MAX; }

// Calls fn(pixel index) for every pixel the kernel would evaluate with a usable prediction.
template <typename Fn>
void ForEachFitPixel(const DepthMap& pred, const DepthMap& gt, const KernelOptions& options,
                     Fn fn) {
  PixelRect crop = options.crop;
  if (crop.x1 == 0) crop = PixelRect{0, 0, gt.width, gt.height};
  const double lo = options.gt_min_m, hi = options.gt_max_m;
  for (int y = std::max(0, crop.y0); y < std::min(gt.height, crop.y1); ++y) {
    for (int x = std::max(0, crop.x0); x < std::min(gt.width, crop.x1); ++x) {
      const size_t i = static_cast<size_t>(y) * gt.width + x;
      const double g = gt.data[i];
      const bool valid = options.gt_bounds_inclusive ? (g >= lo && g <= hi) : (g > lo && g < hi);
      if (valid && PredOk(pred.data[i])) fn(i);
    }
  }
}

// Least squares y ~ s * x + t; false when degenerate.
bool FitAffine(const std::vector<double>& x, const std::vector<double>& y, double* s, double* t) {
  const double n = static_cast<double>(x.size());
  if (x.size() < 2) return false;
  double sx = 0, sy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
  }
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 1e-12 * std::max(1.0, mx * mx) * n)) return false;
  *s = sxy / sxx;
  *t = my - *s * mx;
  return std::isfinite(*s) && std::isfinite(*t);
}

void ApplyMedian(DepthMap* pred, const DepthMap& gt, const KernelOptions& options,
                 AlignmentResult* result) {
  std::vector<double> d, g;
  ForEachFitPixel(*pred, gt, options, [&](size_t i) {
    d.push_back(pred->data[i]);
    g.push_back(gt.data[i]);
  });
  result->num_pixels = static_cast<int64_t>(d.size());
  if (d.empty()) return;
  const double scale = Median(&g) / Median(&d);
  result->scale = scale;
  for (float& v : pred->data) {
    if (PredOk(v)) v = static_cast<float>(v * scale);
  }
}

}  // namespace

std::string AlignmentModeName(AlignmentMode mode) {
  switch (mode) {
    case AlignmentMode::kNone:
      return "none";
    case AlignmentMode::kMedian:
      return "median";
    case AlignmentMode::kLeastSquaresDepth:
      return "lsq";
    case AlignmentMode::kLeastSquaresInverse:
      return "lsq_inverse";
  }
  return "none";
}

AlignmentMode ResolveAlignmentMode(const std::string& name, PredictionKind kind) {
  if (name == "auto") {
    switch (kind) {
      case PredictionKind::kMetricDepth:
        return AlignmentMode::kNone;
      case PredictionKind::kRelativeDepth:
        return AlignmentMode::kMedian;
      case PredictionKind::kRelativeInverseDepth:
        return AlignmentMode::kLeastSquaresInverse;
    }
  }
  if (name == "none") return AlignmentMode::kNone;
  if (name == "median") return AlignmentMode::kMedian;
  if (name == "lsq") return AlignmentMode::kLeastSquaresDepth;
  if (name == "lsq_inverse") return AlignmentMode::kLeastSquaresInverse;
  Fail("unknown alignment '", name, "' (auto, none, median, lsq, lsq_inverse)");
}

AlignmentResult AlignPrediction(DepthMap* pred, const DepthMap& gt, PredictionKind kind,
                                AlignmentMode mode, const KernelOptions& options) {
  Check(pred->width == gt.width && pred->height == gt.height,
        "AlignPrediction: prediction and ground truth differ in size");
  AlignmentResult result;
  result.mode = mode;
  const bool inverse_input = kind == PredictionKind::kRelativeInverseDepth;
  if (mode == AlignmentMode::kLeastSquaresInverse) {
    // Work on inverse depth q; fit s * q + t ~ 1 / g.
    if (!inverse_input) {
      for (float& v : pred->data) {
        if (PredOk(v)) v = 1.0f / v;
      }
    }
    std::vector<double> q, y;
    ForEachFitPixel(*pred, gt, options, [&](size_t i) {
      q.push_back(pred->data[i]);
      y.push_back(1.0 / gt.data[i]);
    });
    result.num_pixels = static_cast<int64_t>(q.size());
    double s = 1, t = 0;
    if (FitAffine(q, y, &s, &t)) {
      result.scale = s;
      result.shift = t;
      for (float& v : pred->data) {
        if (!PredOk(v)) continue;
        const double inv = s * v + t;
        v = inv > 0 ? static_cast<float>(1.0 / inv) : 0.0f;  // <= 0 stays invalid (counted)
      }
      return result;
    }
    // Degenerate: back to depth, median scaling.
    for (float& v : pred->data) {
      if (PredOk(v)) v = 1.0f / v;
    }
    result.fell_back_to_median = true;
    ApplyMedian(pred, gt, options, &result);
    return result;
  }
  if (inverse_input) {
    for (float& v : pred->data) {
      if (PredOk(v)) v = 1.0f / v;
    }
  }
  if (mode == AlignmentMode::kNone) return result;
  if (mode == AlignmentMode::kMedian) {
    ApplyMedian(pred, gt, options, &result);
    return result;
  }
  std::vector<double> d, g;
  ForEachFitPixel(*pred, gt, options, [&](size_t i) {
    d.push_back(pred->data[i]);
    g.push_back(gt.data[i]);
  });
  result.num_pixels = static_cast<int64_t>(d.size());
  double s = 1, t = 0;
  if (FitAffine(d, g, &s, &t)) {
    result.scale = s;
    result.shift = t;
    for (float& v : pred->data) {
      if (PredOk(v)) v = static_cast<float>(s * v + t);
    }
    return result;
  }
  result.fell_back_to_median = true;
  ApplyMedian(pred, gt, options, &result);
  return result;
}

}  // namespace dnd
