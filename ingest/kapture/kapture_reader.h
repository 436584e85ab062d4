// Reader of kapture 1.1 captures (NAVER LABS releases, `dnd synth --format kapture`).
//
// Layout (kapture_format.adoc): ROOT/sensors/{sensors,rigs,trajectories,records_camera,
// records_lidar,records_depth}.txt, ROOT/sensors/records_data/ (images, .pcd, .depth),
// ROOT/reconstruction/{points3d.txt, observations.txt, keypoints/TYPE/{keypoints.txt,*.kpt}}.
// Only sensors.txt is required. Files read here:
//   sensors.txt         sensor_id, name, sensor_type, [params]+; cameras and depth sensors carry
//                       "MODEL, w, h, params..." (COLMAP models); other types (lidar, wifi,
//                       bluetooth, gnss, ...) are kept with their raw parameters and ignored.
//   rigs.txt            rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz: sensor_from_rig.
//   trajectories.txt    timestamp, device_id, qw, qx, qy, qz, tx, ty, tz: device_from_world of
//                       a rig or a sensor. q and -q may alternate between rows.
//   records_camera.txt, records_lidar.txt, records_depth.txt
//                       timestamp, device_id, path (relative to sensors/records_data/).
//   points3d.txt        X, Y, Z[, R, G, B] (colours may be floats in e-notation).
//   observations.txt    point3d_id, keypoints_type, [image_path, feature_id]*
//   keypoints.txt       name, dtype, dsize (dtype float32/float/float64, dsize from the file).
// Timestamps are int64 (M1X uses microseconds near 1.5e15, beyond the spec's uint32); their unit
// is given by the caller (TimestampUnit); `seq` means sequence numbers with no time meaning.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/pose_interpolation.h"
#include "core/rigid3d.h"

namespace dnd {

// What a kapture timestamp means.
enum class TimestampUnit { kMicroseconds, kNanoseconds, kSeconds, kSequence };

// Parses "us", "ns", "s" or "seq"; throws dnd::Error otherwise.
TimestampUnit TimestampUnitFromName(const std::string& name);

// Returns "us", "ns", "s" or "seq".
std::string TimestampUnitName(TimestampUnit unit);

// Converts a raw timestamp to nanoseconds; nullopt for kSequence; throws dnd::Error on overflow.
std::optional<int64_t> TimestampToNanoseconds(int64_t raw, TimestampUnit unit);

// One line of sensors.txt.
struct KaptureSensor {
  std::string id;
  std::string name;
  // Lower-case type: camera, depth, lidar, gnss, wifi, bluetooth, ...
  std::string type;
  // The parameters after the type, as text.
  std::vector<std::string> params;
  // For camera and depth sensors with a supported COLMAP model: the intrinsics.
  std::optional<Camera> camera;
  // Why `camera` is absent for a camera/depth sensor (unsupported model), else "".
  std::string camera_problem;
  int line = 0;
};

// One line of records_camera.txt, records_lidar.txt or records_depth.txt.
struct KaptureRecord {
  int64_t timestamp = 0;
  std::string sensor_id;
  // Path relative to sensors/records_data/.
  std::string path;
  // "records_camera.txt:12", for messages.
  std::string where;
};

// One line of observations.txt.
struct KaptureObservation {
  int64_t point3d_id = 0;
  std::string keypoints_type;
  // (image path, feature index).
  std::vector<std::pair<std::string, int64_t>> features;
};

// The description of one keypoints type (keypoints.txt).
struct KaptureKeypointsType {
  std::string name;
  std::string dtype;
  int dsize = 0;
};

// A whole capture as read from disk (no image or point cloud is decoded here).
struct KaptureCapture {
  std::filesystem::path root;
  // The version line of sensors.txt.
  std::string version;
  std::map<std::string, KaptureSensor> sensors;
  // rig id -> sensor id -> sensor_from_rig.
  std::map<std::string, std::map<std::string, Rigid3d>> rigs;
  // device id -> raw timestamp -> device_from_world (rows in file order are de-duplicated).
  std::map<std::string, std::map<int64_t, Rigid3d>> trajectories;
  std::vector<KaptureRecord> records_camera;
  std::vector<KaptureRecord> records_lidar;
  std::vector<KaptureRecord> records_depth;
  std::vector<Eigen::Vector3d> points3d;
  std::vector<Eigen::Vector3d> points3d_rgb;
  std::vector<KaptureObservation> observations;
  std::map<std::string, KaptureKeypointsType> keypoints_types;

  // Returns sensors/records_data/<relative>.
  std::filesystem::path RecordPath(const std::string& relative) const;
  // Returns the sensor or throws dnd::Error "unknown sensor ...".
  const KaptureSensor& Sensor(const std::string& id) const;
};

// Reads a capture rooted at `root` (the folder holding sensors/). Throws dnd::Error naming the
// file and line for malformed rows, unknown sensors in records or rigs, and non-finite poses.
KaptureCapture ReadKapture(const std::filesystem::path& root);

// Reads the keypoints of `image_path` for `type` as rows of `dsize` values (x, y first, with
// [0, 0] the upper-left corner as the spec says). Throws dnd::Error for a missing file or a size
// that is not a multiple of the row size.
Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> ReadKaptureKeypoints(
    const KaptureCapture& capture, const std::string& type, const std::string& image_path);

// Poses of the sensors of a capture at arbitrary times (trajectory rows of the sensor itself,
// or of a rig holding it composed with sensor_from_rig).
class KapturePoses {
 public:
  // Builds timelines from `capture` with timestamps converted by `unit` (kSequence: exact
  // matches only). `max_gap_ns` bounds interpolation between trajectory rows.
  KapturePoses(const KaptureCapture& capture, TimestampUnit unit, int64_t max_gap_ns);

  // Returns sensor_from_world of `sensor_id` at raw timestamp `timestamp`, or nullopt when no
  // trajectory covers it (no row, outside the covered time, or across a gap > max_gap_ns).
  std::optional<Rigid3d> SensorFromWorld(const std::string& sensor_id, int64_t timestamp) const;

  // As above at a time in nanoseconds (not for kSequence).
  std::optional<Rigid3d> SensorFromWorldAtNs(const std::string& sensor_id,
                                             int64_t timestamp_ns) const;

  // Returns true when `sensor_id` has poses (its own rows or a rig's).
  bool HasTrajectory(const std::string& sensor_id) const;

  // Returns the largest gap between trajectory rows that is interpolated, ns (0 for seq).
  int64_t max_gap_ns() const { return max_gap_ns_; }

 private:
  struct Source {
    const PoseTimeline* timeline = nullptr;
    Rigid3d sensor_from_device;  // identity for sensor-level rows
  };
  std::optional<Source> FindSource(const std::string& sensor_id) const;

  TimestampUnit unit_;
  int64_t max_gap_ns_;
  std::map<std::string, PoseTimeline> timelines_;  // device id -> poses (ns, or raw for seq)
  std::map<std::string, std::map<std::string, Rigid3d>> rigs_;
};

}  // namespace dnd
