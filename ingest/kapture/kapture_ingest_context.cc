#include "ingest/kapture/kapture_ingest_context.h"

#include <algorithm>
#include <cmath>

#include "core_io/depth_io.h"
#include "ingest/kapture/kapture_ingest.h"
#include "ingest/kapture/kapture_time_share.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/string_util.h"
#include "util/unit_lock.h"

namespace dnd::kapture {

namespace fs = std::filesystem;

namespace {

std::set<std::string> ReadListFile(const fs::path& path) {
  std::set<std::string> out;
  for (const std::string& line : ReadLines(path)) {
    const std::string_view text = Trim(line);
    if (text.empty() || text.front() == '#') continue;
    out.insert(std::string(text));
  }
  return out;
}

}  // namespace

std::string RelativeOrAbsolute(const fs::path& path, const fs::path& base) {
  std::error_code error;
  const fs::path relative = fs::relative(fs::absolute(path), fs::absolute(base), error);
  if (!error && !relative.empty() && relative.begin()->string() != "..") return relative.string();
  return fs::absolute(path).lexically_normal().string();
}

void RunParallel(size_t count, int threads, const std::function<void(size_t)>& body,
                 const std::string& label) {
  Progress progress(label, static_cast<int64_t>(count));
  try {
    ParallelFor(count, std::max(1, threads), [&](size_t i) {
      body(i);
      progress.Advance();
    });
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

IngestContext::IngestContext(const KaptureIngestOptions& options_in)
    : options(options_in),
      capture(ReadKapture(options_in.input)),
      unit(options_in.timestamp_unit),
      timed(options_in.timestamp_unit != TimestampUnit::kSequence) {
  poses = std::make_unique<KapturePoses>(
      capture, unit, static_cast<int64_t>(std::llround(options.max_pose_gap_s * 1e9)));

  // Sensors.
  sensors = options.sensors;
  if (sensors.empty()) {
    std::set<std::string> with_records;
    for (const KaptureRecord& record : capture.records_camera)
      with_records.insert(record.sensor_id);
    for (const std::string& id : with_records) {
      if (capture.Sensor(id).type == "camera") sensors.push_back(id);
    }
  }
  Check(!sensors.empty(), options.input.string(), ": no camera records (records_camera.txt)");
  for (const std::string& id : sensors) {
    const auto it = capture.sensors.find(id);
    if (it == capture.sensors.end()) {
      Fail("--sensors: unknown sensor '", id, "' (not in ",
           (options.input / "sensors/sensors.txt").string(), ")");
    }
    const KaptureSensor& sensor = it->second;
    Check(sensor.type == "camera", "--sensors: '", id, "' is a ", sensor.type, ", not a camera");
    Check(sensor.camera.has_value(), "sensor '", id, "' (sensors.txt:", sensor.line,
          "): ", sensor.camera_problem);
    raw_cameras[id] = *sensor.camera;
    target_cameras[id] = TargetPinholeCamera(*sensor.camera, options.max_width);
    camera_index[id] = static_cast<int>(colmap_cameras.size());
    colmap_cameras.push_back(target_cameras[id]);
  }

  // Candidates: each sensor's records in time order, indexed in that order.
  for (const std::string& id : sensors) {
    std::vector<const KaptureRecord*> records;
    for (const KaptureRecord& record : capture.records_camera) {
      if (record.sensor_id == id) records.push_back(&record);
    }
    std::stable_sort(
        records.begin(), records.end(),
        [](const KaptureRecord* a, const KaptureRecord* b) { return a->timestamp < b->timestamp; });
    for (size_t i = 0; i < records.size(); ++i) {
      if (options.max_frames_per_sensor > 0 &&
          static_cast<int64_t>(i) >= options.max_frames_per_sensor)
        break;
      Candidate c;
      c.record = records[i];
      c.sensor_id = id;
      c.index = static_cast<int64_t>(i);
      c.id = StrCat(SafeSensorName(id), "_",
                    std::string(6 - std::min<size_t>(6, std::to_string(i).size()), '0'), i);
      candidates.push_back(c);
    }
  }
  // Process in time order across sensors so that the cached LiDAR sweeps of a time window are
  // reused by every camera (the output order stays per sensor).
  order.resize(candidates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return candidates[a].record->timestamp < candidates[b].record->timestamp;
  });

  if (!options.test_list.empty()) test_names = ReadListFile(options.test_list);
  if (options.test_every > 0) {
    std::vector<int64_t> times;
    for (const KaptureRecord& record : capture.records_camera) times.push_back(record.timestamp);
    test_times = EveryNthImageTime(times, options.test_every);
  }

  // Ground truth source.
  gt_options = options.gt;
  gt_source = options.gt_source;
  if (gt_source == "auto") {
    gt_source = !capture.records_lidar.empty()   ? "lidar"
                : !capture.records_depth.empty() ? "depth"
                                                 : "none";
  }
  gt_options.kind = gt_source == "lidar"   ? GroundTruthKind::kLidar
                    : gt_source == "depth" ? GroundTruthKind::kDepth
                                           : GroundTruthKind::kNone;
  ground_truth = std::make_unique<GroundTruthSource>(capture, *poses, unit, gt_options);
  if (!timed && gt_options.kind != GroundTruthKind::kNone) {
    notes.push_back(
        "--timestamp-unit seq: ground truth uses only records with the image's "
        "sequence number, without de-skew");
  }

  encoding = DefaultDepthEncoding();
  depth_ext = DepthFormatExtension(encoding.format);
  for (const std::string& id : sensors) {
    undistorters[id] = std::make_unique<Undistorter>(raw_cameras[id], target_cameras[id]);
  }
  if (!options.masks.empty() && fs::is_regular_file(options.masks) &&
      options.masks.extension() == ".json") {
    coco_masks = std::make_unique<const CocoMasks>(CocoMasks::Read(options.masks));
  }
  mask_source = !options.mask_source.empty() ? options.mask_source
                : options.masks.empty()      ? "none"
                : coco_masks                 ? "coco_json"
                                             : "external";
}

Partition IngestContext::PartitionOf(const Candidate& c) const {
  if (test_names.count(c.id) != 0 || test_names.count(c.record->path) != 0) return Partition::kTest;
  if (std::find(options.test_sequences.begin(), options.test_sequences.end(), c.sensor_id) !=
      options.test_sequences.end()) {
    return Partition::kTest;
  }
  if (test_times.count(c.record->timestamp) != 0) return Partition::kTest;
  if (options.test_time_range && c.record->timestamp >= options.test_time_range->first &&
      c.record->timestamp <= options.test_time_range->second) {
    return Partition::kTest;
  }
  return Partition::kTrain;
}

// Creates the output subfolders of frames.
void CreateFrameFolders(const fs::path& out) {
  for (const fs::path& dir : FrameFolders(out)) CreateDirectories(dir);
}

std::vector<fs::path> FrameFolders(const fs::path& out) {
  std::vector<fs::path> dirs;
  for (const char* sub : {"rgb", "mask", "gt", "gt_confidence", "gt_reason", "sparse"})
    dirs.push_back(out / sub);
  return dirs;
}

int RemoveFrameTemporaries(const IngestContext& ctx, const std::vector<fs::path>& dirs,
                           int64_t begin, int64_t end) {
  std::set<std::string> ids;
  for (int64_t position = begin; position < end; ++position)
    ids.insert(ctx.candidates[ctx.order[static_cast<size_t>(position)]].id);
  const auto owned = [&](const std::string& target) {
    return ids.count(fs::path(target).stem().string()) != 0;
  };
  int removed = 0;
  for (const fs::path& dir : dirs) removed += RemoveOwnedTemporaries(dir, owned);
  return removed;
}

}  // namespace dnd::kapture
