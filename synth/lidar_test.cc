#include "synth/lidar.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "synth/people.h"

namespace dnd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A closed room [-10, 30] x [-12, 12] x [0, 6] (walls 1 m thick).
SceneLayout Room() {
  SceneLayout layout;
  auto add = [&](Eigen::Vector3d center, Eigen::Vector3d size) {
    SceneBox box;
    box.center = center;
    box.size = size;
    box.material.kind = MaterialKind::kNoise;
    layout.boxes.push_back(box);
  };
  add({10, 0, -0.5}, {42, 26, 1});  // floor
  add({10, 0, 6.5}, {42, 26, 1});   // ceiling
  add({30.5, 0, 3}, {1, 26, 8});    // front wall, face at x = 30
  add({-10.5, 0, 3}, {1, 26, 8});   // back wall
  add({10, 12.5, 3}, {42, 1, 8});   // left
  add({10, -12.5, 3}, {42, 1, 8});  // right
  return layout;
}

RigLidar ExactLidar(double height) {
  RigLidar lidar;
  lidar.id = "lidar0";
  Rigid3d rig_from_lidar;
  rig_from_lidar.translation = Eigen::Vector3d(0, 0, height);
  lidar.lidar_from_rig = rig_from_lidar.Inverse();
  lidar.range_noise_sigma_m = 0.0;
  return lidar;
}

RigTrajectory Still(const Eigen::Vector3d& position) {
  Rigid3d pose;
  pose.translation = position;
  return RigTrajectory::Sample([pose](double) { return pose; }, 1.0, 0.01);
}

TEST(Lidar, SixteenRingsAtTheirElevations) {
  const SynthScene scene(Room());
  const RigLidar lidar = ExactLidar(1.0);
  const std::vector<LidarPoint> points = CastLidarSweep(scene, lidar, Still({0, 0, 0}), 0.0, 1, 2);
  ASSERT_EQ(points.size(), 16u * 1800u);  // closed room: every ray returns
  std::vector<int> per_ring(16, 0);
  for (const LidarPoint& p : points) {
    ASSERT_LT(p.ring, 16);
    ++per_ring[p.ring];
    const double elevation = std::atan2(p.z, std::hypot(p.x, p.y)) * 180 / kPi;
    EXPECT_NEAR(elevation, -15.0 + 2.0 * p.ring, 1e-4);
    EXPECT_GE(p.t, 0.f);
    EXPECT_LT(p.t, 0.1f);
  }
  for (int count : per_ring) EXPECT_EQ(count, 1800);
  // Azimuth follows the firing time: 360 degrees per 0.1 s.
  for (size_t i = 0; i < points.size(); i += 997) {
    const LidarPoint& p = points[i];
    double azimuth = std::atan2(p.y, p.x);
    if (azimuth < 0) azimuth += 2 * kPi;
    double expected = 2 * kPi * 10.0 * p.t;
    double diff = std::remainder(azimuth - expected, 2 * kPi);
    EXPECT_NEAR(diff, 0.0, 1e-5);
  }
  // Range to the front wall x = 30 from (0, 0, 1) along the horizontal-most rings is exact.
  for (const LidarPoint& p : points) {
    if (std::abs(p.y) < 1.0 && p.x > 20 && p.z > -0.99f && p.z < 4.99f) {
      EXPECT_NEAR(p.x, 30.0f, 1e-4f);
    }
  }
}

TEST(Lidar, NoiseIsDeterministicAndAboutOneCentimetre) {
  const SynthScene scene(Room());
  RigLidar lidar = ExactLidar(1.0);
  lidar.range_noise_sigma_m = 0.01;
  const auto a = CastLidarSweep(scene, lidar, Still({0, 0, 0}), 0.0, 5, 1);
  const auto b = CastLidarSweep(scene, lidar, Still({0, 0, 0}), 0.0, 5, 2);
  ASSERT_EQ(a.size(), b.size());
  double sum_sq = 0;
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].x, b[i].x);
    if (std::abs(a[i].y) < 1.0 && a[i].x > 20 && std::abs(a[i].z) < 3) {
      // Range error along the ray scales x by range / true range.
      const double range = std::sqrt(a[i].x * a[i].x + a[i].y * a[i].y + a[i].z * a[i].z);
      const double error = range * (1 - 30.0 / a[i].x);
      sum_sq += error * error;
      ++n;
    }
  }
  ASSERT_GT(n, 50);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.01, 0.003);
}

TEST(Lidar, WalkingPersonIsSmearedBySpeedTimesSweepTime) {
  // A person walks along -y through x = 5 and is at y = 0 (azimuth 0, where the sweep starts
  // and ends) at t = 0: the head is hit at t ~ 0 on the +y side and at t ~ 0.1 s on the -y
  // side, so its points span its own size plus speed * 0.1 s.
  auto head_extent = [](double speed) {
    SceneLayout layout = Room();
    PersonSpec person;
    person.height_m = 1.7;
    person.path = {Eigen::Vector2d(5, 10), Eigen::Vector2d(5, -10)};
    person.path_offset_m = 10.0;
    person.speed_mps = speed;
    layout.people.push_back(person);
    const double head_z = PersonPartsAt(person, 0.0)[kPartHead].center.z();
    const SynthScene scene(layout);
    const std::vector<LidarPoint> points =
        CastLidarSweep(scene, ExactLidar(head_z), Still({0, 0, 0}), 0.0, 1, 2);
    double y_min = 1e9, y_max = -1e9;
    int count = 0;
    for (const LidarPoint& p : points) {
      if (p.x < 4 || p.x > 6 || std::abs(p.z) > 0.1) continue;  // the head: rings at +-1 degree
      y_min = std::min(y_min, static_cast<double>(p.y));
      y_max = std::max(y_max, static_cast<double>(p.y));
      ++count;
    }
    EXPECT_GT(count, 5);
    return y_max - y_min;
  };
  const double still = head_extent(0.0);
  const double walking = head_extent(2.0);
  EXPECT_GT(still, 0.08);
  EXPECT_LT(still, 0.25);
  EXPECT_NEAR(walking - still, 2.0 * 0.1, 0.04);
  std::printf("head extent still %.4f m, walking at 2 m/s %.4f m\n", still, walking);
}

TEST(Lidar, TranslatingRigSkewsTheSweepByItsMotion) {
  const SynthScene scene(Room());
  const RigLidar lidar = ExactLidar(1.0);
  const RigTrajectory trajectory = RigTrajectory::Sample(
      [](double t) {
        Rigid3d pose;
        pose.translation = Eigen::Vector3d(3.0 * t, 0, 0);
        return pose;
      },
      1.0, 0.01);
  const double start = 0.3;
  const std::vector<LidarPoint> points = CastLidarSweep(scene, lidar, trajectory, start, 1, 1);
  double t_min = 1, t_max = 0;
  int count = 0;
  for (const LidarPoint& p : points) {
    if (std::abs(p.y) > 0.3 * p.x || p.x < 15 || p.z < -0.99f || p.z > 4.99f)
      continue;  // front wall
    // In the sensor frame of its firing time, the wall is 30 m minus how far the rig got.
    EXPECT_NEAR(p.x, 30.0 - 3.0 * (start + p.t), 2e-5);
    t_min = std::min(t_min, static_cast<double>(p.t));
    t_max = std::max(t_max, static_cast<double>(p.t));
    ++count;
  }
  EXPECT_GT(count, 1000);
  // The wall's points were fired across (nearly) the whole sweep: skew of ~0.3 m.
  EXPECT_GT(3.0 * (t_max - t_min), 0.25);
}

TEST(Lidar, MovingRigSkewsTheSweepAndDeskewingIsExact) {
  const SynthScene scene(Room());
  const RigLidar lidar = ExactLidar(1.0);
  // The rig drives forward at 2 m/s while turning at 0.5 rad/s.
  const RigTrajectory trajectory = RigTrajectory::Sample(
      [](double t) {
        Rigid3d pose;
        pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()));
        pose.translation = Eigen::Vector3d(2.0 * t, 0.3 * t, 0);
        return pose;
      },
      1.0, 0.01);
  const double start = 0.2;
  const std::vector<LidarPoint> points = CastLidarSweep(scene, lidar, trajectory, start, 1, 2);
  ASSERT_EQ(points.size(), 16u * 1800u);
  const Rigid3d rig_from_lidar = lidar.lidar_from_rig.Inverse();
  double skew_min = 1e9, skew_max = -1e9;
  int on_front_wall = 0;
  for (const LidarPoint& p : points) {
    const Rigid3d world_from_lidar = trajectory.WorldFromRig(start + p.t) * rig_from_lidar;
    const Eigen::Vector3d world = world_from_lidar * Eigen::Vector3d(p.x, p.y, p.z);
    // Every point lies on one of the room's faces once de-skewed with its own time.
    const double d =
        std::min({std::abs(world.x() - 30), std::abs(world.x() + 10), std::abs(world.y() - 12),
                  std::abs(world.y() + 12), std::abs(world.z()), std::abs(world.z() - 6)});
    EXPECT_LT(d, 2e-5);
    if (std::abs(world.x() - 30) < 1e-4) {
      ++on_front_wall;
      // Naively, with the sweep-start pose for every point, the wall is off by the motion.
      const Rigid3d start_pose = trajectory.WorldFromRig(start) * rig_from_lidar;
      const double naive_x = (start_pose * Eigen::Vector3d(p.x, p.y, p.z)).x();
      skew_min = std::min(skew_min, 30 - naive_x);
      skew_max = std::max(skew_max, 30 - naive_x);
    }
  }
  EXPECT_GT(on_front_wall, 1000);
  // Points of the front wall span about 2 m/s * their firing-time spread (~1/4 of a sweep)
  // of skew: far more than the LiDAR noise.
  EXPECT_GT(skew_max - skew_min, 0.02);
}

TEST(Lidar, PcdRoundTrip) {
  std::vector<LidarPoint> points(3);
  points[1].x = 1.5f;
  points[1].ring = 15;
  points[2].t = 0.0999f;
  points[2].intensity = 200.f;
  const auto path = std::filesystem::temp_directory_path() / "dnd_synth_pcd_test.pcd";
  WritePcd(path, points);
  const std::vector<LidarPoint> back = ReadPcd(path);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[1].x, 1.5f);
  EXPECT_EQ(back[1].ring, 15);
  EXPECT_EQ(back[2].t, 0.0999f);
  EXPECT_EQ(back[2].intensity, 200.f);
  EXPECT_EQ(std::filesystem::file_size(path), EncodePcd(points).size());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace dnd
