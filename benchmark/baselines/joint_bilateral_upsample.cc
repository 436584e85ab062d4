#include "benchmark/baselines/joint_bilateral_upsample.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/error.h"

namespace dnd {

std::string JointBilateralUpsampleName(const JointBilateralUpsampleOptions& options) {
  return StrCat("joint_bilateral(sigma_spatial=", options.sigma_spatial,
                " px low-res, sigma_colour=", options.sigma_colour, ")");
}

void JointBilateralUpsampleDepth(const float* inverse_depth, int in_w, int in_h,
                                 const RgbImage& rgb, const JointBilateralUpsampleOptions& options,
                                 float* depth_out) {
  Check(in_w > 0 && in_h > 0 && rgb.width >= in_w && rgb.height >= in_h && rgb.channels == 3,
        "joint bilateral upsampling: bad sizes ", in_w, "x", in_h, " to ", rgb.width, "x",
        rgb.height);
  Check(options.sigma_spatial > 0 && options.sigma_colour > 0,
        "joint bilateral upsampling: the sigmas must be > 0");
  for (int i = 0; i < in_w * in_h; ++i) {
    Check(inverse_depth[i] > 0 && std::isfinite(inverse_depth[i]),
          "joint bilateral upsampling: inverse depth must be finite and > 0 (pixel ", i, ")");
  }
  // The colour of each low-resolution sample: the image area-averaged to the low resolution.
  const cv::Mat full(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat low_rgb;
  cv::resize(full, low_rgb, cv::Size(in_w, in_h), 0, 0, cv::INTER_AREA);
  low_rgb.convertTo(low_rgb, CV_32FC3);
  const int reach = std::max(1, static_cast<int>(std::ceil(2.0 * options.sigma_spatial)));
  const double spatial = 1.0 / (2.0 * options.sigma_spatial * options.sigma_spatial);
  const double sx = static_cast<double>(in_w) / rgb.width;
  const double sy = static_cast<double>(in_h) / rgb.height;
  // The colour weight by squared 8-bit distance (0 .. 3 * 255^2), looked up.
  std::vector<float> colour_weight(3 * 255 * 255 + 1);
  for (size_t d2 = 0; d2 < colour_weight.size(); ++d2) {
    colour_weight[d2] = static_cast<float>(std::exp(
        -static_cast<double>(d2) / (2.0 * options.sigma_colour * options.sigma_colour)));
  }
  // The spatial weight is separable: exp(-(dx^2 + dy^2) s) = exp(-dx^2 s) exp(-dy^2 s); per
  // output column (row) the first low-resolution column (row) of its window and the weights.
  const int taps = 2 * reach + 1;
  auto axis_weights = [&](int out_n, int in_n, double scale, std::vector<int>* first,
                          std::vector<float>* weights) {
    first->assign(out_n, 0);
    weights->assign(static_cast<size_t>(out_n) * taps, 0.0f);
    for (int o = 0; o < out_n; ++o) {
      const double position = (o + 0.5) * scale - 0.5;  // on the low-resolution grid
      const int centre = static_cast<int>(std::lround(position));
      (*first)[o] = centre - reach;
      for (int t = 0; t < taps; ++t) {
        const int l = centre - reach + t;
        if (l < 0 || l >= in_n) continue;  // weight 0 outside the map
        (*weights)[static_cast<size_t>(o) * taps + t] =
            static_cast<float>(std::exp(-(l - position) * (l - position) * spatial));
      }
    }
  };
  std::vector<int> first_x, first_y;
  std::vector<float> weight_x, weight_y;
  axis_weights(rgb.width, in_w, sx, &first_x, &weight_x);
  axis_weights(rgb.height, in_h, sy, &first_y, &weight_y);
  std::vector<int> low(static_cast<size_t>(in_w) * in_h * 3);
  for (int ly = 0; ly < in_h; ++ly) {
    const cv::Vec3f* row = low_rgb.ptr<cv::Vec3f>(ly);
    for (int lx = 0; lx < in_w; ++lx) {
      for (int c = 0; c < 3; ++c) {
        low[(static_cast<size_t>(ly) * in_w + lx) * 3 + c] =
            static_cast<int>(std::lround(row[lx][c]));
      }
    }
  }
  for (int y = 0; y < rgb.height; ++y) {
    for (int x = 0; x < rgb.width; ++x) {
      const uint8_t* p = &rgb.data[(static_cast<size_t>(y) * rgb.width + x) * 3];
      double weight_sum = 0, value_sum = 0;
      for (int ty = 0; ty < taps; ++ty) {
        const float wy = weight_y[static_cast<size_t>(y) * taps + ty];
        if (wy == 0) continue;
        const int ly = first_y[y] + ty;
        for (int tx = 0; tx < taps; ++tx) {
          const float wx = weight_x[static_cast<size_t>(x) * taps + tx];
          if (wx == 0) continue;
          const int lx = first_x[x] + tx;
          const int* q = &low[(static_cast<size_t>(ly) * in_w + lx) * 3];
          const int dr = p[0] - q[0], dg = p[1] - q[1], db = p[2] - q[2];
          const double wgt =
              static_cast<double>(wy) * wx * colour_weight[dr * dr + dg * dg + db * db];
          weight_sum += wgt;
          value_sum += wgt * inverse_depth[ly * in_w + lx];
        }
      }
      double inverse = 0;
      if (weight_sum > 1e-12) {
        inverse = value_sum / weight_sum;
      } else {  // no sample of a similar colour nearby: the nearest sample
        const int cy = std::clamp(first_y[y] + reach, 0, in_h - 1);
        const int cx = std::clamp(first_x[x] + reach, 0, in_w - 1);
        inverse = inverse_depth[cy * in_w + cx];
      }
      depth_out[static_cast<size_t>(y) * rgb.width + x] = static_cast<float>(1.0 / inverse);
    }
  }
}

}  // namespace dnd
