#include "ingest/sparsify/pose_noise.h"

#include <Eigen/Geometry>

#include <cmath>

#include <gtest/gtest.h>

namespace dnd {
namespace {

Rigid3d SomePose() { return Rigid3d::FromWxyz(0.9, 0.1, -0.3, 0.2, 1.0, -2.0, 0.5); }

TEST(PoseNoise, ZeroDegreesIsTheKnownPose) {
  const Rigid3d known = SomePose();
  const Rigid3d same = OrientationNoisePose(known, 0.0, 11, "frame_a");
  EXPECT_LT((same.rotation.coeffs() - known.rotation.coeffs()).norm(), 1e-15);
  EXPECT_LT((same.translation - known.translation).norm(), 1e-15);
}

TEST(PoseNoise, TurnsByTheAngleAndKeepsTheCentre) {
  const Rigid3d known = SomePose();
  for (const double angle : {2.0, 5.0, 10.0}) {
    const Rigid3d noisy = OrientationNoisePose(known, angle, 4, "frame_b");
    EXPECT_NEAR(RotationDifferenceDeg(noisy, known), angle, 1e-9);
    EXPECT_LT((ProjectionCenter(noisy) - ProjectionCenter(known)).norm(), 1e-12);
  }
}

TEST(PoseNoise, AxisIsSeededPerFrame) {
  const Eigen::Vector3d a = NoiseAxis(1, "f0");
  EXPECT_NEAR(a.norm(), 1.0, 1e-12);
  EXPECT_EQ(a, NoiseAxis(1, "f0"));
  EXPECT_GT((a - NoiseAxis(2, "f0")).norm(), 1e-3);
  EXPECT_GT((a - NoiseAxis(1, "f1")).norm(), 1e-3);
}

// About the optical axis, every projection turns by the angle about the principal point; about
// any axis, a ray turns by at most the angle and by exactly the angle when perpendicular to it.
TEST(PoseNoise, MovesProjectionsConsistently) {
  const Rigid3d known = SomePose();
  const double fx = 500, cx = 320, cy = 240, angle = 5.0;
  const Rigid3d about_z = RotateAboutCameraCentre(known, Eigen::Vector3d::UnitZ(), angle);
  const Eigen::Vector3d axis = NoiseAxis(9, "q");
  const Rigid3d about_axis = OrientationNoisePose(known, angle, 9, "q");
  const Eigen::Vector3d centre = ProjectionCenter(known);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d ray_cam(0.05 * k - 0.5, 0.3 - 0.03 * k, 1.0);
    const Eigen::Vector3d world = known.Inverse() * (ray_cam * (2.0 + k));
    const Eigen::Vector3d a = known * world, b = about_z * world;
    const Eigen::Vector2d pa(fx * a.x() / a.z() + cx, fx * a.y() / a.z() + cy);
    const Eigen::Vector2d pb(fx * b.x() / b.z() + cx, fx * b.y() / b.z() + cy);
    const Eigen::Vector2d da = pa - Eigen::Vector2d(cx, cy), db = pb - Eigen::Vector2d(cx, cy);
    EXPECT_NEAR(da.norm(), db.norm(), 1e-9);
    if (da.norm() < 1.0) continue;  // at the principal point the turn has no direction
    EXPECT_NEAR(std::atan2(da.x() * db.y() - da.y() * db.x(), da.dot(db)) * 180 / M_PI, angle,
                1e-9);
    const Eigen::Vector3d c = about_axis * world;
    const double turned = std::acos(std::min(1.0, a.normalized().dot(c.normalized()))) * 180 / M_PI;
    EXPECT_LE(turned, angle + 1e-9);
    EXPECT_NEAR((world - centre).norm(), c.norm(), 1e-9);
  }
  const Eigen::Vector3d perpendicular = axis.cross(Eigen::Vector3d(1, 2, 3)).normalized();
  const Eigen::Vector3d world = known.Inverse() * (perpendicular * 3.0);
  const Eigen::Vector3d a = known * world, c = about_axis * world;
  EXPECT_NEAR(std::acos(a.normalized().dot(c.normalized())) * 180 / M_PI, angle, 1e-7);
}

}  // namespace
}  // namespace dnd
