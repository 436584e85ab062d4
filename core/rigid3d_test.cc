#include "core/rigid3d.h"

#include <gtest/gtest.h>

#include <sstream>

#include "core/pose_interpolation.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {
namespace {

Rigid3d RandomPose(int seed) {
  std::srand(seed);
  Eigen::Quaterniond q(Eigen::Vector4d::Random());
  q.normalize();
  Rigid3d pose;
  pose.rotation = q;
  pose.translation = Eigen::Vector3d::Random() * 10;
  return pose;
}

TEST(Rigid3d, ComposeAndInverse) {
  const Rigid3d b_from_a = RandomPose(1);
  const Rigid3d c_from_b = RandomPose(2);
  const Eigen::Vector3d p(0.3, -2, 5);
  EXPECT_NEAR(((c_from_b * b_from_a) * p - c_from_b * (b_from_a * p)).norm(), 0, 1e-12);
  EXPECT_NEAR((b_from_a.Inverse() * (b_from_a * p) - p).norm(), 0, 1e-12);
  const Rigid3d identity = b_from_a * b_from_a.Inverse();
  EXPECT_NEAR(identity.translation.norm(), 0, 1e-12);
  EXPECT_NEAR(std::abs(identity.rotation.w()), 1, 1e-12);
}

TEST(Rigid3d, RelativePoseMapsCameraTIntoNeighbour) {
  const Rigid3d cam_from_world_t = RandomPose(3);
  const Rigid3d cam_from_world_tp = RandomPose(4);
  const Rigid3d tp_from_t = RelativePose(cam_from_world_t, cam_from_world_tp);
  const Eigen::Vector3d world(1, 2, 3);
  EXPECT_NEAR((tp_from_t * (cam_from_world_t * world) - cam_from_world_tp * world).norm(), 0,
              1e-12);
}

TEST(Rigid3d, ReadersRenormaliseAndReportNormError) {
  const Rigid3d pose = Rigid3d::FromWxyz(2, 0, 0, 0, 1, 2, 3);
  EXPECT_DOUBLE_EQ(pose.rotation.norm(), 1.0);
  EXPECT_NEAR(QuaternionNormError(1.00002, 0, 0, 0), 2e-5, 1e-12);
  EXPECT_LT(QuaternionNormError(0.6, 0.8, 0, 0), kMaxQuaternionNormError);
}

TEST(PoseInterpolation, RotationInPlaceFarFromOriginKeepsTheCentre) {
  // A camera at (500, 0, 0) rotating 90 degrees about its vertical axis: its centre must stay.
  const Eigen::Vector3d centre(500, 0, 0);
  Rigid3d world_from_a;
  world_from_a.translation = centre;
  Rigid3d world_from_b = world_from_a;
  world_from_b.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  const Rigid3d a_from_world = world_from_a.Inverse();
  const Rigid3d b_from_world = world_from_b.Inverse();
  for (double alpha : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const Rigid3d cam_from_world = InterpolateDeviceFromWorld(a_from_world, b_from_world, alpha);
    EXPECT_NEAR((ProjectionCenter(cam_from_world) - centre).norm(), 0, 1e-9) << alpha;
    EXPECT_NEAR(RotationDifferenceDeg(cam_from_world, a_from_world), 90 * alpha, 1e-9);
  }
  // Interpolating cam_from_world's translation linearly instead would move the centre by ~100 m.
  const Eigen::Vector3d naive_translation =
      0.5 * (a_from_world.translation + b_from_world.translation);
  Rigid3d naive = InterpolateDeviceFromWorld(a_from_world, b_from_world, 0.5);
  naive.translation = naive_translation;
  EXPECT_GT((ProjectionCenter(naive) - centre).norm(), 50);
}

TEST(PoseInterpolation, QuaternionSignFlipOnConsecutiveRows) {
  // Rows 2 and 3 of the M1X trajectory (kapture fixture) store q and nearly -q.
  const std::string path =
      std::string(DND_SHARED_DATA_DIR) + "/kapture/m1x/sensors/trajectories.txt";
  if (FileSizeOrMinusOne(path) <= 0) GTEST_SKIP() << "fixture missing: " << path;
  std::vector<std::pair<int64_t, Rigid3d>> rows;
  for (const std::string& line : ReadLines(path)) {
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const auto f = SplitAndTrim(line, ',');
    ASSERT_EQ(f.size(), 9u);
    rows.emplace_back(*ParseInt64(f[0]),
                      Rigid3d::FromWxyz(*ParseDouble(f[2]), *ParseDouble(f[3]), *ParseDouble(f[4]),
                                        *ParseDouble(f[5]), *ParseDouble(f[6]), *ParseDouble(f[7]),
                                        *ParseDouble(f[8])));
  }
  ASSERT_GE(rows.size(), 3u);
  const Rigid3d& a = rows[1].second;
  const Rigid3d& b = rows[2].second;
  ASSERT_LT(a.rotation.dot(b.rotation), 0) << "fixture no longer has a sign flip";
  PoseTimeline timeline;
  for (const auto& [t, pose] : rows) timeline.Add(t * 1000, pose);
  const int64_t mid = (rows[1].first + rows[2].first) * 500;
  const auto interpolated = timeline.Interpolate(mid, 1000000000);
  ASSERT_TRUE(interpolated.has_value());
  // The two rows are 1.9 ms apart and nearly the same rotation: the midpoint must be close to
  // both (a naive lerp without the sign flip would pass through a rotation ~180 degrees away).
  EXPECT_LT(RotationDifferenceDeg(*interpolated, a), 0.1);
  EXPECT_LT(RotationDifferenceDeg(*interpolated, b), 0.1);
  const Eigen::Vector3d centre = ProjectionCenter(*interpolated);
  EXPECT_LT((centre - 0.5 * (ProjectionCenter(a) + ProjectionCenter(b))).norm(), 1e-6);
}

TEST(PoseTimeline, ExactRowsGapsAndRange) {
  PoseTimeline timeline;
  Rigid3d a, b;
  b.translation = Eigen::Vector3d(-1, 0, 0);  // centre moves to +1 along x
  timeline.Add(2000, b);
  timeline.Add(1000, a);  // out of order on purpose
  EXPECT_TRUE(timeline.Interpolate(1000, 10).has_value());
  EXPECT_FALSE(timeline.Interpolate(1500, 10).has_value());  // gap 1000 > 10
  const auto mid = timeline.Interpolate(1250, 1000);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(ProjectionCenter(*mid).x(), 0.25, 1e-12);
  EXPECT_FALSE(timeline.Interpolate(999, 1000).has_value());
  EXPECT_FALSE(timeline.Interpolate(2001, 1000).has_value());
  EXPECT_EQ(timeline.first_timestamp_ns(), 1000);
}

}  // namespace
}  // namespace dnd
