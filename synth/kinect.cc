#include "synth/kinect.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/random.h"
#include "synth/texture.h"

namespace dnd {

double KinectQuantize(double depth_m, const KinectOptions& options) {
  if (!(depth_m > 0)) return 0.0;
  const double bf = options.focal_px * options.baseline_m;
  const double disparity = bf / depth_m;
  const double quantized = std::round(disparity * options.subpixel) / options.subpixel;
  return quantized > 0 ? bf / quantized : 0.0;
}

DepthMap KinectDepth(const RenderOutput& truth, const Camera& camera, const KinectOptions& options,
                     uint64_t seed) {
  const int width = truth.depth.width, height = truth.depth.height;
  DepthMap out(width, height, 1, 0.f);
  // Projector shadows, in the render camera's pixels.
  const double shadow_bf = camera.FocalX() * options.baseline_m;
  std::vector<uint8_t> shadow(static_cast<size_t>(width) * height, 0);
  for (int y = 0; y < height; ++y) {
    double min_projector = std::numeric_limits<double>::infinity();
    for (int x = width - 1; x >= 0; --x) {
      const float z = truth.depth.at(x, y);
      if (!(z > 0)) continue;
      const double projector = x - shadow_bf / z;
      if (projector > min_projector + 0.5) shadow[static_cast<size_t>(y) * width + x] = 1;
      min_projector = std::min(min_projector, projector);
    }
  }
  const bool has_flags = !truth.albedo_luma.empty();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const double z = truth.depth.data[i];
      if (!(z >= options.min_depth_m && z <= options.max_depth_m)) continue;
      if (shadow[i]) continue;
      Rng rng(Hash3(seed, static_cast<uint64_t>(y), static_cast<uint64_t>(x)));
      // Depth edges.
      double z_min = z, z_max = z;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
          const float zz = truth.depth.at(xx, yy);
          if (!(zz > 0)) continue;
          z_min = std::min(z_min, static_cast<double>(zz));
          z_max = std::max(z_max, static_cast<double>(zz));
        }
      }
      if (z_max - z_min > 0.04 * z && rng.Uniform() < 0.6) continue;
      if (has_flags) {
        const float luma = truth.albedo_luma.data[i];
        if (luma < 0.08f && rng.Uniform() < 0.9) continue;
        if (truth.glossy.data[i] &&
            ValueNoise(x / 23.0, y / 23.0, static_cast<uint32_t>(seed)) > 0.4f) {
          continue;
        }
        if (truth.incidence_cos.data[i] < 0.12f) continue;
      }
      const double bf = options.focal_px * options.baseline_m;
      const double disparity = bf / z + options.disparity_noise_px * rng.Normal();
      const double quantized = std::round(disparity * options.subpixel) / options.subpixel;
      if (quantized <= 0) continue;
      const double measured = bf / quantized;
      if (measured < options.min_depth_m || measured > options.max_depth_m) continue;
      out.data[i] = static_cast<float>(measured);
    }
  }
  return out;
}

}  // namespace dnd
