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
  const double colour = 1.0 / (2.0 * options.sigma_colour * options.sigma_colour);
  const double sx = static_cast<double>(in_w) / rgb.width;
  const double sy = static_cast<double>(in_h) / rgb.height;
  for (int y = 0; y < rgb.height; ++y) {
    const double v = (y + 0.5) * sy - 0.5;  // position on the low-resolution grid
    const int cy = static_cast<int>(std::lround(v));
    for (int x = 0; x < rgb.width; ++x) {
      const double u = (x + 0.5) * sx - 0.5;
      const int cx = static_cast<int>(std::lround(u));
      const uint8_t* p = &rgb.data[(static_cast<size_t>(y) * rgb.width + x) * 3];
      double weight_sum = 0, value_sum = 0;
      for (int ly = std::max(0, cy - reach); ly <= std::min(in_h - 1, cy + reach); ++ly) {
        const cv::Vec3f* row = low_rgb.ptr<cv::Vec3f>(ly);
        for (int lx = std::max(0, cx - reach); lx <= std::min(in_w - 1, cx + reach); ++lx) {
          const double dr = p[0] - row[lx][0], dg = p[1] - row[lx][1], db = p[2] - row[lx][2];
          const double distance2 = (lx - u) * (lx - u) + (ly - v) * (ly - v);
          const double wgt =
              std::exp(-distance2 * spatial - (dr * dr + dg * dg + db * db) * colour);
          weight_sum += wgt;
          value_sum += wgt * inverse_depth[ly * in_w + lx];
        }
      }
      double inverse = 0;
      if (weight_sum > 1e-12) {
        inverse = value_sum / weight_sum;
      } else {  // no sample of a similar colour nearby: the nearest sample
        inverse = inverse_depth[std::clamp(cy, 0, in_h - 1) * in_w + std::clamp(cx, 0, in_w - 1)];
      }
      depth_out[static_cast<size_t>(y) * rgb.width + x] = static_cast<float>(1.0 / inverse);
    }
  }
}

}  // namespace dnd
