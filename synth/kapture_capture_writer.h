// The kapture half of `dnd synth`: images, LiDAR sweeps, depth frames and their oracle files
// under DIR/kapture and DIR/oracle/kapture, then sensors, rigs, trajectories and records
// (layout in synth/synth.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/depth_sensor.h"
#include "synth/lidar.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "util/provenance.h"

namespace dnd {

// Writes one capture's kapture tree; Write* calls come in time order.
class KaptureCaptureWriter {
 public:
  // Creates the record and oracle folders of every sensor under `out_dir`.
  KaptureCaptureWriter(const std::filesystem::path& out_dir, const SynthCapturePlan& plan,
                       bool lidar);

  // Writes camera `camera`'s image at `timestamp_us` with its oracle mask and depth; returns
  // its records_camera line. Thread-safe (touches only that image's files).
  std::string WriteImage(const RigCamera& camera, int64_t timestamp_us,
                         const RenderOutput& output) const;

  // Appends the records_camera lines of the frame at `us` (after t = 0), in camera order.
  void AddImageRecords(int64_t us, const std::string& lines);

  // Writes LiDAR `lidar`'s sweep starting at `us`; returns its number of points.
  int64_t WriteSweep(const RigLidar& lidar, int64_t us, const std::vector<LidarPoint>& points);

  // Writes depth sensor `sensor`'s frame at `us` and its exact depth into the oracle.
  void WriteDepthFrame(const RigDepthSensor& sensor, int64_t us, const DepthSensorFrame& frame);

  // Writes sensors.txt, rigs.txt, trajectories.txt and the records files, then provenance.
  void Finish(const Provenance& provenance) const;

 private:
  std::filesystem::path kapture_dir_;
  std::filesystem::path records_dir_;
  std::filesystem::path oracle_dir_;
  const SynthCapturePlan& plan_;
  bool lidar_ = true;
  std::string records_camera_;
  std::string records_lidar_;
  std::string records_depth_;
  // Image and depth frame times between trajectory knots (each gets its own row).
  std::vector<int64_t> record_times_off_grid_;
};

}  // namespace dnd
