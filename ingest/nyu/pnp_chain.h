// Relative poses between neighbouring RGB-D frames from SIFT matches and PnP RANSAC, chained
// into cam_from_world (pose_source "pnp_chain"; the world is the chain's first camera).
//
// For frames t (previous, with depth) and t' (current): SIFT features of both images are
// matched (nearest neighbour with Lowe's ratio test); each match whose previous keypoint has
// a valid depth (at the keypoint's pixel, else the nearest valid pixel within 1 px) gives a
// 3D point in camera t and a 2D point in t'; OpenCV's solvePnPRansac (EPnP hypotheses, then
// iterative refinement on the inliers) gives tp_from_t. It fails when fewer than
// `min_inliers` inliers remain.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"

namespace dnd {

// Options of the PnP chain.
struct PnpChainOptions {
  // SIFT features per image (strongest).
  int max_features = 2000;
  // Lowe's ratio.
  double ratio = 0.8;
  // RANSAC inlier threshold in pixels.
  double reprojection_error_px = 2.0;
  int ransac_iterations = 1000;
  double confidence = 0.999;
  // Fewer inliers than this break the chain.
  int min_inliers = 30;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// SIFT keypoints (COLMAP pixel coordinates) and descriptors (128 floats each) of one image.
struct PnpFeatures {
  std::vector<Eigen::Vector2d> points;
  std::vector<float> descriptors;
};

// Extracts the strongest `max_features` SIFT features of an image.
PnpFeatures ExtractPnpFeatures(const RgbImage& rgb, const PnpChainOptions& options);

// The outcome of one PnP estimate.
struct PnpResult {
  bool ok = false;
  // Maps points in camera t to camera t' (valid when ok).
  Rigid3d tp_from_t;
  int num_matches = 0;
  int num_with_depth = 0;
  int num_inliers = 0;
  // Why it failed ("" when ok).
  std::string failure;
};

// Estimates tp_from_t from features of t (with its depth map, in the camera `camera`) and t'.
PnpResult EstimatePoseFromPrevious(const PnpFeatures& previous, const DepthMap& previous_depth,
                                   const PnpFeatures& current, const Camera& camera,
                                   const PnpChainOptions& options);

}  // namespace dnd
