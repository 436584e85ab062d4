#include "ingest/kapture/ground_truth_source.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

void GroundTruthSourceOptions::Check() const {
  dnd::Check(window_s >= 0 && window_s <= 10, "--lidar-window must be in [0, 10] s");
  dnd::Check(cache_records >= 1, "ground truth cache must hold at least one record");
  projection.Check();
}

GroundTruthSource::GroundTruthSource(const KaptureCapture& capture, const KapturePoses& poses,
                                     TimestampUnit unit, const GroundTruthSourceOptions& options)
    : capture_(capture), poses_(poses), unit_(unit), options_(options) {
  options_.Check();
  if (options_.kind == GroundTruthKind::kNone) return;
  const std::vector<KaptureRecord>& all =
      options_.kind == GroundTruthKind::kLidar ? capture.records_lidar : capture.records_depth;
  for (const std::string& id : options_.sensors) {
    const KaptureSensor& sensor = capture.Sensor(id);
    const std::string expected = options_.kind == GroundTruthKind::kLidar ? "lidar" : "depth";
    Check(sensor.type == expected, "sensor '", id, "' is a ", sensor.type, ", not a ", expected);
  }
  for (const KaptureRecord& record : all) {
    if (!options_.sensors.empty() && std::find(options_.sensors.begin(), options_.sensors.end(),
                                               record.sensor_id) == options_.sensors.end()) {
      continue;
    }
    records_.push_back(&record);
  }
  std::stable_sort(
      records_.begin(), records_.end(),
      [](const KaptureRecord* a, const KaptureRecord* b) { return a->timestamp < b->timestamp; });
  for (const KaptureRecord* record : records_) {
    const std::optional<int64_t> ns = TimestampToNanoseconds(record->timestamp, unit_);
    times_.push_back(ns ? *ns : record->timestamp);
  }
}

GroundTruthSourceStats GroundTruthSource::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

GroundTruthSource::Cloud GroundTruthSource::LoadUncached(size_t index) {
  const KaptureRecord& record = *records_[index];
  const std::filesystem::path path = capture_.RecordPath(record.path);
  auto cloud = std::make_shared<std::vector<Eigen::Vector3f>>();
  int64_t without_pose = 0;
  if (options_.kind == GroundTruthKind::kLidar) {
    const LidarSweep sweep = ReadPcdSweep(path);
    const std::string& sensor = record.sensor_id;
    if (unit_ == TimestampUnit::kSequence) {
      const std::optional<Rigid3d> lidar_from_world =
          poses_.SensorFromWorld(sensor, record.timestamp);
      LidarSweep untimed;
      untimed.points = sweep.points;
      *cloud = DeskewSweepToWorld(
          untimed, 0,
          [&](int64_t) -> std::optional<Rigid3d> {
            if (!lidar_from_world) return std::nullopt;
            return lidar_from_world->Inverse();
          },
          &without_pose);
    } else {
      *cloud = DeskewSweepToWorld(
          sweep, times_[index],
          [&](int64_t t_ns) -> std::optional<Rigid3d> {
            const std::optional<Rigid3d> lidar_from_world =
                poses_.SensorFromWorldAtNs(sensor, t_ns);
            if (!lidar_from_world) return std::nullopt;
            return lidar_from_world->Inverse();
          },
          &without_pose);
    }
  } else {
    const KaptureSensor& sensor = capture_.Sensor(record.sensor_id);
    Check(sensor.camera.has_value(), record.where, ": depth sensor '", sensor.id,
          "' has no usable camera model (", sensor.camera_problem, ")");
    const int64_t size = FileSizeOrMinusOne(path);
    if (size < 0) Fail(path.string(), ": depth file is missing");
    if (size == 0) Fail(path.string(), ": depth file is empty (0 bytes)");
    DepthEncoding encoding;
    encoding.format = "kapture_depth";
    const DepthMap depth = ReadDepth(path, encoding, sensor.camera->width, sensor.camera->height);
    const std::optional<Rigid3d> depth_from_world =
        poses_.SensorFromWorld(sensor.id, record.timestamp);
    if (depth_from_world) {
      *cloud = DepthMapToWorld(depth, *sensor.camera, *depth_from_world);
    } else {
      without_pose = CountValidDepth(depth);
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.records_loaded += 1;
  stats_.points_loaded += static_cast<int64_t>(cloud->size());
  stats_.points_without_pose += without_pose;
  return cloud;
}

GroundTruthSource::Cloud GroundTruthSource::Load(size_t index) {
  std::promise<Cloud> promise;
  std::shared_future<Cloud> pending;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failed_.count(index) != 0) return nullptr;
    const auto it = cache_.find(index);
    if (it != cache_.end()) {
      lru_.remove(index);
      lru_.push_back(index);
      pending = it->second;
    } else {
      cache_[index] = promise.get_future().share();
      lru_.push_back(index);
      while (lru_.size() > options_.cache_records) {
        cache_.erase(lru_.front());
        lru_.pop_front();
      }
    }
  }
  // Another thread loads (or loaded) this record: wait outside the lock.
  if (pending.valid()) return pending.get();

  const auto start = std::chrono::steady_clock::now();
  Cloud cloud;
  try {
    cloud = LoadUncached(index);
  } catch (const Error& error) {
    const std::string message = error.what();
    std::lock_guard<std::mutex> lock(mutex_);
    failed_.insert(index);
    if (message.find("missing") != std::string::npos ||
        message.find("empty") != std::string::npos) {
      stats_.records_missing_or_empty += 1;
    } else {
      stats_.records_unreadable += 1;
    }
  }
  promise.set_value(cloud);
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.load_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return cloud;
}

GroundTruthImage GroundTruthSource::ForImage(int64_t timestamp, const Rigid3d& cam_from_world,
                                             const Camera& camera, bool keep_points,
                                             int* num_records) {
  std::vector<size_t> selected;
  if (options_.kind != GroundTruthKind::kNone && !records_.empty()) {
    int64_t lo, hi;
    if (unit_ == TimestampUnit::kSequence) {
      lo = hi = timestamp;
    } else {
      const int64_t t = *TimestampToNanoseconds(timestamp, unit_);
      const int64_t half = static_cast<int64_t>(std::llround(options_.window_s * 0.5e9));
      lo = t - half;
      hi = t + half;
    }
    const auto first = std::lower_bound(times_.begin(), times_.end(), lo);
    for (auto it = first; it != times_.end() && *it <= hi; ++it) {
      selected.push_back(static_cast<size_t>(it - times_.begin()));
    }
  }
  std::vector<Cloud> clouds;
  std::vector<const std::vector<Eigen::Vector3f>*> pointers;
  for (size_t index : selected) {
    Cloud cloud = Load(index);
    if (cloud == nullptr) continue;
    clouds.push_back(cloud);
    pointers.push_back(cloud.get());
  }
  if (num_records != nullptr) *num_records = static_cast<int>(pointers.size());
  return ProjectGroundTruth(pointers, cam_from_world, camera, options_.projection, keep_points);
}

}  // namespace dnd
