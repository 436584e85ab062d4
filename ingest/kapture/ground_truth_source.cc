#include "ingest/kapture/ground_truth_source.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace {

// CPU time of the calling thread in seconds (immune to other processes on a shared machine).
double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

}  // namespace

DepthTimeMode DepthTimeModeFromName(const std::string& name) {
  if (name == "nearest") return DepthTimeMode::kNearest;
  if (name == "interpolate") return DepthTimeMode::kInterpolate;
  Fail("--depth-time must be nearest or interpolate, got '", name, "'");
}

std::string DepthTimeModeName(DepthTimeMode mode) {
  return mode == DepthTimeMode::kNearest ? "nearest" : "interpolate";
}

void GroundTruthSourceOptions::Check() const {
  dnd::Check(window_s >= 0 && window_s <= 10, "--lidar-window must be in [0, 10] s");
  dnd::Check(depth_window_s >= 0 && depth_window_s <= 10, "--depth-window must be in [0, 10] s");
  dnd::Check(cache_records >= 1, "ground truth cache must hold at least one record");
  projection.Check();
  mesh.Check();
}

std::unique_ptr<const WorldFromSensorTable> WorldFromSensorTable::Create(
    const KaptureCapture& capture, const KapturePoses& poses, TimestampUnit unit,
    const std::string& sensor_id) {
  if (unit == TimestampUnit::kSequence) return nullptr;
  // The source KapturePoses uses: the sensor's own rows, else the first rig holding it.
  std::string device;
  Rigid3d sensor_from_device;
  if (capture.trajectories.count(sensor_id) != 0) {
    device = sensor_id;
  } else {
    for (const auto& [rig_id, members] : capture.rigs) {
      const auto member = members.find(sensor_id);
      if (member == members.end()) continue;
      if (capture.trajectories.count(rig_id) != 0) {
        device = rig_id;
        sensor_from_device = member->second;
        break;
      }
    }
  }
  if (device.empty()) return nullptr;
  auto table = std::unique_ptr<WorldFromSensorTable>(new WorldFromSensorTable());
  table->sensor_from_device_ = sensor_from_device;
  table->max_gap_ns_ = poses.max_gap_ns();
  for (const auto& [timestamp, pose] : capture.trajectories.at(device)) {
    const int64_t ns = *TimestampToNanoseconds(timestamp, unit);
    if (!table->times_ns_.empty() && ns <= table->times_ns_.back()) return nullptr;
    table->times_ns_.push_back(ns);
    table->device_from_world_.push_back(pose);
    table->world_from_device_.push_back(pose.Inverse());
  }
  // The slerp of SlerpShortestArc (core/pose_interpolation.cc), its per-segment part.
  for (size_t i = 0; i + 1 < table->times_ns_.size(); ++i) {
    Segment segment;
    segment.qa = table->world_from_device_[i].rotation.coeffs();
    segment.qb = table->world_from_device_[i + 1].rotation.coeffs();
    double dot = segment.qa.dot(segment.qb);
    if (dot < 0) {
      segment.qb = -segment.qb;
      dot = -dot;
    }
    segment.linear = dot > 1.0 - 1e-12;
    segment.difference = segment.qb - segment.qa;
    if (!segment.linear) {
      segment.theta = std::acos(std::min(1.0, dot));
      segment.sin_theta = std::sin(segment.theta);
    }
    table->segments_.push_back(segment);
  }
  return table;
}

std::optional<Rigid3d> WorldFromSensorTable::At(int64_t t, size_t* cursor) const {
  const size_t n = times_ns_.size();
  if (n == 0) return std::nullopt;
  // upper: the first row at or after t (std::lower_bound), tried at the cursor first.
  size_t upper = *cursor;
  if (!(upper < n && times_ns_[upper] >= t && (upper == 0 || times_ns_[upper - 1] < t))) {
    upper = static_cast<size_t>(std::lower_bound(times_ns_.begin(), times_ns_.end(), t) -
                                times_ns_.begin());
    *cursor = upper;
  }
  Rigid3d device_from_world;
  if (upper < n && times_ns_[upper] == t) {
    device_from_world = device_from_world_[upper];
  } else {
    if (upper == 0 || upper == n) return std::nullopt;
    const int64_t gap = times_ns_[upper] - times_ns_[upper - 1];
    if (gap > max_gap_ns_) return std::nullopt;
    const double alpha = static_cast<double>(t - times_ns_[upper - 1]) / gap;
    const Segment& s = segments_[upper - 1];
    Eigen::Vector4d out;
    if (s.linear) {
      out = s.qa + alpha * s.difference;
    } else {
      out = (std::sin((1 - alpha) * s.theta) / s.sin_theta) * s.qa +
            (std::sin(alpha * s.theta) / s.sin_theta) * s.qb;
    }
    out.normalize();
    Rigid3d world_from_device;
    world_from_device.rotation.coeffs() = out;
    world_from_device.translation = (1 - alpha) * world_from_device_[upper - 1].translation +
                                    alpha * world_from_device_[upper].translation;
    device_from_world = world_from_device.Inverse();
  }
  return (sensor_from_device_ * device_from_world).Inverse();
}

GroundTruthSource::GroundTruthSource(const KaptureCapture& capture, const KapturePoses& poses,
                                     TimestampUnit unit, const GroundTruthSourceOptions& options)
    : capture_(capture), poses_(poses), unit_(unit), options_(options) {
  options_.Check();
  // A depth camera samples a surface densely: its registration is that surface, rasterised.
  if (options_.kind == GroundTruthKind::kDepth) options_.projection.dense_from_surface = true;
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
    if (options_.kind == GroundTruthKind::kLidar && unit_ != TimestampUnit::kSequence &&
        pose_tables_.count(record->sensor_id) == 0) {
      pose_tables_[record->sensor_id] =
          WorldFromSensorTable::Create(capture, poses, unit_, record->sensor_id);
    }
  }
}

GroundTruthSourceStats GroundTruthSource::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

GroundTruthSource::Cloud GroundTruthSource::LoadUncached(size_t index) {
  const KaptureRecord& record = *records_[index];
  const std::filesystem::path path = capture_.RecordPath(record.path);
  auto cloud = std::make_shared<WorldCloud>();
  const bool surfaces = options_.projection.occlusion == "surface";
  int64_t without_pose = 0;
  if (options_.kind == GroundTruthKind::kLidar) {
    const LidarSweep sweep = ReadPcdSweep(path);
    SurfaceTriangles skirts;
    const SurfaceTriangles triangles =
        surfaces ? TriangulateSweep(sweep, options_.mesh, nullptr, &skirts) : SurfaceTriangles();
    std::vector<int32_t> new_index;
    const std::string& sensor = record.sensor_id;
    if (unit_ == TimestampUnit::kSequence) {
      const std::optional<Rigid3d> lidar_from_world =
          poses_.SensorFromWorld(sensor, record.timestamp);
      LidarSweep untimed;
      untimed.points = sweep.points;
      cloud->points = DeskewSweepToWorld(
          untimed, 0,
          [&](int64_t) -> std::optional<Rigid3d> {
            if (!lidar_from_world) return std::nullopt;
            return lidar_from_world->Inverse();
          },
          &without_pose, &new_index);
    } else if (const WorldFromSensorTable* table = pose_tables_.at(sensor).get()) {
      size_t cursor = 0;
      cloud->points = DeskewSweepToWorldWith(
          sweep, times_[index], [&](int64_t t_ns) { return table->At(t_ns, &cursor); },
          &without_pose, &new_index);
    } else {
      cloud->points = DeskewSweepToWorld(
          sweep, times_[index],
          [&](int64_t t_ns) -> std::optional<Rigid3d> {
            const std::optional<Rigid3d> lidar_from_world =
                poses_.SensorFromWorldAtNs(sensor, t_ns);
            if (!lidar_from_world) return std::nullopt;
            return lidar_from_world->Inverse();
          },
          &without_pose, &new_index);
    }
    cloud->triangles = RemapTriangles(triangles, new_index);
    cloud->skirts = RemapTriangles(skirts, new_index);
    // The sensor's pose at the sweep's median firing time.
    int64_t mid_ns = times_[index];
    if (!sweep.time_offset_ns.empty()) {
      std::vector<int64_t> offsets = sweep.time_offset_ns;
      std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
      mid_ns += offsets[offsets.size() / 2];
    }
    if (unit_ == TimestampUnit::kSequence) {
      cloud->sensor_from_world = poses_.SensorFromWorld(sensor, record.timestamp);
    } else if (const WorldFromSensorTable* table = pose_tables_.at(sensor).get()) {
      size_t cursor = 0;
      if (const std::optional<Rigid3d> pose = table->At(mid_ns, &cursor)) {
        cloud->sensor_from_world = pose->Inverse();
      }
    } else {
      cloud->sensor_from_world = poses_.SensorFromWorldAtNs(sensor, mid_ns);
    }
    if (unit_ != TimestampUnit::kSequence) {
      const bool timed = sweep.time_offset_ns.size() == sweep.points.size();
      cloud->time_ns.resize(cloud->points.size());
      for (size_t i = 0; i < new_index.size(); ++i) {
        if (new_index[i] < 0) continue;
        cloud->time_ns[static_cast<size_t>(new_index[i])] =
            times_[index] + (timed ? sweep.time_offset_ns[i] : 0);
      }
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
      cloud->points = DepthMapToWorld(depth, *sensor.camera, *depth_from_world);
      cloud->sensor_from_world = depth_from_world;
      if (surfaces) cloud->triangles = TriangulateDepthGrid(depth, options_.mesh);
      if (unit_ != TimestampUnit::kSequence) cloud->time_ns.assign(cloud->points.size(), times_[index]);
    } else {
      without_pose = CountValidDepth(depth);
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.records_loaded += 1;
  stats_.points_loaded += static_cast<int64_t>(cloud->points.size());
  stats_.points_without_pose += without_pose;
  GroundTruthRecordOutcome& outcome = outcomes_[index];
  outcome.status = GroundTruthRecordOutcome::Status::kLoaded;
  outcome.points = static_cast<int64_t>(cloud->points.size());
  outcome.points_without_pose = without_pose;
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

  const double start = ThreadCpuSeconds();
  Cloud cloud;
  try {
    cloud = LoadUncached(index);
  } catch (const Error& error) {
    const std::string message = error.what();
    std::lock_guard<std::mutex> lock(mutex_);
    failed_.insert(index);
    if (stats_.first_failure.empty()) stats_.first_failure = message;
    GroundTruthRecordOutcome& outcome = outcomes_[index];
    if (message.find("missing") != std::string::npos ||
        message.find("empty") != std::string::npos) {
      stats_.records_missing_or_empty += 1;
      outcome.status = GroundTruthRecordOutcome::Status::kMissingOrEmpty;
    } else {
      stats_.records_unreadable += 1;
      outcome.status = GroundTruthRecordOutcome::Status::kUnreadable;
    }
  }
  promise.set_value(cloud);
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.load_seconds += ThreadCpuSeconds() - start;
  return cloud;
}

GroundTruthImage GroundTruthSource::ForImage(int64_t timestamp, const Rigid3d& cam_from_world,
                                             const Camera& camera, bool keep_points,
                                             int* num_records,
                                             std::vector<size_t>* record_indices,
                                             const InstanceMask* person_mask) {
  std::vector<size_t> selected;
  // Depth cameras: per selected frame, its time partner (ProjectGroundTruth()).
  std::vector<std::optional<size_t>> partners;
  std::optional<int64_t> image_time_ns;
  if (unit_ != TimestampUnit::kSequence) image_time_ns = TimestampToNanoseconds(timestamp, unit_);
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
    if (options_.kind == GroundTruthKind::kDepth && unit_ != TimestampUnit::kSequence) {
      const int64_t t = *TimestampToNanoseconds(timestamp, unit_);
      const int64_t half = static_cast<int64_t>(std::llround(options_.depth_window_s * 0.5e9));
      lo = t - half;
      hi = t + half;
    }
    const auto first = std::lower_bound(times_.begin(), times_.end(), lo);
    // Depth cameras: per sensor, the last frame at or before the image time and the first after.
    std::map<std::string, std::pair<std::optional<size_t>, std::optional<size_t>>> brackets;
    for (auto it = first; it != times_.end() && *it <= hi; ++it) {
      const size_t i = static_cast<size_t>(it - times_.begin());
      if (options_.kind != GroundTruthKind::kDepth || unit_ == TimestampUnit::kSequence) {
        selected.push_back(i);
        continue;
      }
      auto& [before, after] = brackets[records_[i]->sensor_id];
      if (times_[i] <= *image_time_ns) {
        before = i;
      } else if (!after) {
        after = i;
      }
    }
    // The nearest frame (the earlier on a tie); its partner is the other one, when blending.
    std::map<size_t, size_t> nearest_to_other;
    for (const auto& [sensor, bracket] : brackets) {
      const auto& [before, after] = bracket;
      const bool after_nearer =
          !before || (after && times_[*after] - *image_time_ns < *image_time_ns - times_[*before]);
      const size_t nearest = after_nearer ? *after : *before;
      const std::optional<size_t> other = after_nearer ? before : after;
      const bool blend = options_.depth_time == DepthTimeMode::kInterpolate && other &&
                         times_[nearest] != *image_time_ns;
      nearest_to_other[nearest] = blend ? *other : nearest;
    }
    for (const auto& [nearest, other] : nearest_to_other) {
      selected.push_back(nearest);
      partners.push_back(other != nearest ? std::optional<size_t>(other) : std::nullopt);
    }
  }
  std::vector<Cloud> clouds;
  std::vector<const WorldCloud*> pointers, partner_pointers;
  std::vector<size_t> used = selected;
  bool any_partner = false;
  for (size_t k = 0; k < selected.size(); ++k) {
    Cloud cloud = Load(selected[k]);
    if (cloud == nullptr) continue;
    clouds.push_back(cloud);
    pointers.push_back(cloud.get());
    const bool paired = k < partners.size() && partners[k].has_value();
    if (paired) used.push_back(*partners[k]);
    Cloud partner = paired ? Load(*partners[k]) : nullptr;
    if (partner != nullptr) clouds.push_back(partner);
    partner_pointers.push_back(partner.get());
    any_partner = any_partner || partner != nullptr;
  }
  std::sort(used.begin(), used.end());
  if (num_records != nullptr) *num_records = static_cast<int>(clouds.size());
  if (record_indices != nullptr) *record_indices = used;
  const double start = ThreadCpuSeconds();
  GroundTruthImage image = ProjectGroundTruth(pointers, cam_from_world, camera,
                                              options_.projection, keep_points, person_mask,
                                              image_time_ns, any_partner ? &partner_pointers : nullptr);
  const double seconds = ThreadCpuSeconds() - start;
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.project_seconds += seconds;
  return image;
}

std::optional<GroundTruthRecordOutcome> GroundTruthSource::Outcome(size_t index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = outcomes_.find(index);
  if (it == outcomes_.end()) return std::nullopt;
  return it->second;
}

}  // namespace dnd
