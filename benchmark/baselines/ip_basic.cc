#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "benchmark/baselines/completion.h"
#include "core_io/image_io.h"
#include "util/error.h"

namespace dnd {

namespace {

// Copies `source` into `target` where `mask` is set.
void CopyWhere(const cv::Mat& source, const cv::Mat& mask, cv::Mat* target) {
  source.copyTo(*target, mask);
}

}  // namespace

DepthMap IpBasicFill(const DepthMap& sparse, const IpBasicOptions& options) {
  Check(options.blur == "bilateral" || options.blur == "gaussian",
        "ip_basic: blur must be bilateral or gaussian, got '", options.blur, "'");
  DepthMap input = sparse;
  cv::Mat depth = AsCvMat(input).clone();
  double max_sparse = 0;
  cv::minMaxLoc(depth, nullptr, &max_sparse);
  const float max_depth = static_cast<float>(std::max(options.max_depth_m, max_sparse + 1.0));
  constexpr float kEmpty = 0.1f;  // IP-Basic's "valid" threshold on inverted depth

  // 1. Invert so that dilation (a max filter) prefers near points.
  cv::Mat valid = depth > kEmpty;
  cv::Mat inverted = max_depth - depth;
  inverted.copyTo(depth, valid);

  // 2. Dilation with a 5x5 diamond.
  const cv::Mat diamond = (cv::Mat_<uint8_t>(5, 5) << 0, 0, 1, 0, 0,  //
                           0, 1, 1, 1, 0,                             //
                           1, 1, 1, 1, 1,                             //
                           0, 1, 1, 1, 0,                             //
                           0, 0, 1, 0, 0);
  cv::dilate(depth, depth, diamond);

  // 3. Small hole closure (5x5 full kernel).
  cv::morphologyEx(depth, depth, cv::MORPH_CLOSE, cv::Mat::ones(5, 5, CV_8U));

  // 4. Small hole fill (7x7 dilation into empty pixels).
  cv::Mat dilated;
  cv::dilate(depth, dilated, cv::Mat::ones(7, 7, CV_8U));
  CopyWhere(dilated, depth < kEmpty, &depth);

  // 5. Optional extension of each column's top-most value to the top.
  if (options.extrapolate_top) {
    for (int x = 0; x < depth.cols; ++x) {
      int top = 0;
      while (top < depth.rows && depth.at<float>(top, x) < kEmpty) ++top;
      if (top == depth.rows) continue;
      const float value = depth.at<float>(top, x);
      for (int y = 0; y < top; ++y) depth.at<float>(y, x) = value;
    }
  }

  // 6. Large hole fill (31x31 dilation), repeated until dense.
  const cv::Mat large = cv::Mat::ones(31, 31, CV_8U);
  for (int i = 0; i < options.max_large_fill_iterations; ++i) {
    const cv::Mat empty = depth < kEmpty;
    if (cv::countNonZero(empty) == 0) break;
    cv::dilate(depth, dilated, large);
    CopyWhere(dilated, empty, &depth);
  }

  // 7. Median blur (outliers), on valid pixels.
  cv::Mat blurred;
  cv::medianBlur(depth, blurred, 5);
  valid = depth > kEmpty;
  CopyWhere(blurred, valid, &depth);

  // 8. Bilateral or Gaussian blur, on valid pixels.
  if (options.blur == "bilateral") {
    cv::bilateralFilter(depth, blurred, 5, 1.5, 2.0);
  } else {
    cv::GaussianBlur(depth, blurred, cv::Size(5, 5), 0);
  }
  CopyWhere(blurred, valid, &depth);

  // 9. Invert back.
  inverted = max_depth - depth;
  cv::Mat out_mat = cv::Mat::zeros(depth.size(), CV_32F);
  inverted.copyTo(out_mat, valid);
  return DepthFromCvMat(out_mat);
}

}  // namespace dnd
