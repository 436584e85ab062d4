#include "reports/colormap.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/error.h"

namespace dnd {

std::array<uint8_t, 3> JetColor(double t) {
  t = std::clamp(t, 0.0, 1.0);
  // Piecewise-linear jet: each channel is a trapezoid over [0, 1].
  auto channel = [t](double centre) {
    const double v = 1.5 - 4.0 * std::abs(t - centre);
    return static_cast<uint8_t>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
  };
  return {channel(0.75), channel(0.5), channel(0.25)};
}

std::array<uint8_t, 3> ErrorColor(double t) {
  t = std::clamp(t, 0.0, 1.0);
  // Black -> red -> yellow -> white.
  return {static_cast<uint8_t>(std::lround(255 * std::min(1.0, 3 * t))),
          static_cast<uint8_t>(std::lround(255 * std::clamp(3 * t - 1, 0.0, 1.0))),
          static_cast<uint8_t>(std::lround(255 * std::clamp(3 * t - 2, 0.0, 1.0)))};
}

RgbImage ColorizeDepth(const DepthMap& depth, double min_m, double max_m) {
  Check(max_m > min_m, "ColorizeDepth: empty range [", min_m, ", ", max_m, "]");
  RgbImage out(depth.width, depth.height, 3, 0);
  for (size_t i = 0; i < depth.NumPixels(); ++i) {
    const float d = depth.data[i];
    const std::array<uint8_t, 3> colour =
        (d > 0 && std::isfinite(d)) ? JetColor(1.0 - (d - min_m) / (max_m - min_m)) : kNoValueGrey;
    std::copy(colour.begin(), colour.end(), out.data.begin() + static_cast<std::ptrdiff_t>(3 * i));
  }
  return out;
}

std::array<double, 2> DepthPercentiles(const DepthMap& depth, double p_low, double p_high) {
  std::vector<float> values;
  values.reserve(depth.NumPixels());
  for (float d : depth.data) {
    if (d > 0 && std::isfinite(d)) values.push_back(d);
  }
  if (values.empty()) return {0.0, 1.0};
  auto at = [&](double p) {
    const size_t k = std::min(
        values.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(values.size() - 1)));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return static_cast<double>(values[k]);
  };
  const double low = at(p_low);
  const double high = at(p_high);
  return {low, high > low ? high : low + 1e-3};
}

RgbImage ColorizeError(const DepthMap& prediction, const DepthMap& ground_truth, double max_error) {
  Check(prediction.width == ground_truth.width && prediction.height == ground_truth.height,
        "ColorizeError: prediction and ground truth differ in size");
  RgbImage out(prediction.width, prediction.height, 3, 0);
  for (size_t i = 0; i < prediction.NumPixels(); ++i) {
    const float d = prediction.data[i];
    const float g = ground_truth.data[i];
    std::array<uint8_t, 3> colour = kNoValueGrey;
    if (d > 0 && g > 0 && std::isfinite(d) && std::isfinite(g)) {
      colour = ErrorColor(std::abs(d - g) / g / max_error);
    }
    std::copy(colour.begin(), colour.end(), out.data.begin() + static_cast<std::ptrdiff_t>(3 * i));
  }
  return out;
}

void OverlayMaskOutline(const InstanceMask& mask, RgbImage* image) {
  Check(mask.width == image->width && mask.height == image->height,
        "OverlayMaskOutline: mask and image differ in size");
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      const uint16_t k = mask.at(x, y);
      if (k == 0) continue;
      bool edge = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= mask.width || ny >= mask.height) continue;
        if (mask.at(nx, ny) != k) edge = true;
      }
      if (edge) {
        for (int c = 0; c < 3; ++c) image->at(x, y, c) = 255;
      }
    }
  }
}

}  // namespace dnd
