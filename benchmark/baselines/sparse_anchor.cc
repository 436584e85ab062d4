#include "benchmark/baselines/sparse_anchor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "util/error.h"
#include "util/statistics.h"

namespace dnd {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool Valid(float d) { return d > 0 && std::isfinite(d); }

double ResolvedSigma(const SparseAnchorOptions& options, int width) {
  return options.sigma_px > 0 ? options.sigma_px : std::max(1.0, width / 32.0);
}

}  // namespace

void SparseAnchorOptions::Check() const {
  dnd::Check(mode == "none" || mode == "global" || mode == "local",
             "--sparse-anchor must be none, global or local, got '", mode, "'");
  dnd::Check(sigma_px >= 0 && std::isfinite(sigma_px),
             "--sparse-anchor-sigma-px must be >= 0 (0: width / 32), got ", sigma_px);
  dnd::Check(prior_points > 0 && std::isfinite(prior_points),
             "--sparse-anchor-prior must be > 0, got ", prior_points);
}

SparseAnchorStats AnchorDepthToSparse(const DepthMap& sparse, const SparseAnchorOptions& options,
                                      float* depth) {
  options.Check();
  Check(sparse.channels == 1 && sparse.width > 0 && sparse.height > 0,
        "sparse anchoring needs a 1-channel sparse depth map, got ", sparse.width, "x",
        sparse.height, "x", sparse.channels);
  SparseAnchorStats stats;
  if (options.mode == "none") return stats;
  const int w = sparse.width, h = sparse.height;
  cv::Mat log_ratio(h, w, CV_64F, cv::Scalar(0)), weight(h, w, CV_64F, cv::Scalar(0));
  std::vector<double> ratios;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (!Valid(sparse.data[i]) || !Valid(depth[i])) continue;
      const double r = std::log(static_cast<double>(sparse.data[i]) / depth[i]);
      log_ratio.at<double>(y, x) = r;
      weight.at<double>(y, x) = 1.0;
      ratios.push_back(r);
    }
  }
  stats.points = static_cast<int64_t>(ratios.size());
  if (ratios.empty()) return stats;
  const double global = Median(&ratios);
  stats.global_factor = std::exp(global);
  if (options.mode == "global") {
    const float factor = static_cast<float>(stats.global_factor);
    for (size_t i = 0; i < sparse.NumPixels(); ++i) {
      if (Valid(depth[i])) depth[i] *= factor;
    }
    return stats;
  }
  // Normalised convolution: sum_k G(p - p_k) r_k / sum_k G(p - p_k), with the global ratio as
  // `prior_points` extra anchors at every pixel (a point at the pixel itself weighs
  // G(0) = 1 / (2 pi sigma^2)).
  const double sigma = ResolvedSigma(options, w);
  cv::Mat num, den;
  cv::GaussianBlur(log_ratio, num, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(weight, den, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  const double prior = options.prior_points / (2 * kPi * sigma * sigma);
  for (int y = 0; y < h; ++y) {
    const double* n = num.ptr<double>(y);
    const double* d = den.ptr<double>(y);
    for (int x = 0; x < w; ++x) {
      float& value = depth[static_cast<size_t>(y) * w + x];
      if (!Valid(value)) continue;
      const double r = (n[x] + prior * global) / (std::max(0.0, d[x]) + prior);
      value = static_cast<float>(value * std::exp(r));
    }
  }
  return stats;
}

std::string SparseAnchorName(const SparseAnchorOptions& options, int width) {
  if (options.mode == "none") return "none";
  if (options.mode == "global") return "global(median)";
  char text[96];
  std::snprintf(text, sizeof(text), "local(sigma=%g px, prior=%g points)",
                ResolvedSigma(options, width), options.prior_points);
  return text;
}

}  // namespace dnd
