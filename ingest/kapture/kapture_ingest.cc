#include "ingest/kapture/kapture_ingest.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "core/projection.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/colmap/colmap_model.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

void KaptureIngestOptions::Check() const {
  dnd::Check(!input.empty(), "--input is required");
  dnd::Check(!out.empty(), "--out is required");
  dnd::Check(
      gt_source == "auto" || gt_source == "lidar" || gt_source == "depth" || gt_source == "none",
      "--gt-source must be auto, lidar, depth or none, got '", gt_source, "'");
  dnd::Check(sparse == "colmap" || sparse == "kapture" || sparse == "none",
             "--sparse must be colmap, kapture or none, got '", sparse, "'");
  dnd::Check(sparse_points == "track" || sparse_points == "all",
             "--sparse-points must be track or all, got '", sparse_points, "'");
  dnd::Check(sparse_splat_radius_px > 0 && sparse_splat_radius_px <= 32,
             "--splat-radius must be in (0, 32]");
  dnd::Check(scale == "metric" || scale == "relative", "--scale must be metric or relative");
  dnd::Check(map_images == "all" || map_images == "train", "--map-images must be all or train");
  dnd::Check(
      matcher.empty() || matcher == "sequential" || matcher == "exhaustive" || matcher == "spatial",
      "--matcher must be sequential, exhaustive or spatial");
  dnd::Check(max_pose_gap_s > 0, "--max-pose-gap must be > 0");
  dnd::Check(min_track_length >= 2, "--min-track-length must be >= 2");
  dnd::Check(min_triangulation_angle_deg >= 0 && min_triangulation_angle_deg < 90,
             "--min-tri-angle must be in [0, 90) degrees");
  dnd::Check(max_width >= 0, "--max-width must be >= 0");
  dnd::Check(num_threads >= 1 && num_threads <= 256, "--threads must be in [1, 256]");
  dnd::Check(max_frames_per_sensor >= 0, "--max-frames must be >= 0");
  if (world_up) dnd::Check(world_up->norm() > 0, "--world-up must be a non-zero vector");
  gt.Check();
  if (!colmap_model.empty()) dnd::Check(sparse == "colmap", "--colmap-model needs --sparse colmap");
  dnd::Check(stage == "all" || stage == "model" || stage == "frames" || stage == "merge",
             "--stage must be all, model, frames or merge, got '", stage, "'");
  if (stage == "frames") {
    dnd::Check(!shard.empty(), "--stage frames needs --shard I/N (e.g. 0/1)");
    ParseShardSpec(shard);
  } else {
    dnd::Check(shard.empty(), "--shard is only for --stage frames (got --stage ", stage, ")");
  }
}

std::pair<int64_t, int64_t> ParseShardSpec(const std::string& text) {
  const std::vector<std::string> parts = SplitAndTrim(text, '/');
  const std::optional<int64_t> index = parts.size() == 2 ? ParseInt64(parts[0]) : std::nullopt;
  const std::optional<int64_t> count = parts.size() == 2 ? ParseInt64(parts[1]) : std::nullopt;
  dnd::Check(index.has_value() && count.has_value(), "--shard must be I/N with integers, got '",
             text, "'");
  dnd::Check(*count >= 1 && *count <= 1'000'000, "--shard '", text, "': N must be in [1, 1000000]");
  dnd::Check(*index >= 0 && *index < *count, "--shard '", text, "': I must be in [0, ", *count - 1,
             "] (shards are numbered from 0)");
  return {*index, *count};
}

std::pair<int64_t, int64_t> ShardRange(int64_t count, int64_t index, int64_t num_shards) {
  return {index * count / num_shards, (index + 1) * count / num_shards};
}

std::string SafeSensorName(const std::string& sensor_id) {
  std::string out;
  for (char c : sensor_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    out += ok ? c : '_';
  }
  if (out.empty() || out == "." || out == "..") out = "sensor" + out;
  return out;
}

std::optional<Eigen::Vector3d> ReadWorldUpFromScene(const fs::path& input) {
  for (const fs::path& path :
       {input / "oracle" / "scene.json", input / ".." / "oracle" / "scene.json"}) {
    if (!fs::exists(path)) continue;
    json scene;
    try {
      scene = json::parse(ReadFileToString(path));
    } catch (const json::exception& error) {
      Fail(path.string(), ": invalid JSON: ", error.what());
    }
    const auto it = scene.find("world_up");
    if (it == scene.end()) continue;
    if (!it->is_array() || it->size() != 3) Fail(path.string(), ": 'world_up' must be [x, y, z]");
    Eigen::Vector3d up((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    Check(up.norm() > 0, path.string(), ": 'world_up' is zero");
    return up.normalized();
  }
  return std::nullopt;
}

std::string KaptureIngestSummary::ToText() const {
  std::string out;
  if (stage != "all") out += StrCat("stage:                     ", stage, "\n");
  out += StrCat("camera records:            ", records, "\n");
  out += StrCat("frames written:            ", frames_written, "\n");
  out += StrCat("skipped, no pose:          ", skipped_no_pose, "\n");
  out += StrCat("skipped, missing/empty:    ", skipped_missing_image, "\n");
  out += StrCat("skipped, unreadable image: ", skipped_unreadable_image, "\n");
  out += StrCat("masks written / missing / bad: ", masks_written, " / ", masks_missing, " / ",
                masks_bad, "\n");
  out += StrCat("frames with ground truth:  ", frames_with_gt, " (records loaded ",
                gt.records_loaded, ", missing/empty ", gt.records_missing_or_empty, ", unreadable ",
                gt.records_unreadable, ", points ", gt.points_loaded, ", points without pose ",
                gt.points_without_pose, ")\n");
  out += StrCat("frames with sparse depth:  ", frames_with_sparse,
                " (> 100 points: ", frames_over_100_sparse, ")\n");
  out += StrCat("model: ", model_kind.empty() ? "none" : model_kind, " (", model_points,
                " points; dropped: ", dynamic_points_dropped, " observed on people, ",
                weak_points_dropped, " short track or small triangulation angle)\n");
  if (frames_reused > 0) out += StrCat("frames reused (finished before): ", frames_reused, "\n");
  char timing[512];
  const int64_t processed = frames_written - frames_reused;
  std::snprintf(timing, sizeof(timing),
                "seconds: frames %.2f (%.1f frames/s, %lld frames processed), colmap %.2f, "
                "sparse %.2f\n",
                frames_seconds, frames_seconds > 0 ? processed / frames_seconds : 0.0,
                static_cast<long long>(processed), colmap_seconds, sparse_seconds);
  out += timing;
  if (gt.points_loaded > 0) {
    // CPU seconds of the worker threads: the rate the LiDAR work alone reaches on them.
    const double lidar_seconds = (gt.load_seconds + gt.project_seconds) / std::max(1, num_threads);
    std::snprintf(timing, sizeof(timing),
                  "ground truth: %.2f M points loaded+de-skewed in %.2f CPU-s (%.2f M/s per "
                  "core), %.2f M point projections in %.2f CPU-s (%.2f M/s per core); "
                  "LiDAR points (loaded+de-skewed+projected)/s on %d threads: %.2f M\n",
                  gt.points_loaded * 1e-6, gt.load_seconds,
                  gt.load_seconds > 0 ? gt.points_loaded * 1e-6 / gt.load_seconds : 0.0,
                  gt_points_projected * 1e-6, gt.project_seconds,
                  gt.project_seconds > 0 ? gt_points_projected * 1e-6 / gt.project_seconds : 0.0,
                  num_threads, lidar_seconds > 0 ? gt.points_loaded * 1e-6 / lidar_seconds : 0.0);
    out += timing;
  }
  for (const std::string& note : notes) out += "note: " + note + "\n";
  return out;
}

namespace {

// One selected camera record.
struct Candidate {
  const KaptureRecord* record = nullptr;
  std::string sensor_id;
  int64_t index = 0;
  std::string id;
};

enum class FrameStatus { kPending, kWritten, kNoPose, kMissingImage, kUnreadableImage };

const char* FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kWritten:
      return "written";
    case FrameStatus::kNoPose:
      return "no_pose";
    case FrameStatus::kMissingImage:
      return "missing_image";
    case FrameStatus::kUnreadableImage:
      return "unreadable_image";
    case FrameStatus::kPending:
      break;
  }
  return "pending";
}

FrameStatus FrameStatusFromName(const std::string& name, const std::string& where) {
  for (FrameStatus status : {FrameStatus::kWritten, FrameStatus::kNoPose,
                             FrameStatus::kMissingImage, FrameStatus::kUnreadableImage}) {
    if (name == FrameStatusName(status)) return status;
  }
  Fail(where, ": unknown frame status '", name, "'");
}

// Counters of one frame (summed into KaptureIngestSummary).
struct FrameCounters {
  int64_t masks_written = 0;
  int64_t masks_missing = 0;
  int64_t masks_bad = 0;
  int64_t with_gt = 0;
  int64_t gt_points_projected = 0;
  int64_t with_sparse = 0;
  int64_t over_100_sparse = 0;
  int64_t sparse_points = 0;
};

json CountersToJson(const FrameCounters& c) {
  return {{"masks_written", c.masks_written},
          {"masks_missing", c.masks_missing},
          {"masks_bad", c.masks_bad},
          {"with_gt", c.with_gt},
          {"gt_points_projected", c.gt_points_projected},
          {"with_sparse", c.with_sparse},
          {"over_100_sparse", c.over_100_sparse},
          {"sparse_points", c.sparse_points}};
}

FrameCounters CountersFromJson(const json& j) {
  FrameCounters c;
  c.masks_written = j.at("masks_written").get<int64_t>();
  c.masks_missing = j.at("masks_missing").get<int64_t>();
  c.masks_bad = j.at("masks_bad").get<int64_t>();
  c.with_gt = j.at("with_gt").get<int64_t>();
  c.gt_points_projected = j.at("gt_points_projected").get<int64_t>();
  c.with_sparse = j.at("with_sparse").get<int64_t>();
  c.over_100_sparse = j.at("over_100_sparse").get<int64_t>();
  c.sparse_points = j.at("sparse_points").get<int64_t>();
  return c;
}

void AddCounters(const FrameCounters& c, KaptureIngestSummary* summary) {
  summary->masks_written += c.masks_written;
  summary->masks_missing += c.masks_missing;
  summary->masks_bad += c.masks_bad;
  summary->frames_with_gt += c.with_gt;
  summary->gt_points_projected += c.gt_points_projected;
  summary->frames_with_sparse += c.with_sparse;
  summary->frames_over_100_sparse += c.over_100_sparse;
  summary->sparse_points_total += c.sparse_points;
}

struct FrameWork {
  Candidate candidate;
  FrameStatus status = FrameStatus::kPending;
  FrameRecord frame;
  InstanceMask mask;  // undistorted, kept for the sparse stage (empty when none)
  bool mask_binary = false;
  bool has_mask = false;
  FrameCounters counters;
  std::vector<std::string> notes;
  // Indices of the ground-truth records in the frame's window.
  std::vector<size_t> gt_records;
};

std::set<std::string> ReadListFile(const fs::path& path) {
  std::set<std::string> out;
  for (const std::string& line : ReadLines(path)) {
    const std::string_view text = Trim(line);
    if (text.empty() || text.front() == '#') continue;
    out.insert(std::string(text));
  }
  return out;
}

std::string RelativeOrAbsolute(const fs::path& path, const fs::path& base) {
  std::error_code error;
  const fs::path relative = fs::relative(fs::absolute(path), fs::absolute(base), error);
  if (!error && !relative.empty() && relative.begin()->string() != "..") return relative.string();
  return fs::absolute(path).lexically_normal().string();
}

void RunParallel(size_t count, int threads, const std::function<void(size_t)>& body,
                 const std::string& label) {
  Progress progress(label, static_cast<int64_t>(count));
  std::atomic<size_t> next{0};
  std::mutex error_mutex;
  std::string first_error;
  auto worker = [&]() {
    while (true) {
      const size_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        body(i);
      } catch (const std::exception& error) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = error.what();
        next = count;
        return;
      }
      progress.Advance();
    }
  };
  std::vector<std::thread> pool;
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(count)));
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
  progress.Finish();
  if (!first_error.empty()) throw Error(first_error);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The options that change outputs (all but --stage, --shard, --threads), for the plan.
json OptionsFingerprint(const KaptureIngestOptions& o) {
  json j;
  j["input"] = fs::absolute(o.input).lexically_normal().string();
  j["masks"] = o.masks.empty() ? "" : fs::absolute(o.masks).lexically_normal().string();
  j["dataset"] = o.dataset;
  j["sensors"] = o.sensors;
  j["timestamp_unit"] = TimestampUnitName(o.timestamp_unit);
  j["world_up"] =
      o.world_up ? json::array({o.world_up->x(), o.world_up->y(), o.world_up->z()}) : json(nullptr);
  j["max_pose_gap_s"] = o.max_pose_gap_s;
  j["gt_source"] = o.gt_source;
  j["lidar_window_s"] = o.gt.window_s;
  j["lidar_sensors"] = o.gt.sensors;
  j["gt_cache_records"] = o.gt.cache_records;
  j["gt_min_depth_m"] = o.gt.projection.min_depth_m;
  j["gt_max_depth_m"] = o.gt.projection.max_depth_m;
  j["gt_zbuffer_radius_px"] = o.gt.projection.zbuffer_radius_px;
  j["gt_occlusion_tolerance"] = o.gt.projection.occlusion_tolerance;
  j["gt_occlusion_radius_px"] = o.gt.projection.occlusion_radius_px;
  j["gt_occlusion_cell_px"] = o.gt.projection.occlusion_cell_px;
  j["mask_mode"] = static_cast<int>(o.mask_mode);
  j["mask_source"] = o.mask_source;
  j["max_width"] = o.max_width;
  j["sparse"] = o.sparse;
  j["sparse_points"] = o.sparse_points;
  j["sparse_splat_radius_px"] = o.sparse_splat_radius_px;
  j["drop_dynamic_points"] = o.drop_dynamic_points;
  j["min_track_length"] = o.min_track_length;
  j["min_triangulation_angle_deg"] = o.min_triangulation_angle_deg;
  j["scale"] = o.scale;
  j["colmap_model"] =
      o.colmap_model.empty() ? "" : fs::absolute(o.colmap_model).lexically_normal().string();
  j["map_images"] = o.map_images;
  j["matcher"] = o.matcher;
  j["colmap_binary"] = o.colmap.binary;
  j["colmap_max_num_features"] = o.colmap.max_num_features;
  j["colmap_max_image_size"] = o.colmap.max_image_size;
  j["colmap_first_octave"] = o.colmap.first_octave;
  j["colmap_sequential_overlap"] = o.colmap.sequential_overlap;
  j["colmap_spatial_max_neighbors"] = o.colmap.spatial_max_neighbors;
  j["test_list"] = o.test_list.empty() ? "" : fs::absolute(o.test_list).lexically_normal().string();
  j["test_sequences"] = o.test_sequences;
  j["test_time_range"] = o.test_time_range
                             ? json::array({o.test_time_range->first, o.test_time_range->second})
                             : json(nullptr);
  j["max_frames_per_sensor"] = o.max_frames_per_sensor;
  return j;
}

// Everything every stage derives from the capture and the options. Not movable: the poses and
// the ground-truth source keep references into it.
struct IngestContext {
  explicit IngestContext(const KaptureIngestOptions& options_in);
  IngestContext(const IngestContext&) = delete;
  IngestContext& operator=(const IngestContext&) = delete;

  Partition PartitionOf(const Candidate& c) const;

  KaptureIngestOptions options;
  KaptureCapture capture;
  TimestampUnit unit;
  bool timed;
  std::unique_ptr<KapturePoses> poses;
  std::vector<std::string> sensors;
  std::map<std::string, Camera> raw_cameras, target_cameras;
  std::map<std::string, int> camera_index;
  std::vector<Camera> colmap_cameras;
  std::vector<Candidate> candidates;
  // Processing order: positions -> candidate index (time order across sensors).
  std::vector<size_t> order;
  std::set<std::string> test_names;
  GroundTruthSourceOptions gt_options;
  std::string gt_source;
  std::unique_ptr<GroundTruthSource> ground_truth;
  DepthEncoding encoding;
  std::string depth_ext;
  std::map<std::string, std::unique_ptr<Undistorter>> undistorters;
  std::string mask_source;
  std::vector<std::string> notes;
};

IngestContext::IngestContext(const KaptureIngestOptions& options_in)
    : options(options_in),
      capture(ReadKapture(options_in.input)),
      unit(options_in.timestamp_unit),
      timed(options_in.timestamp_unit != TimestampUnit::kSequence) {
  poses = std::make_unique<KapturePoses>(
      capture, unit, static_cast<int64_t>(std::llround(options.max_pose_gap_s * 1e9)));
  if (!options.world_up) options.world_up = ReadWorldUpFromScene(options.input);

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
  mask_source =
      !options.mask_source.empty() ? options.mask_source
      : options.masks.empty()
          ? "none"
          : (options.masks.string().find("oracle") != std::string::npos ? "oracle" : "external");
}

Partition IngestContext::PartitionOf(const Candidate& c) const {
  if (test_names.count(c.id) != 0 || test_names.count(c.record->path) != 0) return Partition::kTest;
  if (std::find(options.test_sequences.begin(), options.test_sequences.end(), c.sensor_id) !=
      options.test_sequences.end()) {
    return Partition::kTest;
  }
  if (options.test_time_range && c.record->timestamp >= options.test_time_range->first &&
      c.record->timestamp <= options.test_time_range->second) {
    return Partition::kTest;
  }
  return Partition::kTrain;
}

// Creates the output subfolders of frames.
void CreateFrameFolders(const fs::path& out) {
  for (const char* sub : {"rgb", "mask", "gt", "gt_confidence", "sparse"})
    CreateDirectories(out / sub);
}

// Reads and undistorts the person mask of candidate `c` (raw size `width` x `height`); returns
// false when there is none. Throws dnd::Error for a bad mask.
bool ReadUndistortedMask(const IngestContext& ctx, const Candidate& c, int width, int height,
                         InstanceMask* mask, bool* binary, bool* missing) {
  *missing = false;
  if (ctx.options.masks.empty()) return false;
  const fs::path mask_path = (ctx.options.masks / c.record->path).replace_extension(".png");
  if (FileSizeOrMinusOne(mask_path) <= 0) {
    *missing = true;
    return false;
  }
  const InstanceMask raw_mask =
      ReadPersonMask(mask_path, width, height, ctx.options.mask_mode, binary);
  *mask = ctx.undistorters.at(c.sensor_id)->Mask(raw_mask, mask_path.string());
  return true;
}

// Stage 1 of one frame: pose, rgb, and (unless `rgb_only`) mask and ground truth.
void IngestFrame(IngestContext& ctx, FrameWork& w, bool rgb_only) {
  const Candidate& c = w.candidate;
  const fs::path& out = ctx.options.out;
  const std::optional<Rigid3d> cam_from_world =
      ctx.poses->SensorFromWorld(c.sensor_id, c.record->timestamp);
  if (!cam_from_world) {
    w.status = FrameStatus::kNoPose;
    return;
  }
  const fs::path image_path = ctx.capture.RecordPath(c.record->path);
  if (FileSizeOrMinusOne(image_path) <= 0) {
    w.status = FrameStatus::kMissingImage;
    return;
  }
  const Camera& raw_camera = ctx.raw_cameras.at(c.sensor_id);
  RgbImage raw;
  try {
    raw = ReadRgb(image_path);
    if (raw.width != raw_camera.width || raw.height != raw_camera.height) {
      Fail(image_path.string(), ": image is ", raw.width, "x", raw.height, " but sensor '",
           c.sensor_id, "' is ", raw_camera.width, "x", raw_camera.height);
    }
  } catch (const Error& error) {
    w.notes.push_back(StrCat("skipped: ", error.what()));
    w.status = FrameStatus::kUnreadableImage;
    return;
  }
  const Camera& camera = ctx.target_cameras.at(c.sensor_id);
  const Undistorter& undistorter = *ctx.undistorters.at(c.sensor_id);
  FrameRecord& frame = w.frame;
  frame.id = c.id;
  frame.sensor_id = c.sensor_id;
  frame.sequence = c.sensor_id;
  frame.index = c.index;
  frame.timestamp_ns = TimestampToNanoseconds(c.record->timestamp, ctx.unit);
  frame.partition = ctx.PartitionOf(c);
  frame.camera = camera;
  frame.cam_from_world = *cam_from_world;
  frame.extra["kapture_image"] = c.record->path;
  frame.extra["kapture_timestamp"] = c.record->timestamp;
  frame.rgb = "rgb/" + c.id + ".png";
  WriteRgb(out / frame.rgb, undistorter.Rgb(raw, image_path.string()));
  w.status = FrameStatus::kWritten;
  if (rgb_only) return;
  // Mask.
  try {
    bool missing = false;
    w.has_mask =
        ReadUndistortedMask(ctx, c, raw.width, raw.height, &w.mask, &w.mask_binary, &missing);
    if (missing) ++w.counters.masks_missing;
    if (w.has_mask) {
      frame.mask = "mask/" + c.id + ".png";
      WriteInstanceMask(out / frame.mask, w.mask);
      const CrowdStats crowd = ComputeCrowdStats(w.mask);
      frame.stats.crowd_density = crowd.crowd_density;
      frame.stats.num_people = crowd.num_people;
      ++w.counters.masks_written;
    }
  } catch (const Error& error) {
    w.has_mask = false;
    w.mask = InstanceMask();
    frame.mask.clear();
    ++w.counters.masks_bad;
    w.notes.push_back(StrCat("mask skipped: ", error.what()));
  }
  // Ground truth.
  if (ctx.gt_options.kind != GroundTruthKind::kNone) {
    int num_records = 0;
    GroundTruthImage gt = ctx.ground_truth->ForImage(c.record->timestamp, *cam_from_world, camera,
                                                     false, &num_records, &w.gt_records);
    if (num_records > 0 && gt.num_written > 0) {
      frame.gt = "gt/" + c.id + ctx.depth_ext;
      frame.gt_confidence = "gt_confidence/" + c.id + ctx.depth_ext;
      WriteDepth(out / frame.gt, gt.depth, ctx.encoding);
      WriteDepth(out / frame.gt_confidence, gt.confidence, ctx.encoding);
      frame.stats.num_gt = gt.num_written;
      ++w.counters.with_gt;
      w.counters.gt_points_projected += gt.num_input;
    } else {
      frame.stats.num_gt = 0;
    }
  }
}

// The 3D points that sparse depth projects.
struct SparseInputs {
  std::string sparse_source = "none";
  // image name (<id>.png) -> world points of its track; and all points.
  std::map<std::string, std::vector<Eigen::Vector3d>> tracks;
  std::vector<Eigen::Vector3d> all_points;
  std::optional<ModelReference> reference;
  int64_t model_points = 0;
  int64_t dynamic_points_dropped = 0;
  int64_t weak_points_dropped = 0;
  std::string model_kind;
};

// Adds the points of `image` observed on `mask` to `dynamic`.
void CollectDynamicPoints(const ColmapImage& image, const InstanceMask& mask,
                          std::set<int64_t>* dynamic) {
  for (const ColmapPoint2D& p : image.points2d) {
    const int x = static_cast<int>(p.xy.x()), y = static_cast<int>(p.xy.y());
    if (p.point3d_id >= 0 && x >= 0 && y >= 0 && x < mask.width && y < mask.height &&
        mask.at(x, y) > 0) {
      dynamic->insert(p.point3d_id);
    }
  }
}

// Adds the points with short tracks or small triangulation angles to `dropped`; returns their
// number (points already in `dropped` are not counted).
int64_t DropWeakPoints(const ColmapModel& model, const KaptureIngestOptions& options,
                       std::set<int64_t>* dropped) {
  int64_t weak = 0;
  for (const auto& [id, point] : model.points3d) {
    if (dropped->count(id) != 0) continue;
    if (static_cast<int>(point.track.size()) < options.min_track_length ||
        MaxTriangulationAngleDeg(model, point) < options.min_triangulation_angle_deg) {
      dropped->insert(id);
      ++weak;
    }
  }
  return weak;
}

// Tracks and all points of `model` without the `dropped` points.
void TracksFromModel(const ColmapModel& model, const std::set<int64_t>& dropped,
                     SparseInputs* inputs) {
  for (const auto& [id, image] : model.images) {
    std::vector<Eigen::Vector3d>& track = inputs->tracks[image.name];
    for (const ColmapPoint2D& p : image.points2d) {
      if (p.point3d_id >= 0 && dropped.count(p.point3d_id) == 0) {
        track.push_back(model.points3d.at(p.point3d_id).xyz);
      }
    }
  }
  for (const auto& [id, point] : model.points3d) {
    if (dropped.count(id) == 0) inputs->all_points.push_back(point.xyz);
  }
}

// Runs COLMAP on the written rgb images (`frames`: the written frames in candidate order).
fs::path BuildModelWithColmap(const IngestContext& ctx,
                              const std::vector<const FrameRecord*>& frames,
                              KaptureIngestSummary* summary, Provenance* provenance) {
  const KaptureIngestOptions& options = ctx.options;
  std::vector<ColmapInputImage> images;
  for (const FrameRecord* frame : frames) {
    if (options.map_images == "train" && frame->partition != Partition::kTrain) continue;
    images.push_back(
        {frame->id + ".png", ctx.camera_index.at(frame->sensor_id), *frame->cam_from_world});
  }
  ColmapRunnerOptions colmap = options.colmap;
  if (!options.matcher.empty()) {
    colmap.matcher = options.matcher;
  } else {
    colmap.matcher = ctx.timed ? "sequential" : (images.size() <= 60 ? "exhaustive" : "spatial");
  }
  if (colmap.matcher == "spatial") {
    colmap.spatial_ignore_z =
        options.world_up && std::abs(std::abs(options.world_up->z()) - 1.0) < 1e-9;
  }
  colmap.num_threads = options.num_threads;
  ColmapRunResult result = BuildMetricModel(options.out / "rgb", ctx.colmap_cameras, images,
                                            options.out / "colmap", colmap);
  summary->colmap_seconds = result.seconds;
  for (const std::string& line : result.command_lines) provenance->commands.push_back(line);
  provenance->versions["colmap"] = result.info.version;
  provenance->notes.push_back("colmap: " + result.info.banner);
  for (const std::string& note : result.notes) summary->notes.push_back(note);
  summary->notes.push_back(StrCat("COLMAP (", colmap.matcher, " matching, ", images.size(),
                                  " images): ", result.num_points, " points in ", result.seconds,
                                  " s"));
  return result.model_dir;
}

// Fills the model reference and counters of `inputs` for the COLMAP model at `model_dir`.
void SetModelReference(const IngestContext& ctx, const fs::path& model_dir,
                       const ColmapModel& model, const std::set<int64_t>& dropped, int64_t weak,
                       SparseInputs* inputs, Provenance* provenance) {
  inputs->weak_points_dropped = weak;
  inputs->model_points = static_cast<int64_t>(model.points3d.size());
  inputs->dynamic_points_dropped = static_cast<int64_t>(dropped.size()) - weak;
  ModelReference reference;
  reference.path = RelativeOrAbsolute(model_dir, ctx.options.out);
  reference.sha256 = ColmapModelHash(model_dir);
  reference.kind = "sfm";
  inputs->reference = reference;
  provenance->AddInputHash("colmap_model", reference.path, reference.sha256);
  inputs->sparse_source = "sfm";
  inputs->model_kind = "sfm (COLMAP sparse, no dense MVS)";
}

// Tracks of the capture's own points3d/observations for the images `name_of_path` (record path
// -> image name).
void TracksFromKapture(const IngestContext& ctx,
                       const std::map<std::string, std::string>& name_of_path,
                       SparseInputs* inputs) {
  Check(!ctx.capture.points3d.empty(), ctx.options.input.string(),
        ": --sparse kapture needs reconstruction/points3d.txt");
  for (const KaptureObservation& observation : ctx.capture.observations) {
    for (const auto& [image_path, feature] : observation.features) {
      const auto it = name_of_path.find(image_path);
      if (it != name_of_path.end())
        inputs->tracks[it->second].push_back(ctx.capture.points3d[observation.point3d_id]);
    }
  }
  inputs->all_points = ctx.capture.points3d;
  inputs->sparse_source = "kapture_points3d";
  inputs->model_kind = "kapture points3d";
}

// Stage 3 of one written frame: sparse depth.
void WriteSparseDepth(const IngestContext& ctx, const SparseInputs& inputs, FrameWork& w) {
  FrameRecord& frame = w.frame;
  ProjectionOptions projection;
  projection.drop_on_person = true;
  const std::vector<Eigen::Vector3d>* points = &inputs.all_points;
  static const std::vector<Eigen::Vector3d> kEmpty;
  if (ctx.options.sparse_points == "track") {
    const auto it = inputs.tracks.find(frame.id + ".png");
    points = it == inputs.tracks.end() ? &kEmpty : &it->second;
  } else {
    projection.splat_radius_px = ctx.options.sparse_splat_radius_px;
  }
  ProjectionStats stats;
  const DepthMap sparse = ProjectPointsToDepth(*points, *frame.cam_from_world, frame.camera,
                                               w.has_mask ? &w.mask : nullptr, projection, &stats);
  frame.sparse = "sparse/" + frame.id + ctx.depth_ext;
  WriteDepth(ctx.options.out / frame.sparse, sparse, ctx.encoding);
  frame.stats.num_sparse = stats.num_written;
  frame.extra["sparse_stats"] = {
      {"input", stats.num_input},
      {"on_person", stats.num_on_person},
      {"occluded", stats.num_occluded},
      {"out_of_view", stats.num_out_of_view},
      {"density", static_cast<double>(stats.num_written) /
                      static_cast<double>(frame.camera.width * frame.camera.height)}};
  if (stats.num_written > 0) ++w.counters.with_sparse;
  if (stats.num_written > 100) ++w.counters.over_100_sparse;
  w.counters.sparse_points += stats.num_written;
}

// Split-level facts gathered from the frames.
struct SplitFacts {
  bool any_binary = false;
  bool any_instance = false;
  std::string sparse_source = "none";
  std::optional<ModelReference> reference;
};

// Writes provenance.json, frames.jsonl and split.json (last) from the written frames in candidate
// order.
void WriteIngestSplit(const IngestContext& ctx, const std::vector<FrameRecord>& frames,
                      const SplitFacts& facts, const KaptureIngestSummary& summary,
                      Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  SplitInfo info;
  if (facts.reference) info.model = *facts.reference;
  info.dataset = options.dataset.empty()
                     ? fs::absolute(options.input).lexically_normal().filename().string()
                     : options.dataset;
  if (info.dataset.empty() || info.dataset == "kapture") {
    info.dataset = fs::absolute(options.input).lexically_normal().parent_path().filename().string();
  }
  if (options.world_up) info.world_up = options.world_up->normalized();
  info.camera_model = "PINHOLE";
  info.sparse_source = facts.sparse_source;
  info.sparse_scale = options.scale;
  info.pose_source = "known";
  const bool any_mask = facts.any_binary || facts.any_instance;
  info.mask_kind = !any_mask ? "none" : (facts.any_instance ? "instance" : "binary_components");
  info.mask_source = any_mask ? ctx.mask_source : "none";
  info.gt_valid_range_m = {ctx.gt_options.projection.min_depth_m,
                           ctx.gt_options.projection.max_depth_m};
  if (facts.sparse_source != "none") info.encodings["sparse"] = ctx.encoding;
  if (summary.frames_with_gt > 0) {
    info.encodings["gt"] = ctx.encoding;
    info.encodings["gt_confidence"] = ctx.encoding;
  }
  if (ctx.timed) {
    // 1.5 x the median time between consecutive records of a sensor.
    std::vector<int64_t> gaps;
    std::map<std::string, int64_t> last;
    for (const FrameRecord& frame : frames) {
      const auto it = last.find(frame.sensor_id);
      if (it != last.end()) gaps.push_back(*frame.timestamp_ns - it->second);
      last[frame.sensor_id] = *frame.timestamp_ns;
    }
    if (!gaps.empty()) {
      std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
      info.max_neighbor_dt_ns = gaps[gaps.size() / 2] * 3 / 2;
    }
  }
  info.extra["timestamp_unit"] = TimestampUnitName(ctx.unit);
  info.extra["gt_source"] = ctx.gt_source;
  if (ctx.gt_options.kind == GroundTruthKind::kLidar)
    info.extra["lidar_window_s"] = ctx.gt_options.window_s;
  info.extra["sparse_points"] = options.sparse_points;
  info.extra["source_capture"] = fs::absolute(options.input).lexically_normal().string();
  json counts = {{"records", summary.records},
                 {"frames_written", summary.frames_written},
                 {"skipped_no_pose", summary.skipped_no_pose},
                 {"skipped_missing_image", summary.skipped_missing_image},
                 {"skipped_unreadable_image", summary.skipped_unreadable_image},
                 {"masks_missing", summary.masks_missing},
                 {"masks_bad", summary.masks_bad},
                 {"gt_records_missing_or_empty", summary.gt.records_missing_or_empty},
                 {"gt_records_unreadable", summary.gt.records_unreadable},
                 {"frames_with_gt", summary.frames_with_gt},
                 {"frames_with_sparse", summary.frames_with_sparse},
                 {"frames_over_100_sparse", summary.frames_over_100_sparse},
                 {"model_points", summary.model_points},
                 {"dynamic_points_dropped", summary.dynamic_points_dropped},
                 {"weak_points_dropped", summary.weak_points_dropped}};
  info.extra["ingest_summary"] = counts;
  for (const std::string& note : summary.notes) provenance.notes.push_back(note);
  provenance.AddInputFile("sensors.txt", options.input / "sensors" / "sensors.txt");
  if (fs::exists(options.input / "sensors" / "trajectories.txt")) {
    provenance.AddInputFile("trajectories.txt", options.input / "sensors" / "trajectories.txt");
  }
  if (fs::exists(options.input / "sensors" / "records_camera.txt")) {
    provenance.AddInputFile("records_camera.txt", options.input / "sensors" / "records_camera.txt");
  }
  info.provenance = json::parse(provenance.ToJson());
  provenance.WriteToDirectory(options.out);
  WriteSplit(options.out, info, frames);
}

void CheckSomeFrameWritten(const IngestContext& ctx, const KaptureIngestSummary& summary) {
  Check(summary.frames_written > 0, ctx.options.input.string(), ": no frame could be ingested (",
        summary.skipped_no_pose, " without pose, ", summary.skipped_missing_image,
        " with missing images, ", summary.skipped_unreadable_image, " unreadable)");
}

void CountStatus(FrameStatus status, KaptureIngestSummary* summary) {
  switch (status) {
    case FrameStatus::kWritten:
      ++summary->frames_written;
      break;
    case FrameStatus::kNoPose:
      ++summary->skipped_no_pose;
      break;
    case FrameStatus::kMissingImage:
      ++summary->skipped_missing_image;
      break;
    case FrameStatus::kUnreadableImage:
      ++summary->skipped_unreadable_image;
      break;
    case FrameStatus::kPending:
      break;
  }
}

void AddNotes(const std::vector<std::string>& notes, KaptureIngestSummary* summary) {
  for (const std::string& note : notes) {
    if (summary->notes.size() < 20) summary->notes.push_back(note);
  }
}

// Copies the model's kind and point counts of `inputs` into `summary`.
void CopyModelCounts(const SparseInputs& inputs, KaptureIngestSummary* summary) {
  summary->model_points = inputs.model_points;
  summary->dynamic_points_dropped = inputs.dynamic_points_dropped;
  summary->weak_points_dropped = inputs.weak_points_dropped;
  summary->model_kind = inputs.model_kind;
}

// Stage 1 (IngestFrame) of every candidate in time order on the worker threads; the result
// is indexed like ctx.candidates.
std::vector<FrameWork> IngestAllFrames(IngestContext& ctx, bool rgb_only, const char* label) {
  std::vector<FrameWork> work(ctx.candidates.size());
  RunParallel(
      ctx.candidates.size(), ctx.options.num_threads,
      [&](size_t k) {
        FrameWork& w = work[ctx.order[k]];
        w.candidate = ctx.candidates[ctx.order[k]];
        IngestFrame(ctx, w, rgb_only);
      },
      label);
  return work;
}

// --stage all: everything in one process (images, masks, ground truth; the model; sparse depth).
KaptureIngestSummary IngestAll(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  KaptureIngestSummary summary;
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());
  CreateFrameFolders(options.out);

  // Stage 1: images, masks, ground truth.
  const auto frames_start = std::chrono::steady_clock::now();
  std::vector<FrameWork> work = IngestAllFrames(ctx, false, "ingest frames");
  summary.frames_seconds = SecondsSince(frames_start);
  summary.gt = ctx.ground_truth->stats();

  std::vector<FrameWork*> written;
  SplitFacts facts;
  for (FrameWork& w : work) {
    CountStatus(w.status, &summary);
    AddNotes(w.notes, &summary);
    if (w.status != FrameStatus::kWritten) continue;
    written.push_back(&w);
    AddCounters(w.counters, &summary);
    if (w.has_mask) (w.mask_binary ? facts.any_binary : facts.any_instance) = true;
  }
  CheckSomeFrameWritten(ctx, summary);

  // Stage 2: the 3D model.
  SparseInputs inputs;
  if (options.sparse == "colmap") {
    fs::path model_dir = options.colmap_model;
    if (model_dir.empty()) {
      std::vector<const FrameRecord*> frames;
      for (const FrameWork* w : written) frames.push_back(&w->frame);
      model_dir = BuildModelWithColmap(ctx, frames, &summary, &provenance);
    } else {
      summary.notes.push_back("reused COLMAP model " + model_dir.string());
    }
    const ColmapModel model = ReadColmapModel(model_dir);
    // Points observed on a person anywhere are dynamic.
    std::set<int64_t> dropped;
    if (options.drop_dynamic_points) {
      std::map<std::string, const FrameWork*> by_name;
      for (const FrameWork* w : written) by_name[w->frame.id + ".png"] = w;
      for (const auto& [id, image] : model.images) {
        const auto it = by_name.find(image.name);
        if (it == by_name.end() || !it->second->has_mask) continue;
        CollectDynamicPoints(image, it->second->mask, &dropped);
      }
    }
    const int64_t weak = DropWeakPoints(model, options, &dropped);
    SetModelReference(ctx, model_dir, model, dropped, weak, &inputs, &provenance);
    TracksFromModel(model, dropped, &inputs);
  } else if (options.sparse == "kapture") {
    std::map<std::string, std::string> name_of_path;
    for (const FrameWork* w : written)
      name_of_path[w->candidate.record->path] = w->frame.id + ".png";
    TracksFromKapture(ctx, name_of_path, &inputs);
  }
  CopyModelCounts(inputs, &summary);
  facts.sparse_source = inputs.sparse_source;
  facts.reference = inputs.reference;

  // Stage 3: sparse depth.
  if (options.sparse != "none") {
    const auto sparse_start = std::chrono::steady_clock::now();
    RunParallel(
        written.size(), options.num_threads,
        [&](size_t i) { WriteSparseDepth(ctx, inputs, *written[i]); }, "sparse depth");
    for (const FrameWork* w : written) {
      summary.frames_with_sparse += w->counters.with_sparse;
      summary.frames_over_100_sparse += w->counters.over_100_sparse;
      summary.sparse_points_total += w->counters.sparse_points;
    }
    summary.sparse_seconds = SecondsSince(sparse_start);
  }

  std::vector<FrameRecord> frames;
  frames.reserve(written.size());
  for (const FrameWork* w : written) frames.push_back(w->frame);
  WriteIngestSplit(ctx, frames, facts, summary, provenance);
  return summary;
}

// ---------------------------------------------------------------------------------------------
// Sharded stages.

fs::path ShardsDir(const fs::path& out) { return out / "shards"; }
fs::path PlanPath(const fs::path& out) { return ShardsDir(out) / "plan.json"; }
fs::path StaticModelDir(const fs::path& out) { return ShardsDir(out) / "static_model"; }
fs::path MarkerPath(const fs::path& out, const std::string& id) {
  return ShardsDir(out) / "frames" / (id + ".json");
}
fs::path ShardRecordPath(const fs::path& out, int64_t index, int64_t count) {
  return ShardsDir(out) / StrCat("shard_", index, "_of_", count, ".json");
}

json ReadJsonFile(const fs::path& path) {
  try {
    return json::parse(ReadFileToString(path));
  } catch (const json::exception& error) {
    Fail(path.string(), ": invalid JSON: ", error.what());
  }
}

std::string CandidateIdsHash(const IngestContext& ctx) {
  Sha256 hash;
  for (const Candidate& c : ctx.candidates) {
    hash.Update(c.id.data(), c.id.size());
    hash.Update("\n", 1);
    hash.Update(c.record->path.data(), c.record->path.size());
    hash.Update("\n", 1);
  }
  return hash.HexDigest();
}

// Reads shards/plan.json and checks that it was made with the same options and capture.
json ReadPlan(const IngestContext& ctx) {
  const fs::path path = PlanPath(ctx.options.out);
  Check(fs::exists(path), path.string(), " is missing: run --stage model first (with the same ",
        "options) before --stage ", ctx.options.stage);
  const json plan = ReadJsonFile(path);
  try {
    Check(plan.at("format").get<std::string>() == "dnd-kapture-plan-1", path.string(),
          ": unknown format '", plan.at("format").get<std::string>(), "'");
    const json expected = OptionsFingerprint(ctx.options);
    const json& recorded = plan.at("options");
    std::vector<std::string> differing;
    for (const auto& [key, value] : expected.items()) {
      if (!recorded.contains(key) || recorded.at(key) != value) {
        differing.push_back(StrCat(
            key, " (model stage: ", recorded.contains(key) ? recorded.at(key).dump() : "absent",
            ", now: ", value.dump(), ")"));
      }
    }
    Check(differing.empty(), path.string(), ": --stage ", ctx.options.stage,
          " must use the options of --stage model; these differ: ", Join(differing, "; "));
    Check(plan.at("num_candidates").get<int64_t>() == static_cast<int64_t>(ctx.candidates.size()) &&
              plan.at("candidate_ids_sha256").get<std::string>() == CandidateIdsHash(ctx),
          path.string(), ": the capture's camera records changed since --stage model (",
          plan.at("num_candidates").get<int64_t>(), " candidates then, ", ctx.candidates.size(),
          " now); rerun --stage model");
  } catch (const json::exception& error) {
    Fail(path.string(), ": malformed plan: ", error.what());
  }
  return plan;
}

// --stage model: selection, rgb images for COLMAP, the model and its static points, the plan.
KaptureIngestSummary IngestModelStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  KaptureIngestSummary summary;
  summary.stage = "model";
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());
  CreateDirectories(ShardsDir(options.out));
  json plan;
  plan["format"] = "dnd-kapture-plan-1";
  plan["options"] = OptionsFingerprint(options);
  plan["num_candidates"] = ctx.candidates.size();
  plan["candidate_ids_sha256"] = CandidateIdsHash(ctx);
  SparseInputs inputs;
  if (options.sparse == "colmap") {
    fs::path model_dir = options.colmap_model;
    if (model_dir.empty()) {
      // COLMAP needs the undistorted images: write rgb/<id>.png of every frame (the frames
      // stage writes the same bytes again).
      CreateFrameFolders(options.out);
      const auto start = std::chrono::steady_clock::now();
      std::vector<FrameWork> work = IngestAllFrames(ctx, true, "images for COLMAP");
      summary.frames_seconds = SecondsSince(start);
      std::vector<const FrameRecord*> frames;
      for (const FrameWork& w : work) {
        CountStatus(w.status, &summary);
        if (w.status == FrameStatus::kWritten) frames.push_back(&w.frame);
      }
      CheckSomeFrameWritten(ctx, summary);
      model_dir = BuildModelWithColmap(ctx, frames, &summary, &provenance);
    } else {
      summary.notes.push_back("reused COLMAP model " + model_dir.string());
    }
    const ColmapModel model = ReadColmapModel(model_dir);
    std::set<int64_t> dropped;
    if (options.drop_dynamic_points) {
      // The masks of the model's images, read one at a time (a 60k-image capture does not fit
      // in memory at once).
      std::map<std::string, const Candidate*> by_name;
      for (const Candidate& c : ctx.candidates) by_name[c.id + ".png"] = &c;
      std::vector<const ColmapImage*> images;
      for (const auto& [id, image] : model.images) {
        if (by_name.count(image.name) != 0) images.push_back(&image);
      }
      std::mutex mutex;
      RunParallel(
          images.size(), options.num_threads,
          [&](size_t i) {
            const Candidate& c = *by_name.at(images[i]->name);
            const Camera& raw = ctx.raw_cameras.at(c.sensor_id);
            InstanceMask mask;
            bool binary = false, missing = false;
            try {
              if (!ReadUndistortedMask(ctx, c, raw.width, raw.height, &mask, &binary, &missing))
                return;
            } catch (const Error&) {
              return;  // a bad mask counts as none, as in the frames stage
            }
            std::set<int64_t> dynamic;
            CollectDynamicPoints(*images[i], mask, &dynamic);
            std::lock_guard<std::mutex> lock(mutex);
            dropped.insert(dynamic.begin(), dynamic.end());
          },
          "masks of model images");
    }
    const int64_t weak = DropWeakPoints(model, options, &dropped);
    SetModelReference(ctx, model_dir, model, dropped, weak, &inputs, &provenance);
    // The static model: the model without the dropped points (sparse depth's input).
    ColmapModel static_model = model;
    for (int64_t id : dropped) static_model.points3d.erase(id);
    for (auto& [id, image] : static_model.images) {
      for (ColmapPoint2D& p : image.points2d) {
        if (p.point3d_id >= 0 && dropped.count(p.point3d_id) != 0) p.point3d_id = -1;
      }
    }
    WriteColmapModelBinary(static_model, StaticModelDir(options.out));
    plan["model"] = {{"path", inputs.reference->path},
                     {"sha256", inputs.reference->sha256},
                     {"kind", inputs.reference->kind}};
    plan["static_model_sha256"] = ColmapModelHash(StaticModelDir(options.out));
  } else {
    if (options.sparse == "kapture") {
      Check(!ctx.capture.points3d.empty(), options.input.string(),
            ": --sparse kapture needs reconstruction/points3d.txt");
      inputs.sparse_source = "kapture_points3d";
      inputs.model_kind = "kapture points3d";
    }
    plan["model"] = nullptr;
  }
  CopyModelCounts(inputs, &summary);
  plan["sparse_source"] = inputs.sparse_source;
  plan["model_kind"] = inputs.model_kind;
  plan["model_points"] = inputs.model_points;
  plan["dynamic_points_dropped"] = inputs.dynamic_points_dropped;
  plan["weak_points_dropped"] = inputs.weak_points_dropped;
  plan["colmap_seconds"] = summary.colmap_seconds;
  plan["notes"] = summary.notes;
  plan["plan_id"] =
      Sha256Hex(plan["options"].dump() + "\n" + plan["candidate_ids_sha256"].get<std::string>() +
                "\n" + plan["model"].dump() + "\n" + plan.value("static_model_sha256", ""));
  provenance.notes.push_back("kapture ingest --stage model");
  plan["provenance"] = json::parse(provenance.ToJson());
  WriteFileAtomic(PlanPath(options.out), plan.dump(1) + "\n");
  summary.notes.push_back(StrCat("plan written: ", PlanPath(options.out).string(), " (",
                                 ctx.candidates.size(), " candidate frames)"));
  return summary;
}

// The JSON entry of a finished frame (see the header).
json EntryOfFrame(const IngestContext& ctx, const FrameWork& w, int64_t position) {
  json entry;
  entry["position"] = position;
  entry["candidate"] = ctx.order[position];
  entry["status"] = FrameStatusName(w.status);
  entry["notes"] = w.notes;
  if (w.status != FrameStatus::kWritten) return entry;
  entry["frame"] = FrameRecordToJson(w.frame);
  json files = json::object();
  for (const std::string* path :
       {&w.frame.rgb, &w.frame.mask, &w.frame.gt, &w.frame.gt_confidence, &w.frame.sparse}) {
    if (path->empty()) continue;
    const int64_t size = FileSizeOrMinusOne(ctx.options.out / *path);
    Check(size > 0, (ctx.options.out / *path).string(), ": just written but missing or empty");
    files[*path] = size;
  }
  entry["files"] = files;
  entry["has_mask"] = w.has_mask;
  entry["mask_binary"] = w.mask_binary;
  entry["counters"] = CountersToJson(w.counters);
  json records = json::array();
  for (size_t index : w.gt_records) {
    const std::optional<GroundTruthRecordOutcome> outcome = ctx.ground_truth->Outcome(index);
    if (!outcome) continue;
    records.push_back(
        {index, static_cast<int>(outcome->status), outcome->points, outcome->points_without_pose});
  }
  entry["gt_records"] = records;
  return entry;
}

// Returns the entry of a finished frame from its done marker, or nullopt when the frame must be
// (re)done: no marker, another plan, unreadable marker, or a file missing or of another size.
std::optional<json> FinishedEntry(const IngestContext& ctx, const std::string& plan_id,
                                  const Candidate& c, int64_t position) {
  const fs::path path = MarkerPath(ctx.options.out, c.id);
  if (FileSizeOrMinusOne(path) <= 0) return std::nullopt;
  try {
    const json marker = json::parse(ReadFileToString(path));
    if (marker.at("plan_id").get<std::string>() != plan_id) return std::nullopt;
    const json& entry = marker.at("entry");
    if (entry.at("position").get<int64_t>() != position ||
        entry.at("candidate").get<size_t>() != ctx.order[position] ||
        entry.at("status").get<std::string>() != "written") {
      return std::nullopt;
    }
    for (const auto& [file, size] : entry.at("files").items()) {
      if (FileSizeOrMinusOne(ctx.options.out / file) != size.get<int64_t>()) return std::nullopt;
    }
    return entry;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Adds the ground-truth record outcomes of `entry` to `records` (index -> outcome).
void CollectRecordOutcomes(const json& entry,
                           std::map<int64_t, GroundTruthRecordOutcome>* records) {
  if (!entry.contains("gt_records")) return;
  for (const json& row : entry.at("gt_records")) {
    GroundTruthRecordOutcome outcome;
    outcome.status = static_cast<GroundTruthRecordOutcome::Status>(row.at(1).get<int>());
    outcome.points = row.at(2).get<int64_t>();
    outcome.points_without_pose = row.at(3).get<int64_t>();
    (*records)[row.at(0).get<int64_t>()] = outcome;
  }
}

GroundTruthSourceStats StatsOfRecords(const std::map<int64_t, GroundTruthRecordOutcome>& records) {
  GroundTruthSourceStats stats;
  for (const auto& [index, outcome] : records) {
    switch (outcome.status) {
      case GroundTruthRecordOutcome::Status::kLoaded:
        ++stats.records_loaded;
        stats.points_loaded += outcome.points;
        stats.points_without_pose += outcome.points_without_pose;
        break;
      case GroundTruthRecordOutcome::Status::kMissingOrEmpty:
        ++stats.records_missing_or_empty;
        break;
      case GroundTruthRecordOutcome::Status::kUnreadable:
        ++stats.records_unreadable;
        break;
    }
  }
  return stats;
}

// Adds a finished entry to a summary (status, counters, notes).
void AddEntryToSummary(const json& entry, const std::string& where, KaptureIngestSummary* summary) {
  const FrameStatus status = FrameStatusFromName(entry.at("status").get<std::string>(), where);
  CountStatus(status, summary);
  AddNotes(entry.at("notes").get<std::vector<std::string>>(), summary);
  if (status == FrameStatus::kWritten) AddCounters(CountersFromJson(entry.at("counters")), summary);
}

// --stage frames --shard I/N.
KaptureIngestSummary IngestFramesStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  const json plan = ReadPlan(ctx);
  const std::string plan_id = plan.at("plan_id").get<std::string>();
  const auto [shard, num_shards] = ParseShardSpec(options.shard);
  const auto [begin, end] =
      ShardRange(static_cast<int64_t>(ctx.candidates.size()), shard, num_shards);
  KaptureIngestSummary summary;
  summary.stage = StrCat("frames ", shard, "/", num_shards);
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = end - begin;
  CreateFrameFolders(options.out);
  CreateDirectories(ShardsDir(options.out) / "frames");

  // Sparse inputs for this shard's frames.
  SparseInputs inputs;
  if (options.sparse == "colmap") {
    const fs::path dir = StaticModelDir(options.out);
    Check(ColmapModelHash(dir) == plan.at("static_model_sha256").get<std::string>(), dir.string(),
          ": the static model changed since --stage model; rerun --stage model");
    TracksFromModel(ReadColmapModel(dir), {}, &inputs);
  } else if (options.sparse == "kapture") {
    std::map<std::string, std::string> name_of_path;
    for (int64_t k = begin; k < end; ++k) {
      const Candidate& c = ctx.candidates[ctx.order[k]];
      name_of_path[c.record->path] = c.id + ".png";
    }
    TracksFromKapture(ctx, name_of_path, &inputs);
  }

  std::vector<json> entries(static_cast<size_t>(end - begin));
  std::atomic<int64_t> reused{0};
  const auto start = std::chrono::steady_clock::now();
  RunParallel(
      entries.size(), options.num_threads,
      [&](size_t i) {
        const int64_t position = begin + static_cast<int64_t>(i);
        const Candidate& c = ctx.candidates[ctx.order[position]];
        std::optional<json> finished = FinishedEntry(ctx, plan_id, c, position);
        if (finished) {
          entries[i] = std::move(*finished);
          ++reused;
          return;
        }
        FrameWork w;
        w.candidate = c;
        IngestFrame(ctx, w, false);
        if (w.status == FrameStatus::kWritten && options.sparse != "none") {
          WriteSparseDepth(ctx, inputs, w);
        }
        entries[i] = EntryOfFrame(ctx, w, position);
        if (w.status == FrameStatus::kWritten) {
          // The done marker, after every file of the frame.
          WriteFileAtomic(MarkerPath(options.out, c.id),
                          json{{"plan_id", plan_id}, {"entry", entries[i]}}.dump() + "\n");
        }
      },
      StrCat("ingest frames (shard ", shard, "/", num_shards, ")"));
  summary.frames_seconds = SecondsSince(start);
  summary.frames_reused = reused.load();
  const GroundTruthSourceStats run_stats = ctx.ground_truth->stats();

  std::map<int64_t, GroundTruthRecordOutcome> records;
  for (const json& entry : entries) {
    AddEntryToSummary(entry, "shard", &summary);
    CollectRecordOutcomes(entry, &records);
  }
  summary.gt = StatsOfRecords(records);
  summary.gt.load_seconds = run_stats.load_seconds;
  summary.gt.project_seconds = run_stats.project_seconds;
  summary.model_kind = plan.at("model_kind").get<std::string>();
  summary.model_points = plan.at("model_points").get<int64_t>();

  json record;
  record["format"] = "dnd-kapture-shard-1";
  record["plan_id"] = plan_id;
  record["shard"] = shard;
  record["num_shards"] = num_shards;
  record["begin"] = begin;
  record["end"] = end;
  record["frames_reused"] = summary.frames_reused;
  record["frames_seconds"] = summary.frames_seconds;
  record["gt_load_seconds"] = run_stats.load_seconds;
  record["gt_project_seconds"] = run_stats.project_seconds;
  record["entries"] = entries;
  provenance.notes.push_back(StrCat("kapture ingest --stage frames --shard ", shard, "/",
                                    num_shards, ": positions [", begin, ", ", end, ")"));
  record["provenance"] = json::parse(provenance.ToJson());
  WriteFileAtomic(ShardRecordPath(options.out, shard, num_shards), record.dump() + "\n");
  return summary;
}

// --stage merge: shard records -> split.json.
KaptureIngestSummary IngestMergeStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  const json plan = ReadPlan(ctx);
  const std::string plan_id = plan.at("plan_id").get<std::string>();
  KaptureIngestSummary summary;
  summary.stage = "merge";
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());

  // The shard count: from the shard records of this plan.
  std::set<int64_t> counts;
  const std::regex name_pattern("shard_([0-9]+)_of_([0-9]+)\\.json");
  std::map<int64_t, std::set<int64_t>> present;  // N -> shard indices
  if (fs::exists(ShardsDir(options.out))) {
    for (const fs::directory_entry& file : fs::directory_iterator(ShardsDir(options.out))) {
      std::smatch match;
      const std::string name = file.path().filename().string();
      if (!std::regex_match(name, match, name_pattern)) continue;
      const json head = ReadJsonFile(file.path());
      if (head.value("plan_id", "") != plan_id) continue;  // stale: another plan
      present[std::stoll(match[2].str())].insert(std::stoll(match[1].str()));
    }
  }
  Check(!present.empty(), ShardsDir(options.out).string(),
        ": no shard record of this plan (shard_I_of_N.json); run --stage frames --shard I/N first");
  if (present.size() > 1) {
    std::vector<std::string> ns;
    for (const auto& [n, shards] : present) ns.push_back(std::to_string(n));
    Fail(ShardsDir(options.out).string(), ": shard records of this plan with different N (",
         Join(ns, ", "), "); remove the records of the shard count you do not want");
  }
  const int64_t num_shards = present.begin()->first;
  std::vector<std::string> missing;
  for (int64_t i = 0; i < num_shards; ++i) {
    if (present.begin()->second.count(i) == 0)
      missing.push_back(ShardRecordPath(options.out, i, num_shards).string());
  }
  Check(missing.empty(), "--stage merge: ", missing.size(), " of ", num_shards,
        " shards have no record: ", Join(missing, ", "), " (run --stage frames --shard I/",
        num_shards, " for them)");

  std::vector<std::pair<int64_t, json>> written;  // candidate index -> entry
  std::vector<std::pair<int64_t, std::vector<std::string>>> notes;
  std::map<int64_t, GroundTruthRecordOutcome> records;
  SplitFacts facts;
  double frames_seconds = 0;
  for (int64_t i = 0; i < num_shards; ++i) {
    const fs::path path = ShardRecordPath(options.out, i, num_shards);
    json record = ReadJsonFile(path);
    try {
      const auto [begin, end] =
          ShardRange(static_cast<int64_t>(ctx.candidates.size()), i, num_shards);
      Check(record.at("format").get<std::string>() == "dnd-kapture-shard-1" &&
                record.at("begin").get<int64_t>() == begin &&
                record.at("end").get<int64_t>() == end &&
                static_cast<int64_t>(record.at("entries").size()) == end - begin,
            path.string(), ": not the record of shard ", i, "/", num_shards, " of this plan");
      frames_seconds += record.at("frames_seconds").get<double>();
      summary.gt.load_seconds += record.at("gt_load_seconds").get<double>();
      summary.gt.project_seconds += record.at("gt_project_seconds").get<double>();
      for (json& entry : record.at("entries")) {
        const int64_t candidate = entry.at("candidate").get<int64_t>();
        AddEntryToSummary(entry, path.string(), &summary);
        CollectRecordOutcomes(entry, &records);
        notes.emplace_back(candidate, entry.at("notes").get<std::vector<std::string>>());
        if (entry.at("status").get<std::string>() != "written") continue;
        for (const auto& [file, size] : entry.at("files").items()) {
          Check(FileSizeOrMinusOne(options.out / file) == size.get<int64_t>(), path.string(),
                ": file ", (options.out / file).string(), " of frame ",
                entry.at("frame").at("id").get<std::string>(),
                " is missing or changed; rerun --stage frames --shard ", i, "/", num_shards);
        }
        if (entry.at("has_mask").get<bool>())
          (entry.at("mask_binary").get<bool>() ? facts.any_binary : facts.any_instance) = true;
        written.emplace_back(candidate, std::move(entry));
      }
    } catch (const json::exception& error) {
      Fail(path.string(), ": malformed shard record: ", error.what());
    }
  }
  // Notes in candidate order, as --stage all gives them.
  summary.notes = ctx.notes;
  std::sort(notes.begin(), notes.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [candidate, list] : notes) AddNotes(list, &summary);
  for (const json& note : plan.at("notes")) {
    const std::string text = note.get<std::string>();
    if (std::find(summary.notes.begin(), summary.notes.end(), text) == summary.notes.end())
      summary.notes.push_back(text);
  }
  const double load_seconds = summary.gt.load_seconds, project_seconds = summary.gt.project_seconds;
  summary.gt = StatsOfRecords(records);
  summary.gt.load_seconds = load_seconds;
  summary.gt.project_seconds = project_seconds;
  summary.frames_seconds = frames_seconds;
  CheckSomeFrameWritten(ctx, summary);
  summary.model_points = plan.at("model_points").get<int64_t>();
  summary.dynamic_points_dropped = plan.at("dynamic_points_dropped").get<int64_t>();
  summary.weak_points_dropped = plan.at("weak_points_dropped").get<int64_t>();
  summary.model_kind = plan.at("model_kind").get<std::string>();
  summary.colmap_seconds = plan.at("colmap_seconds").get<double>();
  facts.sparse_source = plan.at("sparse_source").get<std::string>();
  if (!plan.at("model").is_null()) {
    ModelReference reference;
    reference.path = plan.at("model").at("path").get<std::string>();
    reference.sha256 = plan.at("model").at("sha256").get<std::string>();
    reference.kind = plan.at("model").at("kind").get<std::string>();
    facts.reference = reference;
    provenance.AddInputHash("colmap_model", reference.path, reference.sha256);
  }
  // The model stage's external commands and versions (COLMAP).
  const json& model_provenance = plan.at("provenance");
  const json commands = model_provenance.value("commands", json::array());
  const json versions = model_provenance.value("versions", json::object());
  for (const json& command : commands) provenance.commands.push_back(command.get<std::string>());
  for (const auto& [name, version] : versions.items()) {
    if (provenance.versions.count(name) == 0)
      provenance.versions[name] = version.get<std::string>();
  }
  provenance.notes.push_back(StrCat("kapture ingest --stage merge of ", num_shards,
                                    " shards (plan ", plan_id.substr(0, 12), ")"));

  std::sort(written.begin(), written.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<FrameRecord> frames;
  frames.reserve(written.size());
  for (const auto& [candidate, entry] : written) {
    const json& frame_json = entry.at("frame");
    frames.push_back(FrameRecordFromJson(frame_json, "shard entry"));
    // The pose exactly as the frames stage had it (PoseFromJson re-normalizes the quaternion,
    // which can change its last bits).
    if (frames.back().cam_from_world) {
      const json& pose = frame_json.at("cam_from_world");
      Rigid3d exact;
      exact.rotation = Eigen::Quaterniond(pose.at("qw").get<double>(), pose.at("qx").get<double>(),
                                          pose.at("qy").get<double>(), pose.at("qz").get<double>());
      exact.translation = Eigen::Vector3d(pose.at("tx").get<double>(), pose.at("ty").get<double>(),
                                          pose.at("tz").get<double>());
      frames.back().cam_from_world = exact;
    }
  }
  WriteIngestSplit(ctx, frames, facts, summary, provenance);
  return summary;
}

}  // namespace

KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options, Provenance provenance) {
  options.Check();
  IngestContext ctx(options);
  if (options.stage == "model") return IngestModelStage(ctx, std::move(provenance));
  if (options.stage == "frames") return IngestFramesStage(ctx, std::move(provenance));
  if (options.stage == "merge") return IngestMergeStage(ctx, std::move(provenance));
  return IngestAll(ctx, std::move(provenance));
}

}  // namespace dnd
