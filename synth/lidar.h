// LiDAR sweeps cast against a SynthScene, and the binary PCD files they are stored in.
//
// Every ray leaves from the LiDAR's pose at its own firing time (the rig keeps moving during
// the sweep) and is cast against the scene, people included, at that time; the point is
// stored in the sensor frame of that moment. Column c of a sweep starting at s fires at
// s + c / (rotation_hz * columns); laser l of the column fires laser_interval_s * l later, at
// azimuth 2 pi * rotation_hz * (firing time - s) about the spin axis. Rays are cast at exactly
// the time the stored float32 `t` represents, so de-skewing with it is exact.
//
// PCD layout (binary, little-endian, one row per point in firing order):
//   FIELDS x y z intensity ring t / SIZE 4 4 4 4 2 4 / TYPE F F F F U F
//   x y z      metres in the LiDAR frame at the point's firing time
//   intensity  surface reflectivity 0..255 (albedo times incidence)
//   ring       0 = lowest elevation (-15 degrees) .. 15 = highest
//   t          float32 seconds after the record's timestamp (the start of the sweep)
// Rays that hit nothing within max_range_m, or nearer than min_range_m, give no point.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/rig.h"
#include "synth/scene.h"

namespace dnd {

// One LiDAR return.
struct LidarPoint {
  float x = 0.f;
  float y = 0.f;
  float z = 0.f;
  float intensity = 0.f;
  uint16_t ring = 0;
  float t = 0.f;
};

// Casts one full revolution of `lidar` starting at `start_s` (capture time, seconds).
// `noise_seed` seeds the range noise per ray (the generator passes a per-sweep value);
// `include_people` false casts against the static scene only.
std::vector<LidarPoint> CastLidarSweep(const SynthScene& scene, const RigLidar& lidar,
                                       const RigTrajectory& trajectory, double start_s,
                                       uint64_t noise_seed, int num_threads,
                                       bool include_people = true);

// Returns the PCD file bytes of `points`.
std::string EncodePcd(const std::vector<LidarPoint>& points);

// Writes `points` as a binary PCD file atomically.
void WritePcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points);

// Reads a PCD file written by WritePcd (fields x y z intensity ring t, binary); throws
// dnd::Error naming the file for any other layout.
std::vector<LidarPoint> ReadPcd(const std::filesystem::path& path);

}  // namespace dnd
