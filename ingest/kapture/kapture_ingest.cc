#include "ingest/kapture/kapture_ingest.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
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
  char timing[256];
  std::snprintf(timing, sizeof(timing),
                "seconds: frames %.2f (%.1f frames/s), ground-truth loading %.2f, colmap %.2f, "
                "sparse %.2f\n",
                frames_seconds, frames_seconds > 0 ? frames_written / frames_seconds : 0.0,
                gt.load_seconds, colmap_seconds, sparse_seconds);
  out += timing;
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

struct FrameWork {
  Candidate candidate;
  FrameStatus status = FrameStatus::kPending;
  FrameRecord frame;
  Camera raw_camera;
  InstanceMask mask;  // undistorted, kept for the sparse stage (empty when none)
  bool mask_binary = false;
  bool has_mask = false;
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

}  // namespace

KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options_in, Provenance provenance) {
  KaptureIngestOptions options = options_in;
  options.Check();
  KaptureIngestSummary summary;
  const KaptureCapture capture = ReadKapture(options.input);
  const TimestampUnit unit = options.timestamp_unit;
  const bool timed = unit != TimestampUnit::kSequence;
  const KapturePoses poses(capture, unit,
                           static_cast<int64_t>(std::llround(options.max_pose_gap_s * 1e9)));
  if (!options.world_up) options.world_up = ReadWorldUpFromScene(options.input);

  // Sensors.
  std::vector<std::string> sensors = options.sensors;
  if (sensors.empty()) {
    std::set<std::string> with_records;
    for (const KaptureRecord& record : capture.records_camera)
      with_records.insert(record.sensor_id);
    for (const std::string& id : with_records) {
      if (capture.Sensor(id).type == "camera") sensors.push_back(id);
    }
  }
  Check(!sensors.empty(), options.input.string(), ": no camera records (records_camera.txt)");
  std::map<std::string, Camera> raw_cameras, target_cameras;
  std::map<std::string, int> camera_index;
  std::vector<Camera> colmap_cameras;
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
  std::vector<Candidate> candidates;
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
  summary.records = static_cast<int64_t>(candidates.size());
  // Process in time order across sensors so that the cached LiDAR sweeps of a time window are
  // reused by every camera (the output order stays per sensor).
  std::vector<size_t> order(candidates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return candidates[a].record->timestamp < candidates[b].record->timestamp;
  });

  // Partition.
  std::set<std::string> test_names;
  if (!options.test_list.empty()) test_names = ReadListFile(options.test_list);
  auto partition_of = [&](const Candidate& c) {
    if (test_names.count(c.id) != 0 || test_names.count(c.record->path) != 0)
      return Partition::kTest;
    if (std::find(options.test_sequences.begin(), options.test_sequences.end(), c.sensor_id) !=
        options.test_sequences.end()) {
      return Partition::kTest;
    }
    if (options.test_time_range && c.record->timestamp >= options.test_time_range->first &&
        c.record->timestamp <= options.test_time_range->second) {
      return Partition::kTest;
    }
    return Partition::kTrain;
  };

  // Ground truth source.
  GroundTruthSourceOptions gt_options = options.gt;
  std::string gt_source = options.gt_source;
  if (gt_source == "auto") {
    gt_source = !capture.records_lidar.empty()   ? "lidar"
                : !capture.records_depth.empty() ? "depth"
                                                 : "none";
  }
  gt_options.kind = gt_source == "lidar"   ? GroundTruthKind::kLidar
                    : gt_source == "depth" ? GroundTruthKind::kDepth
                                           : GroundTruthKind::kNone;
  GroundTruthSource ground_truth(capture, poses, unit, gt_options);
  if (!timed && gt_options.kind != GroundTruthKind::kNone) {
    summary.notes.push_back(
        "--timestamp-unit seq: ground truth uses only records with the image's "
        "sequence number, without de-skew");
  }

  const fs::path out = options.out;
  for (const char* sub : {"rgb", "mask", "gt", "gt_confidence", "sparse"})
    CreateDirectories(out / sub);
  const DepthEncoding encoding = DefaultDepthEncoding();
  const std::string depth_ext = DepthFormatExtension(encoding.format);
  std::map<std::string, std::unique_ptr<Undistorter>> undistorters;
  for (const std::string& id : sensors) {
    undistorters[id] = std::make_unique<Undistorter>(raw_cameras[id], target_cameras[id]);
  }
  const std::string mask_source =
      !options.mask_source.empty() ? options.mask_source
      : options.masks.empty()
          ? "none"
          : (options.masks.string().find("oracle") != std::string::npos ? "oracle" : "external");

  // Stage 1: images, masks, ground truth.
  std::vector<FrameWork> work(candidates.size());
  std::mutex summary_mutex;
  const auto frames_start = std::chrono::steady_clock::now();
  RunParallel(
      candidates.size(), options.num_threads,
      [&](size_t k) {
        const size_t i = order[k];
        FrameWork& w = work[i];
        w.candidate = candidates[i];
        const Candidate& c = w.candidate;
        const std::optional<Rigid3d> cam_from_world =
            poses.SensorFromWorld(c.sensor_id, c.record->timestamp);
        if (!cam_from_world) {
          w.status = FrameStatus::kNoPose;
          return;
        }
        const fs::path image_path = capture.RecordPath(c.record->path);
        if (FileSizeOrMinusOne(image_path) <= 0) {
          w.status = FrameStatus::kMissingImage;
          return;
        }
        RgbImage raw;
        try {
          raw = ReadRgb(image_path);
          if (raw.width != raw_cameras[c.sensor_id].width ||
              raw.height != raw_cameras[c.sensor_id].height) {
            Fail(image_path.string(), ": image is ", raw.width, "x", raw.height, " but sensor '",
                 c.sensor_id, "' is ", raw_cameras[c.sensor_id].width, "x",
                 raw_cameras[c.sensor_id].height);
          }
        } catch (const Error& error) {
          std::lock_guard<std::mutex> lock(summary_mutex);
          if (summary.notes.size() < 20) summary.notes.push_back(StrCat("skipped: ", error.what()));
          w.status = FrameStatus::kUnreadableImage;
          return;
        }
        const Camera& camera = target_cameras[c.sensor_id];
        const Undistorter& undistorter = *undistorters[c.sensor_id];
        FrameRecord& frame = w.frame;
        frame.id = c.id;
        frame.sensor_id = c.sensor_id;
        frame.sequence = c.sensor_id;
        frame.index = c.index;
        frame.timestamp_ns = TimestampToNanoseconds(c.record->timestamp, unit);
        frame.partition = partition_of(c);
        frame.camera = camera;
        frame.cam_from_world = *cam_from_world;
        frame.extra["kapture_image"] = c.record->path;
        frame.extra["kapture_timestamp"] = c.record->timestamp;
        frame.rgb = "rgb/" + c.id + ".png";
        WriteRgb(out / frame.rgb, undistorter.Rgb(raw, image_path.string()));
        // Mask.
        if (!options.masks.empty()) {
          const fs::path mask_path = (options.masks / c.record->path).replace_extension(".png");
          if (FileSizeOrMinusOne(mask_path) <= 0) {
            std::lock_guard<std::mutex> lock(summary_mutex);
            ++summary.masks_missing;
          } else {
            try {
              const InstanceMask raw_mask = ReadPersonMask(mask_path, raw.width, raw.height,
                                                           options.mask_mode, &w.mask_binary);
              w.mask = undistorter.Mask(raw_mask, mask_path.string());
              w.has_mask = true;
              frame.mask = "mask/" + c.id + ".png";
              WriteInstanceMask(out / frame.mask, w.mask);
              const CrowdStats crowd = ComputeCrowdStats(w.mask);
              frame.stats.crowd_density = crowd.crowd_density;
              frame.stats.num_people = crowd.num_people;
              std::lock_guard<std::mutex> lock(summary_mutex);
              ++summary.masks_written;
            } catch (const Error& error) {
              std::lock_guard<std::mutex> lock(summary_mutex);
              ++summary.masks_bad;
              if (summary.notes.size() < 20)
                summary.notes.push_back(StrCat("mask skipped: ", error.what()));
            }
          }
        }
        // Ground truth.
        if (gt_options.kind != GroundTruthKind::kNone) {
          int num_records = 0;
          GroundTruthImage gt = ground_truth.ForImage(c.record->timestamp, *cam_from_world, camera,
                                                      false, &num_records);
          if (num_records > 0 && gt.num_written > 0) {
            frame.gt = "gt/" + c.id + depth_ext;
            frame.gt_confidence = "gt_confidence/" + c.id + depth_ext;
            WriteDepth(out / frame.gt, gt.depth, encoding);
            WriteDepth(out / frame.gt_confidence, gt.confidence, encoding);
            frame.stats.num_gt = gt.num_written;
            std::lock_guard<std::mutex> lock(summary_mutex);
            ++summary.frames_with_gt;
            summary.gt_points_projected += gt.num_input;
          } else {
            frame.stats.num_gt = 0;
          }
        }
        w.status = FrameStatus::kWritten;
      },
      "ingest frames");
  summary.frames_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - frames_start).count();
  summary.gt = ground_truth.stats();

  std::vector<FrameWork*> written;
  bool any_binary = false, any_instance = false;
  for (FrameWork& w : work) {
    switch (w.status) {
      case FrameStatus::kWritten:
        written.push_back(&w);
        break;
      case FrameStatus::kNoPose:
        ++summary.skipped_no_pose;
        break;
      case FrameStatus::kMissingImage:
        ++summary.skipped_missing_image;
        break;
      case FrameStatus::kUnreadableImage:
        ++summary.skipped_unreadable_image;
        break;
      case FrameStatus::kPending:
        break;
    }
    if (w.has_mask) (w.mask_binary ? any_binary : any_instance) = true;
  }
  summary.frames_written = static_cast<int64_t>(written.size());
  Check(!written.empty(), options.input.string(), ": no frame could be ingested (",
        summary.skipped_no_pose, " without pose, ", summary.skipped_missing_image,
        " with missing images, ", summary.skipped_unreadable_image, " unreadable)");

  // Stage 2: the 3D model.
  SplitInfo info;
  std::string sparse_source = "none";
  // image name -> world points of its track; and all points.
  std::map<std::string, std::vector<Eigen::Vector3d>> tracks;
  std::vector<Eigen::Vector3d> all_points;
  if (options.sparse == "colmap") {
    fs::path model_dir = options.colmap_model;
    if (model_dir.empty()) {
      std::vector<ColmapInputImage> images;
      for (const FrameWork* w : written) {
        if (options.map_images == "train" && w->frame.partition != Partition::kTrain) continue;
        images.push_back(
            {w->frame.id + ".png", camera_index[w->frame.sensor_id], *w->frame.cam_from_world});
      }
      ColmapRunnerOptions colmap = options.colmap;
      if (!options.matcher.empty()) {
        colmap.matcher = options.matcher;
      } else {
        colmap.matcher = timed ? "sequential" : (images.size() <= 60 ? "exhaustive" : "spatial");
      }
      if (colmap.matcher == "spatial") {
        colmap.spatial_ignore_z =
            options.world_up && std::abs(std::abs(options.world_up->z()) - 1.0) < 1e-9;
      }
      colmap.num_threads = options.num_threads;
      ColmapRunResult result =
          BuildMetricModel(out / "rgb", colmap_cameras, images, out / "colmap", colmap);
      model_dir = result.model_dir;
      summary.colmap_seconds = result.seconds;
      for (const std::string& line : result.command_lines) provenance.commands.push_back(line);
      provenance.versions["colmap"] = result.info.version;
      provenance.notes.push_back("colmap: " + result.info.banner);
      for (const std::string& note : result.notes) summary.notes.push_back(note);
      summary.notes.push_back(StrCat("COLMAP (", colmap.matcher, " matching, ", images.size(),
                                     " images): ", result.num_points, " points in ", result.seconds,
                                     " s"));
    } else {
      summary.notes.push_back("reused COLMAP model " + model_dir.string());
    }
    const ColmapModel model = ReadColmapModel(model_dir);
    // Points observed on a person anywhere are dynamic.
    std::set<int64_t> dynamic;
    if (options.drop_dynamic_points) {
      std::map<std::string, const FrameWork*> by_name;
      for (const FrameWork* w : written) by_name[w->frame.id + ".png"] = w;
      for (const auto& [id, image] : model.images) {
        const auto it = by_name.find(image.name);
        if (it == by_name.end() || !it->second->has_mask) continue;
        const InstanceMask& mask = it->second->mask;
        for (const ColmapPoint2D& p : image.points2d) {
          const int x = static_cast<int>(p.xy.x()), y = static_cast<int>(p.xy.y());
          if (p.point3d_id >= 0 && x >= 0 && y >= 0 && x < mask.width && y < mask.height &&
              mask.at(x, y) > 0) {
            dynamic.insert(p.point3d_id);
          }
        }
      }
    }
    int64_t weak = 0;
    for (const auto& [id, point] : model.points3d) {
      if (dynamic.count(id) != 0) continue;
      if (static_cast<int>(point.track.size()) < options.min_track_length ||
          MaxTriangulationAngleDeg(model, point) < options.min_triangulation_angle_deg) {
        dynamic.insert(id);
        ++weak;
      }
    }
    summary.weak_points_dropped = weak;
    summary.model_points = static_cast<int64_t>(model.points3d.size());
    summary.dynamic_points_dropped = static_cast<int64_t>(dynamic.size()) - weak;
    for (const auto& [id, image] : model.images) {
      std::vector<Eigen::Vector3d>& track = tracks[image.name];
      for (const ColmapPoint2D& p : image.points2d) {
        if (p.point3d_id >= 0 && dynamic.count(p.point3d_id) == 0) {
          track.push_back(model.points3d.at(p.point3d_id).xyz);
        }
      }
    }
    for (const auto& [id, point] : model.points3d) {
      if (dynamic.count(id) == 0) all_points.push_back(point.xyz);
    }
    ModelReference reference;
    reference.path = RelativeOrAbsolute(model_dir, out);
    reference.sha256 = ColmapModelHash(model_dir);
    reference.kind = "sfm";
    info.model = reference;
    provenance.AddInputHash("colmap_model", reference.path, reference.sha256);
    sparse_source = "sfm";
    summary.model_kind = "sfm (COLMAP sparse, no dense MVS)";
  } else if (options.sparse == "kapture") {
    Check(!capture.points3d.empty(), options.input.string(),
          ": --sparse kapture needs reconstruction/points3d.txt");
    std::map<std::string, std::string> name_of_path;
    for (const FrameWork* w : written)
      name_of_path[w->candidate.record->path] = w->frame.id + ".png";
    for (const KaptureObservation& observation : capture.observations) {
      for (const auto& [image_path, feature] : observation.features) {
        const auto it = name_of_path.find(image_path);
        if (it != name_of_path.end())
          tracks[it->second].push_back(capture.points3d[observation.point3d_id]);
      }
    }
    all_points = capture.points3d;
    sparse_source = "kapture_points3d";
    summary.model_kind = "kapture points3d";
  }

  // Stage 3: sparse depth.
  if (options.sparse != "none") {
    const auto sparse_start = std::chrono::steady_clock::now();
    RunParallel(
        written.size(), options.num_threads,
        [&](size_t i) {
          FrameWork& w = *written[i];
          FrameRecord& frame = w.frame;
          ProjectionOptions projection;
          projection.drop_on_person = true;
          const std::vector<Eigen::Vector3d>* points = &all_points;
          std::vector<Eigen::Vector3d> empty;
          if (options.sparse_points == "track") {
            const auto it = tracks.find(frame.id + ".png");
            points = it == tracks.end() ? &empty : &it->second;
          } else {
            projection.splat_radius_px = options.sparse_splat_radius_px;
          }
          ProjectionStats stats;
          const DepthMap sparse =
              ProjectPointsToDepth(*points, *frame.cam_from_world, frame.camera,
                                   w.has_mask ? &w.mask : nullptr, projection, &stats);
          frame.sparse = "sparse/" + frame.id + depth_ext;
          WriteDepth(out / frame.sparse, sparse, encoding);
          frame.stats.num_sparse = stats.num_written;
          frame.extra["sparse_stats"] = {
              {"input", stats.num_input},
              {"on_person", stats.num_on_person},
              {"occluded", stats.num_occluded},
              {"out_of_view", stats.num_out_of_view},
              {"density", static_cast<double>(stats.num_written) /
                              static_cast<double>(frame.camera.width * frame.camera.height)}};
          std::lock_guard<std::mutex> lock(summary_mutex);
          if (stats.num_written > 0) ++summary.frames_with_sparse;
          if (stats.num_written > 100) ++summary.frames_over_100_sparse;
          summary.sparse_points_total += stats.num_written;
        },
        "sparse depth");
    summary.sparse_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - sparse_start).count();
  }

  // Split.
  info.dataset = options.dataset.empty()
                     ? fs::absolute(options.input).lexically_normal().filename().string()
                     : options.dataset;
  if (info.dataset.empty() || info.dataset == "kapture") {
    info.dataset = fs::absolute(options.input).lexically_normal().parent_path().filename().string();
  }
  if (options.world_up) info.world_up = options.world_up->normalized();
  info.camera_model = "PINHOLE";
  info.sparse_source = sparse_source;
  info.sparse_scale = options.scale;
  info.pose_source = "known";
  info.mask_kind =
      !(any_binary || any_instance) ? "none" : (any_instance ? "instance" : "binary_components");
  info.mask_source = (any_binary || any_instance) ? mask_source : "none";
  info.gt_valid_range_m = {gt_options.projection.min_depth_m, gt_options.projection.max_depth_m};
  if (sparse_source != "none") info.encodings["sparse"] = encoding;
  if (summary.frames_with_gt > 0) {
    info.encodings["gt"] = encoding;
    info.encodings["gt_confidence"] = encoding;
  }
  if (timed) {
    // 1.5 x the median time between consecutive records of a sensor.
    std::vector<int64_t> gaps;
    std::map<std::string, int64_t> last;
    for (const FrameWork* w : written) {
      const auto it = last.find(w->frame.sensor_id);
      if (it != last.end()) gaps.push_back(*w->frame.timestamp_ns - it->second);
      last[w->frame.sensor_id] = *w->frame.timestamp_ns;
    }
    if (!gaps.empty()) {
      std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
      info.max_neighbor_dt_ns = gaps[gaps.size() / 2] * 3 / 2;
    }
  }
  info.extra["timestamp_unit"] = TimestampUnitName(unit);
  info.extra["gt_source"] = gt_source;
  if (gt_options.kind == GroundTruthKind::kLidar)
    info.extra["lidar_window_s"] = gt_options.window_s;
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
  std::vector<FrameRecord> frames;
  frames.reserve(written.size());
  for (const FrameWork* w : written) frames.push_back(w->frame);
  provenance.WriteToDirectory(out);
  WriteSplit(out, info, frames);
  return summary;
}

}  // namespace dnd
