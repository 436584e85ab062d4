// The synthetic sensor rig (modelled on the NAVER LABS M1X) and its trajectory.
//
// Rig frame: x forward, y left, z up, origin on the floor below the rig's centre.
// Camera frames: COLMAP's (x right, y down, z along the optical axis).
// LiDAR frame: x forward (azimuth 0), y left, z = spin axis; azimuth grows counter-clockwise
// about z (from x towards y); elevation is the angle above the x-y plane.
//
// The rig moves between trajectory knots exactly as an ingester interpolates kapture rows:
// its centre linearly and its rotation by slerp (core/pose_interpolation.h), so de-skewing a
// LiDAR sweep with the written trajectory is exact.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/rigid3d.h"

namespace dnd {

// One camera of the rig.
struct RigCamera {
  // kapture sensor id ("cam0", ...).
  std::string id;
  std::string name;
  Camera camera;
  Rigid3d cam_from_rig;
};

// A 16-channel spinning LiDAR with VLP-16 geometry.
struct RigLidar {
  std::string id;
  std::string name;
  Rigid3d lidar_from_rig;
  int num_rings = 16;
  double min_elevation_deg = -15.0;
  double max_elevation_deg = 15.0;
  double azimuth_step_deg = 0.2;
  double rotation_hz = 10.0;
  // Time between the firings of two lasers of one column (VLP-16: 2.304 us).
  double laser_interval_s = 2.304e-6;
  double min_range_m = 0.3;
  double max_range_m = 100.0;
  // Standard deviation of the range noise (0 = exact).
  double range_noise_sigma_m = 0.01;

  // Returns the elevation of ring `ring` (0 = lowest), degrees.
  double RingElevationDeg(int ring) const;
  // Returns the ring fired `laser`-th within a column (VLP-16 interleaved order: -15, +1,
  // -13, +3, ... degrees).
  int RingOfLaser(int laser) const;
  // Returns the number of azimuth columns per revolution.
  int NumColumns() const;
};

// Cameras and LiDARs with their mounting.
struct SynthRig {
  std::vector<RigCamera> cameras;
  std::vector<RigLidar> lidars;

  // The default rig: `num_cameras` cameras at 1.5 m, tilted 10 degrees up, yawed 60 degrees
  // apart around forward, camera 0 PINHOLE and the others OPENCV with mild distortion,
  // f = 0.8 * width; "lidar0" spinning about the vertical axis on top (1.9 m) and "lidar1"
  // about the forward axis at the front (1.0 m), as on M1X.
  static SynthRig Default(int num_cameras, int width, int height, double range_noise_sigma_m);
};

// The rig's path: world_from_rig at knots, interpolated in between.
class RigTrajectory {
 public:
  // Samples `world_from_rig(t)` at t = 0, step_s, 2 step_s, ... (whole microseconds) until
  // end_s is covered.
  static RigTrajectory Sample(const std::function<Rigid3d(double)>& world_from_rig, double end_s,
                              double step_s);
  // Adds a knot (times must increase).
  void AddKnot(double time_s, const Rigid3d& world_from_rig);
  // Returns world_from_rig at `time_s`; clamps outside the knots.
  Rigid3d WorldFromRig(double time_s) const;
  // Returns the knots.
  const std::vector<std::pair<double, Rigid3d>>& knots() const { return knots_; }

 private:
  std::vector<std::pair<double, Rigid3d>> knots_;
};

}  // namespace dnd
