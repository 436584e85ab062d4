#include "synth/depth_sensor.h"

#include <Eigen/Geometry>

#include <cmath>
#include <utility>

#include "util/error.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

RigDepthSensor MakeKinectDepthSensor(const RigCamera& colour, double fps) {
  Check(std::isfinite(fps) && fps > 0, "synth: depth sensor frame rate ", fps, " is not positive");
  RigDepthSensor sensor;
  sensor.id = "depth0";
  sensor.name = "kinect_v1_depth";
  const int width = colour.camera.width, height = colour.camera.height;
  const double f = 580.0 * width / 640.0;
  sensor.camera = Camera::Pinhole(width, height, f, f, width / 2.0, height / 2.0);
  sensor.kinect.focal_px = f;
  sensor.fps = fps;
  // depth_from_cam: a small rotation and the depth camera's centre 2.5 cm to the colour
  // camera's left (with 2 mm and 1 mm of mounting offset in y and z).
  const double deg = kPi / 180.0;
  const Eigen::Quaterniond depth_from_cam_rotation =
      (Eigen::AngleAxisd(0.25 * deg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(0.4 * deg, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(0.8 * deg, Eigen::Vector3d::UnitY()))
          .normalized();
  const Eigen::Vector3d centre_in_cam(-0.025, 0.002, 0.001);
  Rigid3d depth_from_cam;
  depth_from_cam.rotation = depth_from_cam_rotation;
  depth_from_cam.translation = -(depth_from_cam_rotation * centre_in_cam);
  sensor.depth_from_rig = depth_from_cam * colour.cam_from_rig;
  return sensor;
}

std::vector<int64_t> DepthFrameTimesUs(const RigDepthSensor& sensor, int64_t end_us) {
  std::vector<int64_t> times;
  for (int64_t j = 0;; ++j) {
    const int64_t us =
        sensor.first_frame_us + std::llround(static_cast<double>(j) * 1e6 / sensor.fps);
    if (us > end_us) break;
    times.push_back(us);
  }
  return times;
}

DepthSensorFrame RenderKinectFrame(const SynthScene& scene, const Camera& camera,
                                   const Rigid3d& cam_from_world, double time_s,
                                   const KinectOptions& kinect, uint64_t seed, int threads) {
  RenderSettings settings;
  settings.rgb = false;
  settings.surface_flags = true;
  settings.num_threads = threads;
  RenderOutput truth;
  scene.Render(camera, cam_from_world, time_s, settings, &truth);
  DepthSensorFrame frame;
  frame.measured = KinectDepth(truth, camera, kinect, seed);
  frame.exact = std::move(truth.depth);
  return frame;
}

DepthSensorFrame RenderDepthSensorFrame(const SynthScene& scene, const RigDepthSensor& sensor,
                                        const RigTrajectory& trajectory, double time_s,
                                        uint64_t seed, int threads) {
  const Rigid3d depth_from_world =
      sensor.depth_from_rig * trajectory.WorldFromRig(time_s).Inverse();
  return RenderKinectFrame(scene, sensor.camera, depth_from_world, time_s, sensor.kinect, seed,
                           threads);
}

}  // namespace dnd
