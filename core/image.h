// Dense images: colour, depth maps and instance masks, stored row-major.
//
// DepthMap: float32 z-depth along the optical axis in metres (never the range along the ray);
// 0 means "no value". InstanceMask: uint16, 0 = background, k = person instance k.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dnd {

// A row-major image of `channels` interleaved values of type T per pixel.
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;

  // Creates an image filled with `value`.
  Image() = default;
  Image(int width_in, int height_in, int channels_in = 1, T value = T())
      : width(width_in),
        height(height_in),
        channels(channels_in),
        data(static_cast<size_t>(width_in) * height_in * channels_in, value) {}

  // Returns the value at column x, row y, channel c.
  T& at(int x, int y, int c = 0) {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  // Returns the number of pixels.
  size_t NumPixels() const { return static_cast<size_t>(width) * height; }
  // Returns true when the image holds no pixel.
  bool empty() const { return data.empty(); }
};

// z-depth in metres, 0 = no value.
using DepthMap = Image<float>;
// Person instances: 0 = background, k = instance k.
using InstanceMask = Image<uint16_t>;
// 8-bit colour, 3 channels in RGB order.
using RgbImage = Image<uint8_t>;

// Counts pixels with a finite depth > 0.
inline int64_t CountValidDepth(const DepthMap& depth) {
  int64_t count = 0;
  for (float d : depth.data) count += (d > 0 && d < 3.0e38f) ? 1 : 0;
  return count;
}

}  // namespace dnd
