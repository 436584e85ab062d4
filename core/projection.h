// The pure projection of 3D points into a depth map (no I/O).
//
// Used for the sparse input of every split (the points of an SfM model), for LiDAR ground
// truth, and later by the pose-noise and localization sweeps in benchmark/.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"

namespace dnd {

// Options of ProjectPointsToDepth().
struct ProjectionOptions {
  // Points nearer than this (z in metres) are dropped.
  double min_depth_m = 1e-3;
  // Points farther than this are dropped.
  double max_depth_m = 1e9;
  // 0: each point writes only its own pixel, nearest point wins. r > 0: each point also
  // occupies a disc of radius r pixels in a z-buffer, and a point is kept only if no other
  // point's disc at its pixel is nearer by more than `occlusion_tolerance` (relative), so that
  // points do not leak through walls.
  double splat_radius_px = 0.0;
  double occlusion_tolerance = 0.05;
  // Points that fall on person pixels (mask > 0) are dropped when a mask is given.
  bool drop_on_person = true;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// What ProjectPointsToDepth() did.
struct ProjectionStats {
  int64_t num_input = 0;
  int64_t num_behind_or_near = 0;
  int64_t num_out_of_view = 0;
  int64_t num_on_person = 0;
  int64_t num_occluded = 0;
  // Valid pixels in the output.
  int64_t num_written = 0;
};

// Projects world points into the camera with pose cam_from_world and returns a depth map of
// the camera's size holding z (metres) at each point's pixel (floor of its COLMAP pixel
// coordinates); nearest point wins. `person_mask` (may be null; same size as the camera)
// removes points on people. `stats` (may be null) receives counts.
DepthMap ProjectPointsToDepth(const std::vector<Eigen::Vector3d>& points_world,
                              const Rigid3d& cam_from_world, const Camera& camera,
                              const InstanceMask* person_mask, const ProjectionOptions& options,
                              ProjectionStats* stats = nullptr);

}  // namespace dnd
