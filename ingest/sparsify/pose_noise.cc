#include "ingest/sparsify/pose_noise.h"

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace dnd {

namespace {

uint64_t Fnv1a64(const std::string& text) {
  uint64_t hash = 0xcbf29ce484222325ull;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ull;
  }
  return hash;
}

}  // namespace

Eigen::Vector3d NoiseAxis(uint64_t seed, const std::string& frame_id) {
  std::mt19937_64 engine(Fnv1a64(frame_id) ^ seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d axis;
  do {
    axis = Eigen::Vector3d(normal(engine), normal(engine), normal(engine));
  } while (axis.norm() < 1e-9);
  return axis.normalized();
}

Rigid3d RotateAboutCameraCentre(const Rigid3d& cam_from_world, const Eigen::Vector3d& axis_cam,
                                double angle_deg) {
  Rigid3d noise_from_cam;
  noise_from_cam.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis_cam.normalized()));
  return noise_from_cam * cam_from_world;
}

Rigid3d OrientationNoisePose(const Rigid3d& cam_from_world, double angle_deg, uint64_t seed,
                             const std::string& frame_id) {
  return RotateAboutCameraCentre(cam_from_world, NoiseAxis(seed, frame_id), angle_deg);
}

}  // namespace dnd
