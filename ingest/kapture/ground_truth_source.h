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
#include <set>
#include <string>
#include <vector>

#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/lidar_ground_truth.h"

namespace dnd {

// Where ground truth comes from.
enum class GroundTruthKind { kNone, kLidar, kDepth };

// Options of GroundTruthSource.
struct GroundTruthSourceOptions {
  GroundTruthKind kind = GroundTruthKind::kLidar;
  // Total window length around the image time.
  double window_s = 0.3;
  // Sensor ids to use (empty: every LiDAR / depth sensor with records).
  std::vector<std::string> sensors;
  // Number of de-skewed records kept in memory.
  size_t cache_records = 48;
  GroundTruthProjectionOptions projection;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Counters of a GroundTruthSource (records are counted once each).
struct GroundTruthSourceStats {
  int64_t records_loaded = 0;
  int64_t records_missing_or_empty = 0;
  int64_t records_unreadable = 0;
  int64_t points_loaded = 0;
  int64_t points_without_pose = 0;
  double load_seconds = 0;
};

// Builds per-image ground truth from the records of a capture (thread-safe).
class GroundTruthSource {
 public:
  // Indexes the records of `capture` (which must outlive this object).
  GroundTruthSource(const KaptureCapture& capture, const KapturePoses& poses, TimestampUnit unit,
                    const GroundTruthSourceOptions& options);

  // Returns the ground truth of an image taken at raw timestamp `timestamp` with pose
  // cam_from_world and (undistorted) camera. `num_records` (may be null) receives the number of
  // records that contributed.
  GroundTruthImage ForImage(int64_t timestamp, const Rigid3d& cam_from_world, const Camera& camera,
                            bool keep_points, int* num_records);

  // Returns a copy of the counters.
  GroundTruthSourceStats stats() const;

  // Returns the number of indexed records.
  size_t num_records() const { return records_.size(); }

 private:
  using Cloud = std::shared_ptr<const std::vector<Eigen::Vector3f>>;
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
  GroundTruthSourceStats stats_;
};

}  // namespace dnd
