// Dense-depth registration (issue 12) on a scene built by hand: a depth camera offset and
// rotated from the colour camera, with its own focal length, sees a tilted plane and a nearer
// box face; its depth map is registered into the colour camera as a surface
// (GroundTruthProjectionOptions::dense_from_surface) and compared with the exact depth along
// every colour pixel's centre ray.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/lidar_surface.h"

namespace dnd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The scene in world coordinates: the plane n . p = 6 (tilted about 30 degrees from facing the
// cameras, which look along +z) and, nearer, the square |x| <= 0.4, |y| <= 0.4 of the plane
// z = 2.5. Returns the distance along the unit ray from `origin`, or +infinity.
double CastScene(const Eigen::Vector3d& origin, const Eigen::Vector3d& ray) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d n = Eigen::Vector3d(0.5, 0.1, 1.0).normalized();
  if (n.dot(ray) > 1e-9) best = (6.0 - n.dot(origin)) / n.dot(ray);
  if (ray.z() > 1e-9) {
    const double s = (2.5 - origin.z()) / ray.z();
    const Eigen::Vector3d hit = origin + s * ray;
    if (s > 0 && std::abs(hit.x()) <= 0.4 && std::abs(hit.y()) <= 0.4) best = std::min(best, s);
  }
  return best;
}

// The exact z-depth of `camera` at pixel centre (x + 0.5, y + 0.5), 0 where nothing is hit.
DepthMap RenderScene(const Camera& camera, const Rigid3d& cam_from_world) {
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  DepthMap depth(camera.width, camera.height, 1, 0.0f);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d n = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d in_cam(n.x(), n.y(), 1.0);
      const Eigen::Vector3d ray = (world_from_cam.rotation * in_cam).normalized();
      const double s = CastScene(world_from_cam.translation, ray);
      if (std::isfinite(s)) depth.at(x, y) = static_cast<float>(s / in_cam.norm());
    }
  }
  return depth;
}

TEST(DepthRegistration, OffsetDepthCameraOnATiltedPlaneGivesTheExactDepth) {
  // Colour camera at the origin looking along +z; the depth camera 2.5 cm to its left, 1 cm
  // up, rotated by about 2 degrees, with a longer focal length and another principal point.
  const Camera colour = Camera::Pinhole(160, 120, 128, 128, 80, 60);
  const Camera depth_camera = Camera::Pinhole(160, 120, 145, 145, 79.3, 61.2);
  const Rigid3d colour_from_world;
  Rigid3d depth_from_world;
  depth_from_world.rotation = (Eigen::AngleAxisd(2.0 * kPi / 180, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.7 * kPi / 180, Eigen::Vector3d::UnitX()))
                                  .normalized();
  depth_from_world.translation = -(depth_from_world.rotation * Eigen::Vector3d(-0.025, -0.01, 0));
  const DepthMap measured = RenderScene(depth_camera, depth_from_world);
  WorldCloud cloud;
  cloud.points = DepthMapToWorld(measured, depth_camera, depth_from_world);
  cloud.triangles = TriangulateDepthGrid(measured, SurfaceMeshOptions());
  cloud.sensor_from_world = depth_from_world;
  GroundTruthProjectionOptions options;
  options.dense_from_surface = true;
  const GroundTruthImage gt = ProjectGroundTruth({&cloud}, colour_from_world, colour, options);

  const DepthMap exact = RenderScene(colour, colour_from_world);
  // Pixels whose 5x5 neighbourhood lies on one surface (both sides of the box's silhouette
  // excluded, where the two cameras see different things).
  auto interior = [&](int x, int y) {
    if (x < 2 || y < 2 || x + 2 >= colour.width || y + 2 >= colour.height) return false;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        if (std::abs(exact.at(x + dx, y + dy) - exact.at(x, y)) > 0.05f * exact.at(x, y)) {
          return false;
        }
      }
    }
    return true;
  };
  int64_t interior_pixels = 0, covered = 0, on_box = 0;
  double max_error_m = 0;
  std::vector<double> signed_errors;
  for (int y = 0; y < colour.height; ++y) {
    for (int x = 0; x < colour.width; ++x) {
      if (!interior(x, y)) continue;
      ++interior_pixels;
      const float value = gt.depth.at(x, y);
      if (!(value > 0)) continue;
      ++covered;
      on_box += std::abs(exact.at(x, y) - 2.5f) < 1e-3f ? 1 : 0;
      const double error = static_cast<double>(value) - exact.at(x, y);
      signed_errors.push_back(error);
      max_error_m = std::max(max_error_m, std::abs(error));
    }
  }
  ASSERT_GT(interior_pixels, 10000);
  // The depth camera's narrower view covers about 80 % of the colour camera's.
  EXPECT_GT(static_cast<double>(covered) / interior_pixels, 0.75);
  EXPECT_GT(on_box, 500);
  // Exact up to float rounding: half a pixel of offset anywhere would cost centimetres on the
  // tilted plane (about 2 cm per colour pixel at 6 m), 1/z interpolated linearly about 1 mm.
  EXPECT_LT(max_error_m, 2e-4);
  std::nth_element(signed_errors.begin(), signed_errors.begin() + signed_errors.size() / 2,
                   signed_errors.end());
  EXPECT_LT(std::abs(signed_errors[signed_errors.size() / 2]), 2e-5);
}

}  // namespace
}  // namespace dnd
