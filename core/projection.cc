#include "core/projection.h"

#include <cmath>
#include <limits>

#include "util/error.h"

namespace dnd {

void ProjectionOptions::Check() const {
  dnd::Check(min_depth_m >= 0 && max_depth_m > min_depth_m,
             "projection: need 0 <= min_depth_m < max_depth_m");
  dnd::Check(splat_radius_px >= 0 && splat_radius_px <= 64,
             "projection: splat_radius_px must be in [0, 64]");
  dnd::Check(occlusion_tolerance >= 0, "projection: occlusion_tolerance must be >= 0");
}

DepthMap ProjectPointsToDepth(const std::vector<Eigen::Vector3d>& points_world,
                              const Rigid3d& cam_from_world, const Camera& camera,
                              const InstanceMask* person_mask, const ProjectionOptions& options,
                              ProjectionStats* stats) {
  options.Check();
  if (person_mask != nullptr) {
    Check(person_mask->width == camera.width && person_mask->height == camera.height,
          "projection: person mask is ", person_mask->width, "x", person_mask->height,
          " but the camera is ", camera.width, "x", camera.height);
  }
  ProjectionStats local;
  local.num_input = static_cast<int64_t>(points_world.size());
  DepthMap depth(camera.width, camera.height, 1, 0.0f);
  struct Hit {
    int x, y;
    float z;
  };
  std::vector<Hit> hits;
  hits.reserve(points_world.size());
  const Eigen::Matrix3d rotation = cam_from_world.rotation.toRotationMatrix();
  for (const Eigen::Vector3d& point : points_world) {
    const Eigen::Vector3d p = rotation * point + cam_from_world.translation;
    if (!(p.z() >= options.min_depth_m) || p.z() > options.max_depth_m) {
      ++local.num_behind_or_near;
      continue;
    }
    const Eigen::Vector2d pixel = camera.ImgFromCam(p);
    if (!(pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() < camera.width &&
          pixel.y() < camera.height)) {
      ++local.num_out_of_view;
      continue;
    }
    const int x = static_cast<int>(pixel.x());
    const int y = static_cast<int>(pixel.y());
    if (options.drop_on_person && person_mask != nullptr && person_mask->at(x, y) > 0) {
      ++local.num_on_person;
      continue;
    }
    hits.push_back({x, y, static_cast<float>(p.z())});
  }
  if (options.splat_radius_px > 0) {
    // z-buffer of discs: the nearest surface seen at each pixel.
    DepthMap zbuffer(camera.width, camera.height, 1, std::numeric_limits<float>::infinity());
    const int r = static_cast<int>(std::ceil(options.splat_radius_px));
    const double r2 = options.splat_radius_px * options.splat_radius_px;
    for (const Hit& hit : hits) {
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          if (dx * dx + dy * dy > r2) continue;
          const int x = hit.x + dx, y = hit.y + dy;
          if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) continue;
          float& z = zbuffer.at(x, y);
          if (hit.z < z) z = hit.z;
        }
      }
    }
    std::vector<Hit> kept;
    kept.reserve(hits.size());
    for (const Hit& hit : hits) {
      if (hit.z > zbuffer.at(hit.x, hit.y) * (1.0 + options.occlusion_tolerance)) {
        ++local.num_occluded;
      } else {
        kept.push_back(hit);
      }
    }
    hits.swap(kept);
  }
  for (const Hit& hit : hits) {
    float& z = depth.at(hit.x, hit.y);
    if (z == 0.0f || hit.z < z) z = hit.z;
  }
  local.num_written = CountValidDepth(depth);
  if (stats != nullptr) *stats = local;
  return depth;
}

}  // namespace dnd
