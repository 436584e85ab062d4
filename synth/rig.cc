#include "synth/rig.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/pose_interpolation.h"
#include "util/error.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation whose columns are the given axes of a frame b expressed in frame a (a_from_b).
Eigen::Quaterniond FromAxes(const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                            const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = z;
  return Eigen::Quaterniond(m).normalized();
}

}  // namespace

double RigLidar::RingElevationDeg(int ring) const {
  if (num_rings <= 1) return min_elevation_deg;
  return min_elevation_deg + (max_elevation_deg - min_elevation_deg) * ring / (num_rings - 1);
}

int RigLidar::RingOfLaser(int laser) const {
  // Even lasers: lower half from the bottom; odd lasers: upper half from the middle.
  const int half = num_rings / 2;
  return (laser % 2 == 0) ? laser / 2 : half + laser / 2;
}

int RigLidar::NumColumns() const {
  return std::max(1, static_cast<int>(std::lround(360.0 / azimuth_step_deg)));
}

SynthRig SynthRig::Default(int num_cameras, int width, int height, double range_noise_sigma_m) {
  SynthRig rig;
  const double f = 0.8 * width;
  for (int k = 0; k < num_cameras; ++k) {
    RigCamera camera;
    camera.id = "cam" + std::to_string(k);
    if (k == 0) {
      camera.name = "synth_pinhole";
      camera.camera = Camera::Pinhole(width, height, f, f, width / 2.0, height / 2.0);
    } else {
      camera.name = "synth_opencv";
      camera.camera = Camera::Create(CameraModelId::kOpenCv, width, height,
                                     {f * 1.002, f * 0.998, width / 2.0 + 1.5, height / 2.0 - 1.0,
                                      -0.06, 0.015, 0.0004, -0.0003});
    }
    // Yaw of the optical axis about rig z (left positive), spread around forward.
    const double yaw = (k - (num_cameras - 1) / 2.0) * (kPi / 3.0);
    const double pitch = 10.0 * kPi / 180.0;  // tilted up
    // Camera axes in the rig frame.
    const Eigen::Vector3d forward(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                                  std::sin(pitch));
    const Eigen::Vector3d right(std::sin(yaw), -std::cos(yaw), 0);
    const Eigen::Vector3d down = forward.cross(right);
    const Eigen::Quaterniond rig_from_cam = FromAxes(right, down, forward);
    const Eigen::Vector3d position(0.1 * std::cos(yaw), 0.1 * std::sin(yaw), 1.5);
    Rigid3d rig_from_cam_pose;
    rig_from_cam_pose.rotation = rig_from_cam;
    rig_from_cam_pose.translation = position;
    camera.cam_from_rig = rig_from_cam_pose.Inverse();
    rig.cameras.push_back(camera);
  }
  RigLidar vertical;
  vertical.id = "lidar0";
  vertical.name = "vlp16_vertical_axis";
  {
    Rigid3d rig_from_lidar;
    rig_from_lidar.translation = Eigen::Vector3d(0, 0, 1.9);
    vertical.lidar_from_rig = rig_from_lidar.Inverse();
  }
  vertical.range_noise_sigma_m = range_noise_sigma_m;
  RigLidar horizontal;
  horizontal.id = "lidar1";
  horizontal.name = "vlp16_horizontal_axis";
  {
    // Spin axis = rig forward; azimuth 0 = rig up; y = z x x = rig right.
    Rigid3d rig_from_lidar;
    rig_from_lidar.rotation =
        FromAxes(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(1, 0, 0));
    rig_from_lidar.translation = Eigen::Vector3d(0.35, 0, 1.0);
    horizontal.lidar_from_rig = rig_from_lidar.Inverse();
  }
  horizontal.range_noise_sigma_m = range_noise_sigma_m;
  rig.lidars = {vertical, horizontal};
  return rig;
}

RigTrajectory RigTrajectory::Sample(const std::function<Rigid3d(double)>& world_from_rig,
                                    double end_s, double step_s) {
  Check(step_s > 0 && end_s >= 0, "synth: bad trajectory sampling");
  RigTrajectory trajectory;
  // Knots at whole microseconds, so that they coincide with the written timestamps.
  const int64_t step_us = std::max<int64_t>(1, std::llround(step_s * 1e6));
  const int64_t count = (std::llround(end_s * 1e6) + step_us - 1) / step_us;
  for (int64_t i = 0; i <= count; ++i) {
    const double t = static_cast<double>(i * step_us) / 1e6;
    trajectory.AddKnot(t, world_from_rig(t));
  }
  return trajectory;
}

void RigTrajectory::AddKnot(double time_s, const Rigid3d& world_from_rig) {
  Check(knots_.empty() || time_s > knots_.back().first, "synth: trajectory knots must increase");
  knots_.emplace_back(time_s, world_from_rig);
}

Rigid3d RigTrajectory::WorldFromRig(double time_s) const {
  Check(!knots_.empty(), "synth: empty rig trajectory");
  if (time_s <= knots_.front().first) return knots_.front().second;
  if (time_s >= knots_.back().first) return knots_.back().second;
  const auto upper = std::upper_bound(
      knots_.begin(), knots_.end(), time_s,
      [](double t, const std::pair<double, Rigid3d>& knot) { return t < knot.first; });
  const auto& after = *upper;
  const auto& before = *(upper - 1);
  if (time_s == before.first) return before.second;
  const double alpha = (time_s - before.first) / (after.first - before.first);
  return InterpolateWorldFromDevice(before.second, after.second, alpha);
}

}  // namespace dnd
