#include "ingest/kapture/lidar_ground_truth.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>

#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

std::vector<Eigen::Vector3f> DeskewSweepToWorld(
    const LidarSweep& sweep, int64_t record_timestamp_ns,
    const std::function<std::optional<Rigid3d>(int64_t)>& world_from_lidar_at,
    int64_t* num_without_pose, std::vector<int32_t>* new_index) {
  return DeskewSweepToWorldWith(sweep, record_timestamp_ns, world_from_lidar_at, num_without_pose,
                                new_index);
}

double GroundTruthProjectionOptions::Tolerance() const {
  if (occlusion_tolerance >= 0) return occlusion_tolerance;
  return occlusion == "surface" ? 0.06 : 0.03;
}

void GroundTruthProjectionOptions::Check() const {
  dnd::Check(min_depth_m > 0 && max_depth_m > min_depth_m,
             "ground truth: need 0 < min depth < max depth");
  dnd::Check(zbuffer_radius_px >= 0 && zbuffer_radius_px <= 32,
             "ground truth: z-buffer radius must be in [0, 32] px");
  dnd::Check(occlusion_tolerance < 1,
             "ground truth: occlusion tolerance must be in [0, 1)");
  dnd::Check(occlusion_radius_px >= 0 && occlusion_radius_px <= 64,
             "ground truth: occlusion radius must be in [0, 64] px");
  dnd::Check(occlusion_cell_px >= 1 && occlusion_cell_px <= 64,
             "ground truth: occlusion cell must be in [1, 64] px");
  person.Check();
  dnd::Check(skirt_fraction >= 0 && skirt_fraction <= 1,
             "ground truth: skirt fraction must be in [0, 1]");
  dnd::Check(near_window_s >= 0 && near_window_s <= 10,
             "ground truth: near-time window must be in [0, 10] s");
  dnd::Check(time_blend_margin >= 0 && time_blend_margin < 1,
             "ground truth: time blend margin must be in [0, 1)");
  dnd::Check(edge_min_points >= 0 && edge_radius_px >= 0 && edge_radius_px <= 16 && edge_jump > 0,
             "ground truth: edge test needs points >= 0, radius in [0, 16] px and a jump > 0");
  dnd::Check(occlusion == "surface" || occlusion == "disc", "ground truth: unknown occlusion test '",
             occlusion, "' (expected surface or disc)");
}

std::vector<Eigen::Vector3f> DepthMapToWorld(const DepthMap& depth, const Camera& camera,
                                             const Rigid3d& sensor_from_world) {
  Check(depth.width == camera.width && depth.height == camera.height, "depth map is ", depth.width,
        "x", depth.height, " but its sensor is ", camera.width, "x", camera.height);
  const Rigid3d world_from_sensor = sensor_from_world.Inverse();
  const Eigen::Matrix3d r = world_from_sensor.rotation.toRotationMatrix();
  std::vector<Eigen::Vector3f> out;
  out.reserve(depth.NumPixels() / 2);
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float z = depth.at(x, y);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const Eigen::Vector2d ray = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d p(ray.x() * z, ray.y() * z, z);
      out.push_back((r * p + world_from_sensor.translation).cast<float>());
    }
  }
  return out;
}

}  // namespace dnd
