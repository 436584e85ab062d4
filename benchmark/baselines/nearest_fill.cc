#include <opencv2/imgproc.hpp>

#include "benchmark/baselines/completion.h"

namespace dnd {

DepthMap NearestNeighbourFill(const DepthMap& sparse) {
  DepthMap out(sparse.width, sparse.height, 1, 0.0f);
  // Zero pixels of `source` are the seeds of the distance transform.
  cv::Mat source(sparse.height, sparse.width, CV_8UC1, cv::Scalar(255));
  bool any = false;
  for (int y = 0; y < sparse.height; ++y) {
    for (int x = 0; x < sparse.width; ++x) {
      if (sparse.at(x, y) > 0) {
        source.at<uint8_t>(y, x) = 0;
        any = true;
      }
    }
  }
  if (!any) return out;
  cv::Mat distance, labels;
  cv::distanceTransform(source, distance, labels, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  // Label -> depth, read at the seeds themselves (no assumption on label numbering).
  double max_label = 0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  std::vector<float> depth_of_label(static_cast<size_t>(max_label) + 1, 0.0f);
  for (int y = 0; y < sparse.height; ++y) {
    for (int x = 0; x < sparse.width; ++x) {
      if (sparse.at(x, y) > 0) depth_of_label[labels.at<int>(y, x)] = sparse.at(x, y);
    }
  }
  for (int y = 0; y < sparse.height; ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = 0; x < sparse.width; ++x) out.at(x, y) = depth_of_label[row[x]];
  }
  return out;
}

}  // namespace dnd
