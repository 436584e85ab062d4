#include "benchmark/baselines/sparse_anchor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "util/error.h"
#include "util/statistics.h"

namespace dnd {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool Valid(float d) { return d > 0 && std::isfinite(d); }

// The sigma of the (first) pass: the option, else width / 32 (local) or width / 4 (multiscale).
double ResolvedSigma(const SparseAnchorOptions& options, int width) {
  if (options.sigma_px > 0) return options.sigma_px;
  return std::max(1.0, width / (options.mode == "multiscale" ? 4.0 : 32.0));
}

// The finest sigma of the multiscale passes: the option, else width / 128.
double ResolvedFinestSigma(const SparseAnchorOptions& options, int width) {
  return options.finest_sigma_px > 0 ? options.finest_sigma_px : std::max(1.0, width / 128.0);
}

// One pass of normalised convolution of the log ratios ln(sparse / depth) at the sparse pixels:
// sum_k G(p - p_k) r_k / sum_k G(p - p_k), with `prior_log_ratio` as `prior_points` extra
// anchors at every pixel (a point at the pixel itself weighs G(0) = 1 / (2 pi sigma^2)), and
// multiplies `depth` by its exponential.
void AnchorPass(const DepthMap& sparse, double sigma, double prior_points, double prior_log_ratio,
                float* depth) {
  const int w = sparse.width, h = sparse.height;
  cv::Mat log_ratio(h, w, CV_64F, cv::Scalar(0)), weight(h, w, CV_64F, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (!Valid(sparse.data[i]) || !Valid(depth[i])) continue;
      log_ratio.at<double>(y, x) = std::log(static_cast<double>(sparse.data[i]) / depth[i]);
      weight.at<double>(y, x) = 1.0;
    }
  }
  cv::Mat num, den;
  cv::GaussianBlur(log_ratio, num, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(weight, den, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  const double prior = prior_points / (2 * kPi * sigma * sigma);
  for (int y = 0; y < h; ++y) {
    const double* n = num.ptr<double>(y);
    const double* d = den.ptr<double>(y);
    for (int x = 0; x < w; ++x) {
      float& value = depth[static_cast<size_t>(y) * w + x];
      if (!Valid(value)) continue;
      const double r = (n[x] + prior * prior_log_ratio) / (std::max(0.0, d[x]) + prior);
      value = static_cast<float>(value * std::exp(r));
    }
  }
}

// The people pass: each instance of `mask` times exp(sum r / (n + prior)) over its n points.
void PeoplePass(const DepthMap& sparse, const InstanceMask& mask, double prior, float* depth,
                SparseAnchorStats* stats) {
  std::map<uint16_t, std::pair<double, int64_t>> sums;  // instance -> (sum of r, n)
  for (size_t i = 0; i < sparse.NumPixels(); ++i) {
    const uint16_t k = mask.data[i];
    if (k == 0) continue;
    std::pair<double, int64_t>& sum = sums[k];
    if (!Valid(sparse.data[i]) || !Valid(depth[i])) continue;
    sum.first += std::log(static_cast<double>(sparse.data[i]) / depth[i]);
    ++sum.second;
  }
  std::map<uint16_t, float> factors;
  for (const auto& [k, sum] : sums) {
    ++stats->people;
    if (sum.second == 0) continue;
    ++stats->people_anchored;
    factors[k] =
        static_cast<float>(std::exp(sum.first / (static_cast<double>(sum.second) + prior)));
  }
  if (factors.empty()) return;
  for (size_t i = 0; i < sparse.NumPixels(); ++i) {
    const uint16_t k = mask.data[i];
    if (k == 0 || !Valid(depth[i])) continue;
    const auto it = factors.find(k);
    if (it != factors.end()) depth[i] *= it->second;
  }
}

}  // namespace

void SparseAnchorOptions::Check() const {
  dnd::Check(mode == "none" || mode == "global" || mode == "local" || mode == "multiscale",
             "--sparse-anchor must be none, global, local or multiscale, got '", mode, "'");
  dnd::Check(sigma_px >= 0 && std::isfinite(sigma_px),
             "--sparse-anchor-sigma-px must be >= 0 (0: width / 32), got ", sigma_px);
  dnd::Check(prior_points > 0 && std::isfinite(prior_points),
             "--sparse-anchor-prior must be > 0, got ", prior_points);
  dnd::Check(finest_sigma_px >= 0 && std::isfinite(finest_sigma_px),
             "--sparse-anchor-finest-px must be >= 0 (0: width / 128), got ", finest_sigma_px);
  dnd::Check(fine_prior_points > 0 && std::isfinite(fine_prior_points),
             "--sparse-anchor-fine-prior must be > 0, got ", fine_prior_points);
  dnd::Check(people_prior_points >= 0 && std::isfinite(people_prior_points),
             "--sparse-anchor-people-prior must be >= 0, got ", people_prior_points);
}

SparseAnchorStats AnchorDepthToSparse(const DepthMap& sparse, const SparseAnchorOptions& options,
                                      float* depth, const InstanceMask* person_mask) {
  options.Check();
  Check(sparse.channels == 1 && sparse.width > 0 && sparse.height > 0,
        "sparse anchoring needs a 1-channel sparse depth map, got ", sparse.width, "x",
        sparse.height, "x", sparse.channels);
  SparseAnchorStats stats;
  if (options.people) {
    Check(person_mask != nullptr, "sparse anchoring with the people pass needs a person mask");
    Check(person_mask->width == sparse.width && person_mask->height == sparse.height &&
              person_mask->channels == 1,
          "sparse anchoring: the person mask is ", person_mask->width, "x", person_mask->height,
          "x", person_mask->channels, ", the sparse depth ", sparse.width, "x", sparse.height);
    PeoplePass(sparse, *person_mask, options.people_prior_points, depth, &stats);
  }
  if (options.mode == "none") return stats;
  const int w = sparse.width;
  std::vector<double> ratios;
  for (size_t i = 0; i < sparse.NumPixels(); ++i) {
    if (!Valid(sparse.data[i]) || !Valid(depth[i])) continue;
    ratios.push_back(std::log(static_cast<double>(sparse.data[i]) / depth[i]));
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
  double sigma = ResolvedSigma(options, w);
  AnchorPass(sparse, sigma, options.prior_points, global, depth);
  if (options.mode == "multiscale") {
    // Coarse to fine: each finer pass anchors what the coarser ones left, falling back to no
    // change (log ratio 0) away from the points.
    const double finest = ResolvedFinestSigma(options, w);
    for (sigma /= 2; sigma >= finest * (1 - 1e-9); sigma /= 2) {
      AnchorPass(sparse, sigma, options.fine_prior_points, 0.0, depth);
    }
  }
  return stats;
}

std::string SparseAnchorName(const SparseAnchorOptions& options, int width) {
  if (options.people) {
    SparseAnchorOptions rest = options;
    rest.people = false;
    char text[64];
    std::snprintf(text, sizeof(text), "people(prior=%g points) + ", options.people_prior_points);
    return text + SparseAnchorName(rest, width);
  }
  if (options.mode == "none") return "none";
  if (options.mode == "global") return "global(median)";
  char text[160];
  if (options.mode == "multiscale") {
    std::snprintf(text, sizeof(text),
                  "multiscale(sigma=%g px halving to %g px, prior=%g points, then %g points)",
                  ResolvedSigma(options, width), ResolvedFinestSigma(options, width),
                  options.prior_points, options.fine_prior_points);
    return text;
  }
  std::snprintf(text, sizeof(text), "local(sigma=%g px, prior=%g points)",
                ResolvedSigma(options, width), options.prior_points);
  return text;
}

}  // namespace dnd
