#include "core/projection.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace dnd {
namespace {

TEST(Projection, PointsLandAtTheirPixelWithZDepth) {
  const Camera camera = Camera::Pinhole(40, 30, 20, 20, 20, 15);
  Rigid3d cam_from_world;
  cam_from_world.translation = Eigen::Vector3d(0, 0, 1);  // world origin is 1 m in front
  // A point on the optical axis at world z = 2 -> camera z = 3 at pixel (20, 15).
  // A point off axis: camera (1.5, 0, 3) -> u = 20 * 0.5 + 20 = 30 -> pixel 30. z, not range.
  const std::vector<Eigen::Vector3d> points = {{0, 0, 2}, {1.5, 0, 2}, {0, 0, -5}, {100, 0, 2}};
  ProjectionStats stats;
  const DepthMap depth =
      ProjectPointsToDepth(points, cam_from_world, camera, nullptr, ProjectionOptions(), &stats);
  EXPECT_FLOAT_EQ(depth.at(20, 15), 3.0f);
  EXPECT_FLOAT_EQ(depth.at(30, 15), 3.0f);
  EXPECT_EQ(stats.num_written, 2);
  EXPECT_EQ(stats.num_behind_or_near, 1);
  EXPECT_EQ(stats.num_out_of_view, 1);
}

TEST(Projection, NearestWinsAndPersonPixelsAreDropped) {
  const Camera camera = Camera::Pinhole(10, 10, 10, 10, 5, 5);
  InstanceMask mask(10, 10, 1, 0);
  mask.at(7, 5) = 3;
  const std::vector<Eigen::Vector3d> points = {{0, 0, 4}, {0, 0, 2}, {0.4, 0, 2}};
  ProjectionStats stats;
  const DepthMap depth =
      ProjectPointsToDepth(points, Rigid3d(), camera, &mask, ProjectionOptions(), &stats);
  EXPECT_FLOAT_EQ(depth.at(5, 5), 2.0f);
  EXPECT_EQ(depth.at(7, 5), 0.0f);
  EXPECT_EQ(stats.num_on_person, 1);
  InstanceMask wrong(5, 5, 1, 0);
  EXPECT_THROW(ProjectPointsToDepth(points, Rigid3d(), camera, &wrong, ProjectionOptions()), Error);
}

TEST(Projection, SplatZBufferStopsPointsLeakingThroughWalls) {
  const Camera camera = Camera::Pinhole(20, 20, 20, 20, 10, 10);
  // A dense "wall" at z = 2 with gaps, and a far point at z = 10 behind one of its gaps.
  std::vector<Eigen::Vector3d> points;
  for (int y = 0; y < 20; y += 2) {
    for (int x = 0; x < 20; x += 2) {
      points.emplace_back((x + 0.5 - 10) / 20.0 * 2, (y + 0.5 - 10) / 20.0 * 2, 2);
    }
  }
  points.emplace_back((11 + 0.5 - 10) / 20.0 * 10, (11 + 0.5 - 10) / 20.0 * 10, 10);
  const DepthMap plain =
      ProjectPointsToDepth(points, Rigid3d(), camera, nullptr, ProjectionOptions());
  EXPECT_FLOAT_EQ(plain.at(11, 11), 10.0f);  // leaks through without a z-buffer
  ProjectionOptions options;
  options.splat_radius_px = 1.5;
  ProjectionStats stats;
  const DepthMap splat = ProjectPointsToDepth(points, Rigid3d(), camera, nullptr, options, &stats);
  EXPECT_EQ(splat.at(11, 11), 0.0f);
  EXPECT_EQ(stats.num_occluded, 1);
  EXPECT_FLOAT_EQ(splat.at(10, 10), 2.0f);
}

TEST(Projection, DistortedCameraUsesDistortedPixel) {
  const Camera camera = Camera::Create(CameraModelId::kSimpleRadial, 100, 100, {100, 50, 50, 0.5});
  const DepthMap depth =
      ProjectPointsToDepth({{0.3, 0, 1}}, Rigid3d(), camera, nullptr, ProjectionOptions());
  // u = 0.3 -> 0.3 * (1 + 0.5 * 0.09) = 0.3135 -> x = 81.35 -> pixel 81.
  EXPECT_FLOAT_EQ(depth.at(81, 50), 1.0f);
}

}  // namespace
}  // namespace dnd
