#include "ingest/nyu/pnp_chain.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core_io/image_io.h"
#include "util/error.h"

namespace dnd {

void PnpChainOptions::Check() const {
  dnd::Check(max_features > 0, "PnP: max_features must be > 0");
  dnd::Check(ratio > 0 && ratio <= 1, "PnP: ratio must be in (0, 1]");
  dnd::Check(reprojection_error_px > 0, "PnP: reprojection error must be > 0");
  dnd::Check(ransac_iterations > 0, "PnP: RANSAC iterations must be > 0");
  dnd::Check(confidence > 0 && confidence < 1, "PnP: confidence must be in (0, 1)");
  dnd::Check(min_inliers >= 4, "PnP: min_inliers must be >= 4");
}

PnpFeatures ExtractPnpFeatures(const RgbImage& rgb, const PnpChainOptions& options) {
  options.Check();
  RgbImage copy = rgb;
  cv::Mat grey;
  cv::cvtColor(AsCvMat(copy), grey, cv::COLOR_RGB2GRAY);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options.max_features);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift->detectAndCompute(grey, cv::noArray(), keypoints, descriptors);
  // A deterministic order (OpenCV's may depend on threading).
  std::vector<size_t> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const cv::KeyPoint &ka = keypoints[a], &kb = keypoints[b];
    if (ka.response != kb.response) return ka.response > kb.response;
    if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
    if (ka.pt.x != kb.pt.x) return ka.pt.x < kb.pt.x;
    return ka.angle < kb.angle;
  });
  PnpFeatures out;
  out.points.reserve(order.size());
  out.descriptors.reserve(order.size() * 128);
  for (size_t index : order) {
    out.points.emplace_back(keypoints[index].pt.x + 0.5, keypoints[index].pt.y + 0.5);
    const float* row = descriptors.ptr<float>(static_cast<int>(index));
    out.descriptors.insert(out.descriptors.end(), row, row + 128);
  }
  return out;
}

namespace {

// Returns the depth at the point's pixel, else the nearest valid one within 1 px, else 0.
float DepthNear(const DepthMap& depth, const Eigen::Vector2d& point) {
  const int cx = static_cast<int>(std::floor(point.x()));
  const int cy = static_cast<int>(std::floor(point.y()));
  float best = 0;
  double best_d2 = 1e9;
  for (int y = cy - 1; y <= cy + 1; ++y) {
    for (int x = cx - 1; x <= cx + 1; ++x) {
      if (x < 0 || y < 0 || x >= depth.width || y >= depth.height) continue;
      const float d = depth.at(x, y);
      if (!(d > 0) || !std::isfinite(d)) continue;
      const double dx = x + 0.5 - point.x(), dy = y + 0.5 - point.y();
      const double d2 = dx * dx + dy * dy;
      if (d2 < best_d2) {
        best_d2 = d2;
        best = d;
      }
    }
  }
  return best;
}

}  // namespace

PnpResult EstimatePoseFromPrevious(const PnpFeatures& previous, const DepthMap& previous_depth,
                                   const PnpFeatures& current, const Camera& camera,
                                   const PnpChainOptions& options) {
  options.Check();
  Check(camera.IsPinhole(), "PnP: the camera must be pinhole (undistorted images)");
  PnpResult result;
  if (previous.points.size() < 4 || current.points.size() < 4) {
    result.failure = "too few features";
    return result;
  }
  const cv::Mat prev_desc(static_cast<int>(previous.points.size()), 128, CV_32F,
                          const_cast<float*>(previous.descriptors.data()));
  const cv::Mat cur_desc(static_cast<int>(current.points.size()), 128, CV_32F,
                         const_cast<float*>(current.descriptors.data()));
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(cur_desc, prev_desc, knn, 2);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const std::vector<cv::DMatch>& pair : knn) {
    if (pair.size() < 2 || pair[0].distance >= options.ratio * pair[1].distance) continue;
    ++result.num_matches;
    const Eigen::Vector2d& p_prev = previous.points[pair[0].trainIdx];
    const float z = DepthNear(previous_depth, p_prev);
    if (z <= 0) continue;
    const Eigen::Vector2d ray = camera.CamFromImg(p_prev);
    object.emplace_back(ray.x() * z, ray.y() * z, z);
    const Eigen::Vector2d& p_cur = current.points[pair[0].queryIdx];
    image.emplace_back(p_cur.x() - 0.5, p_cur.y() - 0.5);  // OpenCV pixel convention
  }
  result.num_with_depth = static_cast<int>(object.size());
  if (result.num_with_depth < options.min_inliers) {
    result.failure = "too few matches with depth";
    return result;
  }
  const cv::Matx33d k(camera.FocalX(), 0, camera.PrincipalX() - 0.5, 0, camera.FocalY(),
                      camera.PrincipalY() - 0.5, 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const bool found = cv::solvePnPRansac(object, image, k, cv::noArray(), rvec, tvec, false,
                                        options.ransac_iterations,
                                        static_cast<float>(options.reprojection_error_px),
                                        options.confidence, inliers, cv::SOLVEPNP_EPNP);
  if (!found || static_cast<int>(inliers.size()) < options.min_inliers) {
    result.num_inliers = static_cast<int>(inliers.size());
    result.failure = "too few RANSAC inliers";
    return result;
  }
  std::vector<cv::Point3d> inlier_object;
  std::vector<cv::Point2d> inlier_image;
  for (int index : inliers) {
    inlier_object.push_back(object[index]);
    inlier_image.push_back(image[index]);
  }
  cv::solvePnP(inlier_object, inlier_image, k, cv::noArray(), rvec, tvec, true,
               cv::SOLVEPNP_ITERATIVE);
  cv::Mat rotation_cv;
  cv::Rodrigues(rvec, rotation_cv);
  Eigen::Matrix3d rotation;
  cv::cv2eigen(rotation_cv, rotation);
  Eigen::Vector3d translation;
  cv::cv2eigen(tvec, translation);
  if (!rotation.allFinite() || !translation.allFinite()) {
    result.failure = "non-finite pose";
    return result;
  }
  // Count inliers of the refined pose.
  int refined = 0;
  for (size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d p =
        rotation * Eigen::Vector3d(object[i].x, object[i].y, object[i].z) + translation;
    if (p.z() <= 0) continue;
    const Eigen::Vector2d pixel = camera.ImgFromCam(p) - Eigen::Vector2d(0.5, 0.5);
    if ((pixel - Eigen::Vector2d(image[i].x, image[i].y)).norm() <= options.reprojection_error_px) {
      ++refined;
    }
  }
  result.num_inliers = refined;
  if (refined < options.min_inliers) {
    result.failure = "too few inliers after refinement";
    return result;
  }
  result.ok = true;
  result.tp_from_t.rotation = Eigen::Quaterniond(rotation).normalized();
  result.tp_from_t.translation = translation;
  return result;
}

}  // namespace dnd
