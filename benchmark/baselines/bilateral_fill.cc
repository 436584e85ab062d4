#include <algorithm>
#include <cmath>

#include "benchmark/baselines/completion.h"
#include "util/error.h"

namespace dnd {

DepthMap JointBilateralFill(const DepthMap& sparse, const RgbImage& rgb,
                            const JointBilateralOptions& options) {
  Check(rgb.width == sparse.width && rgb.height == sparse.height && rgb.channels == 3,
        "bilateral fill: colour image is ", rgb.width, "x", rgb.height, " but sparse depth is ",
        sparse.width, "x", sparse.height);
  Check(options.sigma_colour > 0 && options.radius_factor > 0,
        "bilateral fill: sigma_colour and radius_factor must be > 0");
  const int w = sparse.width, h = sparse.height;
  std::vector<int> points;
  for (int i = 0; i < w * h; ++i) {
    if (sparse.data[i] > 0) points.push_back(i);
  }
  DepthMap nearest = NearestNeighbourFill(sparse);
  if (points.empty()) return nearest;
  const double spacing = std::sqrt(static_cast<double>(w) * h / points.size());
  const int radius =
      std::clamp(static_cast<int>(std::ceil(options.radius_factor * spacing)), 2, 64);
  const double sigma_space = 0.5 * radius;
  const int side = 2 * radius + 1;
  std::vector<float> spatial(static_cast<size_t>(side) * side);
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      spatial[(dy + radius) * side + dx + radius] =
          static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2 * sigma_space * sigma_space)));
    }
  }
  // Colour weight by squared RGB distance (0 .. 3 * 255^2).
  const int max_sq = 3 * 255 * 255;
  std::vector<float> colour(max_sq + 1);
  const double two_sigma_sq = 2 * options.sigma_colour * options.sigma_colour;
  for (int s = 0; s <= max_sq; ++s) colour[s] = static_cast<float>(std::exp(-s / two_sigma_sq));

  std::vector<float> weight_sum(static_cast<size_t>(w) * h, 0.0f);
  std::vector<float> depth_sum(static_cast<size_t>(w) * h, 0.0f);
  for (int p : points) {
    const int px = p % w, py = p / w;
    const float depth = sparse.data[p];
    const uint8_t* cq = &rgb.data[static_cast<size_t>(p) * 3];
    for (int y = std::max(0, py - radius); y <= std::min(h - 1, py + radius); ++y) {
      const float* srow = &spatial[static_cast<size_t>(y - py + radius) * side];
      const size_t row = static_cast<size_t>(y) * w;
      for (int x = std::max(0, px - radius); x <= std::min(w - 1, px + radius); ++x) {
        const uint8_t* c = &rgb.data[(row + x) * 3];
        const int d0 = c[0] - cq[0], d1 = c[1] - cq[1], d2 = c[2] - cq[2];
        const float weight = srow[x - px + radius] * colour[d0 * d0 + d1 * d1 + d2 * d2];
        weight_sum[row + x] += weight;
        depth_sum[row + x] += weight * depth;
      }
    }
  }
  DepthMap out(w, h, 1, 0.0f);
  for (size_t i = 0; i < out.data.size(); ++i) {
    if (sparse.data[i] > 0) {
      out.data[i] = sparse.data[i];
    } else if (weight_sum[i] > 1e-6f) {
      out.data[i] = depth_sum[i] / weight_sum[i];
    } else {
      out.data[i] = nearest.data[i];
    }
  }
  return out;
}

const std::vector<BaselineMethod>& BaselineMethods() {
  static const std::vector<BaselineMethod> methods = {
      {"nearest", "nearest sparse point's depth", false,
       [](const DepthMap& sparse, const RgbImage*) { return NearestNeighbourFill(sparse); }},
      {"delaunay", "linear interpolation over a Delaunay triangulation (nearest outside)", false,
       [](const DepthMap& sparse, const RgbImage*) { return DelaunayLinearFill(sparse); }},
      {"ip_basic", "IP-Basic morphological completion (Ku et al. 2018)", false,
       [](const DepthMap& sparse, const RgbImage*) { return IpBasicFill(sparse); }},
      {"bilateral", "colour-guided joint-bilateral fill", true,
       [](const DepthMap& sparse, const RgbImage* rgb) {
         Check(rgb != nullptr, "bilateral fill needs the colour image");
         return JointBilateralFill(sparse, *rgb);
       }},
  };
  return methods;
}

const BaselineMethod& FindBaselineMethod(const std::string& name) {
  std::string names;
  for (const BaselineMethod& method : BaselineMethods()) {
    if (method.name == name) return method;
    names += (names.empty() ? "" : ", ") + method.name;
  }
  Fail("unknown baseline '", name, "' (known: ", names, ")");
}

}  // namespace dnd
