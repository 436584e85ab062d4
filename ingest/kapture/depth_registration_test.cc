// Dense-depth registration (issue 12) on a scene built by hand: a depth camera offset and
// rotated from the colour camera, with its own focal length, sees a tilted plane and a nearer
// box face; its depth map is registered into the colour camera as a surface
// (GroundTruthProjectionOptions::dense_from_surface) and compared with the exact depth along
// every colour pixel's centre ray. With two depth frames that bracket the colour frame's time,
// a moving scene checks the blend to the colour time (ProjectGroundTruth()'s time partners).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/lidar_surface.h"
#include "util/error.h"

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

// The moving scene at `time_s`: CastScene's plane pushed back along its normal at 1.5 m/s (a
// walking person) and, unless `plane_only`, the square |x| <= 0.8, |y| <= 0.8 of the plane
// z = 5.5 in front of it (about 20 % nearer), moving along +x at 4.5 m/s.
double CastMovingScene(double time_s, bool plane_only, const Eigen::Vector3d& origin,
                       const Eigen::Vector3d& ray) {
  constexpr double kSpeed = 1.5;
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d n = Eigen::Vector3d(0.5, 0.1, 1.0).normalized();
  if (n.dot(ray) > 1e-9) best = (6.0 + kSpeed * time_s - n.dot(origin)) / n.dot(ray);
  if (!plane_only && ray.z() > 1e-9) {
    const double s = (5.5 - origin.z()) / ray.z();
    const Eigen::Vector3d hit = origin + s * ray;
    if (s > 0 && std::abs(hit.x() - 3 * kSpeed * time_s) <= 0.8 && std::abs(hit.y()) <= 0.8) {
      best = std::min(best, s);
    }
  }
  return best;
}

// The exact z-depth of `camera` at pixel centre (x + 0.5, y + 0.5) of the scene that `cast`
// (distance along a unit ray from an origin) describes, 0 where nothing is hit.
template <typename Cast>
DepthMap RenderWith(const Camera& camera, const Rigid3d& cam_from_world, const Cast& cast) {
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  DepthMap depth(camera.width, camera.height, 1, 0.0f);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d n = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d in_cam(n.x(), n.y(), 1.0);
      const Eigen::Vector3d ray = (world_from_cam.rotation * in_cam).normalized();
      const double s = cast(world_from_cam.translation, ray);
      if (std::isfinite(s)) depth.at(x, y) = static_cast<float>(s / in_cam.norm());
    }
  }
  return depth;
}

// The exact z-depth of CastScene().
DepthMap RenderScene(const Camera& camera, const Rigid3d& cam_from_world) {
  return RenderWith(camera, cam_from_world, CastScene);
}

// The depth camera of the tests: 2.5 cm left of and 1 cm above the colour camera (at the world
// origin, looking along +z), rotated by about 2 degrees.
Rigid3d DepthFromWorld() {
  Rigid3d depth_from_world;
  depth_from_world.rotation = (Eigen::AngleAxisd(2.0 * kPi / 180, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.7 * kPi / 180, Eigen::Vector3d::UnitX()))
                                  .normalized();
  depth_from_world.translation = -(depth_from_world.rotation * Eigen::Vector3d(-0.025, -0.01, 0));
  return depth_from_world;
}

// A depth frame of `measured` as GroundTruthSource loads it, taken at `time_ns`.
WorldCloud DepthFrameCloud(const DepthMap& measured, const Camera& depth_camera,
                           const Rigid3d& depth_from_world, int64_t time_ns) {
  WorldCloud cloud;
  cloud.points = DepthMapToWorld(measured, depth_camera, depth_from_world);
  cloud.triangles = TriangulateDepthGrid(measured, SurfaceMeshOptions());
  cloud.sensor_from_world = depth_from_world;
  cloud.time_ns.assign(cloud.points.size(), time_ns);
  return cloud;
}

TEST(DepthRegistration, OffsetDepthCameraOnATiltedPlaneGivesTheExactDepth) {
  // Colour camera at the origin looking along +z; the depth camera 2.5 cm to its left, 1 cm
  // up, rotated by about 2 degrees, with a longer focal length and another principal point.
  const Camera colour = Camera::Pinhole(160, 120, 128, 128, 80, 60);
  const Camera depth_camera = Camera::Pinhole(160, 120, 145, 145, 79.3, 61.2);
  const Rigid3d colour_from_world;
  const Rigid3d depth_from_world = DepthFromWorld();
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

TEST(DepthRegistration, FramesBracketingTheColourTimeAreBlendedToIt) {
  // Colour frame at t = 0; a 30 Hz depth camera's frames at -28.3 ms and +5 ms (as dnd synth's:
  // the nearer 5 ms after). The plane recedes at 1.5 m/s, so the nearest frame alone is
  // 7.5 mm too far along the normal; the square slides sideways by 15 cm between the frames
  // (about 3.5 px), so beside its edges the two frames see surfaces 20 % apart.
  const Camera colour = Camera::Pinhole(160, 120, 128, 128, 80, 60);
  const Camera depth_camera = Camera::Pinhole(160, 120, 145, 145, 79.3, 61.2);
  const Rigid3d colour_from_world;
  const Rigid3d depth_from_world = DepthFromWorld();
  auto frame_at = [&](int64_t time_ns) {
    const double time_s = 1e-9 * static_cast<double>(time_ns);
    return DepthFrameCloud(
        RenderWith(depth_camera, depth_from_world,
                   [&](const Eigen::Vector3d& o, const Eigen::Vector3d& r) {
                     return CastMovingScene(time_s, false, o, r);
                   }),
        depth_camera, depth_from_world, time_ns);
  };
  const WorldCloud nearest = frame_at(5'000'000), earlier = frame_at(-28'333'333);
  GroundTruthProjectionOptions options;
  options.dense_from_surface = true;
  const std::vector<const WorldCloud*> partners = {&earlier};
  const GroundTruthImage blended =
      ProjectGroundTruth({&nearest}, colour_from_world, colour, options, false, nullptr,
                         int64_t{0}, &partners);
  const GroundTruthImage alone = ProjectGroundTruth({&nearest}, colour_from_world, colour,
                                                    options, false, nullptr, int64_t{0});
  auto exact_at_zero = [&](bool plane_only) {
    return RenderWith(colour, colour_from_world,
                      [&](const Eigen::Vector3d& o, const Eigen::Vector3d& r) {
                        return CastMovingScene(0.0, plane_only, o, r);
                      });
  };
  const DepthMap exact = exact_at_zero(false), plane = exact_at_zero(true);
  std::vector<double> blended_errors, alone_errors;
  int64_t on_plane = 0, on_square = 0, mixed = 0;
  for (int y = 0; y < colour.height; ++y) {
    for (int x = 0; x < colour.width; ++x) {
      const float z = blended.depth.at(x, y), truth = exact.at(x, y);
      if (!(z > 0) || !(truth > 0)) continue;
      // Every pixel is one surface or the other, never a blend across the square's edge.
      const bool on_either = std::abs(z - 5.5f) < 0.01f * 5.5f ||
                             std::abs(z - plane.at(x, y)) < 0.01f * plane.at(x, y);
      mixed += on_either ? 0 : 1;
      // Pixels whose 11x11 neighbourhood at t = 0 lies on one surface, so that the square
      // stays (or stays away) in both frames.
      bool interior = x >= 5 && y >= 5 && x + 5 < colour.width && y + 5 < colour.height;
      for (int dy = -5; interior && dy <= 5; ++dy) {
        for (int dx = -5; interior && dx <= 5; ++dx) {
          interior = std::abs(exact.at(x + dx, y + dy) - truth) <= 0.05f * truth;
        }
      }
      if (!interior) continue;
      (std::abs(truth - 5.5f) < 1e-3f ? on_square : on_plane) += 1;
      blended_errors.push_back(static_cast<double>(z) - truth);
      alone_errors.push_back(static_cast<double>(alone.depth.at(x, y)) - truth);
    }
  }
  ASSERT_GT(on_plane, 5000);
  ASSERT_GT(on_square, 300);
  // Beside the square's edges the two frames see surfaces 20 % apart: never blended.
  const GroundTruthImage other = ProjectGroundTruth({&earlier}, colour_from_world, colour,
                                                    options, false, nullptr, int64_t{0});
  int64_t disagree = 0;
  for (size_t k = 0; k < other.depth.data.size(); ++k) {
    const float a = alone.depth.data[k], b = other.depth.data[k];
    disagree += a > 0 && b > 0 && std::abs(a - b) > 0.1f * a ? 1 : 0;
  }
  EXPECT_GT(disagree, 100);
  EXPECT_EQ(mixed, 0);
  auto median = [](std::vector<double> values) {
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
  };
  auto max_abs = [](const std::vector<double>& values) {
    double out = 0;
    for (double v : values) out = std::max(out, std::abs(v));
    return out;
  };
  // Blended: the colour time's depth up to the rasterisation's own error (below 0.2 mm).
  EXPECT_LT(max_abs(blended_errors), 5e-4);
  EXPECT_LT(std::abs(median(blended_errors)), 1e-4);
  // The nearest frame alone: the plane's 7.5 mm motion along its normal, more in z.
  EXPECT_GT(median(alone_errors), 5e-3);
}

TEST(DepthRegistration, BlendDepthInTimeBlendsOnlyWhereBothFramesAgree) {
  constexpr float kNone = std::numeric_limits<float>::infinity();
  DepthMap depth(5, 1, 1, 0.0f), partner(5, 1, 1, 0.0f);
  depth.data = {2.0f, 2.0f, 2.0f, kNone, 0.0f};
  partner.data = {2.04f, 2.2f, kNone, 3.0f, 3.0f};
  BlendDepthInTime(partner, 0.25, 0.05, &depth);
  EXPECT_NEAR(depth.data[0], 2.01f, 1e-6f);  // 2 % apart: blended
  EXPECT_EQ(depth.data[1], 2.0f);            // 10 % apart (an edge moved): the record's own
  EXPECT_EQ(depth.data[2], 2.0f);            // only the record saw it
  EXPECT_EQ(depth.data[3], kNone);           // only the partner saw it: stays empty
  EXPECT_EQ(depth.data[4], 0.0f);
  EXPECT_THROW(BlendDepthInTime(partner, 1.5, 0.05, &depth), Error);
}

}  // namespace
}  // namespace dnd
