// Ground truth for an image of a kapture capture from its LiDAR sweeps (records_lidar.txt) or
// depth maps (records_depth.txt): the records inside a time window around the image are
// de-skewed to world coordinates (cached per record), then projected into the image with
// ProjectGroundTruth().
//
// Window: records whose timestamp lies within +-window/2 of the image time (default 0.3 s in
// total, as the paper). With --timestamp-unit seq only records with the image's own sequence
// number are used and there is no de-skew (nothing that needs time).
#pragma once

#include <cstdint>
#include <future>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/lidar_surface.h"

namespace dnd {

// Where ground truth comes from.
enum class GroundTruthKind { kNone, kLidar, kDepth };

// Which frames of a depth camera give an image's ground truth: the one nearest in time, or the
// two that bracket the image time, blended to it (GroundTruthProjectionOptions::
// time_blend_margin).
enum class DepthTimeMode { kNearest, kInterpolate };

// Returns the mode named `name` ("nearest" or "interpolate"); throws dnd::Error otherwise.
DepthTimeMode DepthTimeModeFromName(const std::string& name);

// Returns the name of `mode`.
std::string DepthTimeModeName(DepthTimeMode mode);

// Options of GroundTruthSource.
struct GroundTruthSourceOptions {
  GroundTruthKind kind = GroundTruthKind::kLidar;
  // Total window length around the image time (LiDAR: every sweep inside counts).
  double window_s = 0.3;
  // Depth cameras: total window around the image time inside which, per sensor, only the
  // frame nearest in time (and with kInterpolate the frame on the other side of the image time)
  // is registered (a 30 Hz camera has 9 frames in 0.3 s and people move between them), as a
  // surface (GroundTruthProjectionOptions::dense_from_surface).
  double depth_window_s = 0.1;
  // Depth cameras: with kInterpolate the two frames that bracket the image time are blended
  // to it (people move 4.5 cm at 1.34 m/s in a 30 Hz camera's 33 ms, and the nearest frame
  // alone is up to half of that off); without a frame on each side, the nearest alone.
  DepthTimeMode depth_time = DepthTimeMode::kInterpolate;
  // Sensor ids to use (empty: every LiDAR / depth sensor with records).
  std::vector<std::string> sensors;
  // Number of de-skewed records kept in memory.
  size_t cache_records = 48;
  GroundTruthProjectionOptions projection;
  // How each record's surface is triangulated for the "surface" occlusion test.
  SurfaceMeshOptions mesh;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Counters of a GroundTruthSource (records are counted once each).
struct GroundTruthSourceStats {
  int64_t records_loaded = 0;
  int64_t records_missing_or_empty = 0;
  int64_t records_unreadable = 0;
  // The error of the first record that could not be loaded ("" when none, or after a merge).
  std::string first_failure;
  int64_t points_loaded = 0;
  int64_t points_without_pose = 0;
  // CPU seconds (of the worker threads, CLOCK_THREAD_CPUTIME_ID) spent reading + de-skewing
  // records, and projecting clouds into images.
  double load_seconds = 0;
  double project_seconds = 0;
};

// What loading one record gave (for sharded runs, whose record counters are the union over the
// records that the frames of all shards used).
struct GroundTruthRecordOutcome {
  enum class Status { kLoaded = 0, kMissingOrEmpty = 1, kUnreadable = 2 };
  Status status = Status::kLoaded;
  int64_t points = 0;
  int64_t points_without_pose = 0;
};

// world_from_sensor at any time, bit-identical to KapturePoses::SensorFromWorldAtNs(sensor, t)
// followed by Inverse(), with the per-row inverses and the per-segment slerp angle computed once
// instead of per LiDAR point (de-skew asks for one pose per firing time).
class WorldFromSensorTable {
 public:
  // Returns the table of `sensor_id`, or null when the capture has no trajectory for it or
  // rows whose times coincide after conversion (then callers use KapturePoses directly).
  static std::unique_ptr<const WorldFromSensorTable> Create(const KaptureCapture& capture,
                                                            const KapturePoses& poses,
                                                            TimestampUnit unit,
                                                            const std::string& sensor_id);

  // Returns world_from_sensor at `timestamp_ns`, or nullopt where the trajectory does not cover
  // it. `cursor` (one per caller, initially 0) speeds up queries in time order.
  std::optional<Rigid3d> At(int64_t timestamp_ns, size_t* cursor) const;

 private:
  struct Segment {
    Eigen::Vector4d qa, qb, difference;  // world_from_device rotations, qb on qa's hemisphere
    double theta = 0, sin_theta = 0;
    bool linear = false;
  };
  std::vector<int64_t> times_ns_;
  std::vector<Rigid3d> device_from_world_;
  std::vector<Rigid3d> world_from_device_;
  std::vector<Segment> segments_;
  Rigid3d sensor_from_device_;
  int64_t max_gap_ns_ = 0;
};

// Builds per-image ground truth from the records of a capture (thread-safe).
class GroundTruthSource {
 public:
  // Indexes the records of `capture` (which must outlive this object).
  GroundTruthSource(const KaptureCapture& capture, const KapturePoses& poses, TimestampUnit unit,
                    const GroundTruthSourceOptions& options);

  // Returns the ground truth of an image taken at raw timestamp `timestamp` with pose
  // cam_from_world and (undistorted) camera. `num_records` (may be null) receives the number of
  // records that contributed; `record_indices` (may be null) the indices of every record in the
  // window, loaded or not (see Outcome()). `person_mask` (may be null): the image's person
  // instances in `camera`, for the person-instance test and fill.
  GroundTruthImage ForImage(int64_t timestamp, const Rigid3d& cam_from_world, const Camera& camera,
                            bool keep_points, int* num_records,
                            std::vector<size_t>* record_indices = nullptr,
                            const InstanceMask* person_mask = nullptr);

  // Returns what loading record `index` gave, or nullopt when it was not loaded yet.
  std::optional<GroundTruthRecordOutcome> Outcome(size_t index) const;

  // Returns a copy of the counters.
  GroundTruthSourceStats stats() const;

  // Returns the number of indexed records.
  size_t num_records() const { return records_.size(); }

 private:
  using Cloud = std::shared_ptr<const WorldCloud>;
  Cloud Load(size_t record_index);
  Cloud LoadUncached(size_t record_index);

  const KaptureCapture& capture_;
  const KapturePoses& poses_;
  TimestampUnit unit_;
  GroundTruthSourceOptions options_;
  std::vector<const KaptureRecord*> records_;  // sorted by timestamp
  std::vector<int64_t> times_;                 // ns (raw for seq)
  mutable std::mutex mutex_;
  std::map<size_t, std::shared_future<Cloud>> cache_;
  std::list<size_t> lru_;
  std::set<size_t> failed_;
  std::map<size_t, GroundTruthRecordOutcome> outcomes_;
  // LiDAR sensor id -> pose table (timed captures).
  std::map<std::string, std::unique_ptr<const WorldFromSensorTable>> pose_tables_;
  GroundTruthSourceStats stats_;
};

}  // namespace dnd
