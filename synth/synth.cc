#include "synth/synth.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "synth/capture_text.h"
#include "synth/depth_sensor.h"
#include "synth/kapture_capture_writer.h"
#include "synth/lidar.h"
#include "synth/oracle_writer.h"
#include "synth/random.h"
#include "synth/scene.h"
#include "synth/scene_ply.h"
#include "synth/tum_capture_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

// Refuses to mix with an earlier output (unless --overwrite, which removes it) and creates
// `out_dir`.
void PrepareOutputDir(const SynthOptions& options, const fs::path& out_dir) {
  const std::vector<fs::path> owned = {out_dir / "kapture", out_dir / "tum", out_dir / "oracle",
                                       out_dir / "scene.ply", out_dir / kProvenanceFileName};
  for (const fs::path& path : owned) {
    if (!fs::exists(path)) continue;
    Check(options.overwrite, out_dir.string(), ": already holds ", path.filename().string(),
          " from an earlier run; pass --overwrite to replace it");
    fs::remove_all(path);
  }
  CreateDirectories(out_dir);
}

// One unit of work of the capture: a frame (all cameras), a LiDAR sweep or a depth frame.
struct CaptureItem {
  enum Kind { kFrame = 0, kSweep = 1, kDepthFrame = 2 };
  int64_t us;
  int kind;
  int64_t index;
  size_t sensor = 0;  // depth frames: index into plan.depth_sensors
};

// Returns the work items in time order (frames before sweeps before depth frames at equal
// times).
std::vector<CaptureItem> ScheduleCapture(const SynthOptions& options,
                                         const SynthCapturePlan& plan) {
  std::vector<CaptureItem> items;
  for (int k = 0; k < options.frames; ++k) {
    items.push_back({plan.frame_us[k], CaptureItem::kFrame, k});
  }
  for (int64_t j = 0; j < plan.num_sweeps; ++j) {
    items.push_back({j * kSynthSweepUs, CaptureItem::kSweep, j});
  }
  for (size_t s = 0; s < plan.depth_sensors.size(); ++s) {
    for (size_t j = 0; j < plan.depth_frame_us[s].size(); ++j) {
      items.push_back(
          {plan.depth_frame_us[s][j], CaptureItem::kDepthFrame, static_cast<int64_t>(j), s});
    }
  }
  std::stable_sort(items.begin(), items.end(), [](const CaptureItem& a, const CaptureItem& b) {
    return a.us != b.us ? a.us < b.us : a.kind < b.kind;
  });
  return items;
}

// The writers of one run and what the loop over items accumulates.
struct CaptureState {
  CaptureState(const SynthOptions& options_in, const SynthCapturePlan& plan_in,
               const SynthScene& scene_in)
      : options(options_in), plan(plan_in), scene(scene_in) {}

  const SynthOptions& options;
  const SynthCapturePlan& plan;
  const SynthScene& scene;
  uint64_t seed = 0;
  int camera_threads = 1;
  int render_threads = 1;
  std::optional<KaptureCaptureWriter> kapture;
  std::optional<TumCaptureWriter> tum;
  std::string people_lines;
  double share_sum = 0.0;
  int64_t visible_sum = 0;
  SynthSummary summary;
};

// Renders and writes one frame of every camera: cameras in parallel (their files are
// independent), each rendering on its share of the threads; lines are gathered in camera order.
void WriteFrame(const CaptureItem& item, CaptureState* state) {
  const SynthCapturePlan& plan = state->plan;
  const double t = SynthSeconds(item.us);
  const int64_t timestamp_us = kSynthTimeOriginUs + item.us;
  const Rigid3d world_from_rig = plan.trajectory.WorldFromRig(t);
  std::vector<std::string> records(plan.rig.cameras.size());
  std::vector<OraclePeopleRecord> people(plan.rig.cameras.size());
  ParallelFor(plan.rig.cameras.size(), state->camera_threads, [&](size_t k) {
    const RigCamera& camera = plan.rig.cameras[k];
    const Rigid3d cam_from_world = camera.cam_from_rig * world_from_rig.Inverse();
    RenderSettings settings;
    settings.num_threads = state->render_threads;
    settings.noise_seed = Hash3(state->seed, 0x726762ULL + k, static_cast<uint64_t>(item.index));
    RenderOutput output;
    state->scene.Render(camera.camera, cam_from_world, t, settings, &output);
    OracleImageRef image;
    image.timestamp_us = timestamp_us;
    image.sensor_id = camera.id;
    if (state->kapture) {
      records[k] = state->kapture->WriteImage(camera, timestamp_us, output);
      image.kapture_image = camera.id + "/" + StrCat(timestamp_us, ".png");
    }
    if (state->tum) {
      image.tum_sequence = TumSequenceName(state->options.preset, static_cast<int>(k));
      image.tum_image = state->tum->WriteFrame(k, item.index, item.us, state->scene, output,
                                               state->render_threads);
    }
    people[k] = MakeOraclePeopleRecord(plan.layout, image, cam_from_world, t, output.mask);
  });
  std::string lines;
  for (size_t k = 0; k < records.size(); ++k) {
    lines += records[k];
    state->people_lines += people[k].line;
    state->share_sum += people[k].person_pixel_share;
    state->visible_sum += people[k].num_people;
    ++state->summary.num_images;
    if (state->tum) ++state->summary.num_tum_frames;
  }
  if (state->kapture) state->kapture->AddImageRecords(item.us, lines);
}

// Renders and writes one item (frame, depth frame or LiDAR sweeps).
void WriteItem(const CaptureItem& item, CaptureState* state) {
  const SynthCapturePlan& plan = state->plan;
  const double t = SynthSeconds(item.us);
  const int threads = state->options.threads;
  if (item.kind == CaptureItem::kFrame) {
    WriteFrame(item, state);
  } else if (item.kind == CaptureItem::kDepthFrame) {
    const RigDepthSensor& sensor = plan.depth_sensors[item.sensor];
    const DepthSensorFrame frame = RenderDepthSensorFrame(
        state->scene, sensor, plan.trajectory, t,
        Hash3(state->seed, 0x64657074ULL + item.sensor, static_cast<uint64_t>(item.index)),
        threads);
    state->kapture->WriteDepthFrame(sensor, item.us, frame);
    ++state->summary.num_depth_frames;
  } else if (state->kapture) {
    for (size_t j = 0; j < plan.rig.lidars.size(); ++j) {
      const RigLidar& lidar = plan.rig.lidars[j];
      const std::vector<LidarPoint> points =
          CastLidarSweep(state->scene, lidar, plan.trajectory, t,
                         Hash3(state->seed, 0x6c6964ULL + j, item.index), threads);
      state->summary.num_lidar_points += state->kapture->WriteSweep(lidar, item.us, points);
    }
    ++state->summary.num_sweeps;
  }
}

// Returns the provenance record of a run (options and the crowd calibration).
Provenance MakeProvenance(const SynthOptions& options, const SynthCapturePlan& plan) {
  const auto num = ShortestDecimal;
  const double target = plan.target_person_share;
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"preset", options.preset},
                        {"format", options.format},
                        {"frames", std::to_string(options.frames)},
                        {"cameras", std::to_string(options.cameras)},
                        {"width", std::to_string(options.width)},
                        {"height", std::to_string(options.height)},
                        {"fps", num(options.fps)},
                        {"crowd", num(target)},
                        {"seed", std::to_string(options.seed)},
                        {"threads", std::to_string(options.threads)},
                        {"lidar", options.lidar ? "true" : "false"},
                        {"lidar_noise_m", num(options.lidar_noise_m)},
                        {"depth_sensor", options.depth_sensor ? "true" : "false"},
                        {"depth_fps", num(options.depth_fps)},
                        {"depth_model", options.depth_model}};
  provenance.versions["embree"] = "3";
  provenance.notes.push_back(StrCat("crowd calibrated on previews: ", plan.layout.people.size(),
                                    " of ", static_cast<size_t>(plan.num_candidates),
                                    " candidate people, preview share ", plan.preview_person_share,
                                    " for target ", target));
  return provenance;
}

}  // namespace

void SynthOptions::Check() const {
  dnd::Check(preset == "metro" || preset == "store", "--preset: unknown preset '", preset,
             "' (expected metro or store)");
  dnd::Check(format == "kapture" || format == "tum" || format == "both", "--format: '", format,
             "' (expected kapture, tum or both)");
  dnd::Check(frames >= 1 && frames <= 100000, "--frames: ", frames, " (expected 1..100000)");
  dnd::Check(cameras >= 1 && cameras <= 6, "--cameras: ", cameras, " (expected 1..6)");
  dnd::Check(width >= 16 && width <= 8192 && height >= 16 && height <= 8192,
             "--width/--height: ", width, "x", height, " (expected 16..8192)");
  dnd::Check(std::isfinite(fps) && fps > 0 && fps <= 1000, "--fps: ", fps,
             " (expected 0 < fps <= 1000)");
  dnd::Check(crowd < 0 || (crowd <= 0.6 && std::isfinite(crowd)), "--crowd: ", crowd,
             " (expected a share in [0, 0.6], or negative for the preset's default)");
  dnd::Check(threads >= 0 && threads <= 1024, "--threads: ", threads, " (expected >= 0)");
  dnd::Check(std::isfinite(lidar_noise_m) && lidar_noise_m >= 0 && lidar_noise_m <= 1,
             "--lidar-noise: ", lidar_noise_m, " (expected 0..1 m)");
  dnd::Check(!depth_sensor || format != "tum",
             "--depth-sensor: writes a kapture records_depth sensor; needs --format kapture or "
             "both, not tum");
  dnd::Check(std::isfinite(depth_fps) && depth_fps > 0 && depth_fps <= 1000,
             "--depth-fps: ", depth_fps, " (expected 0 < fps <= 1000)");
  dnd::Check(depth_model == "kinect" || depth_model == "exact", "--depth-model: '", depth_model,
             "' (expected kinect or exact)");
}

std::string OracleDepthPath(const std::string& image_path) {
  const size_t slash = image_path.find_last_of('/');
  const size_t dot = image_path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return image_path + ".tiff";
  }
  return image_path.substr(0, dot) + ".tiff";
}

std::string TumSequenceName(const std::string& preset, int camera_index) {
  return StrCat(preset, "_cam", camera_index);
}

SynthSummary GenerateCapture(const SynthOptions& options, const fs::path& out_dir) {
  options.Check();
  const auto wall_start = std::chrono::steady_clock::now();
  const bool write_kapture = options.format == "kapture" || options.format == "both";
  const bool write_tum = options.format == "tum" || options.format == "both";
  PrepareOutputDir(options, out_dir);
  const SynthCapturePlan plan = PlanCapture(options);
  const SynthScene scene(plan.layout);
  CreateDirectories(out_dir / "oracle");

  CaptureState state(options, plan, scene);
  state.seed = static_cast<uint64_t>(options.seed);
  const int total_threads = ResolveThreadCount(options.threads);
  state.camera_threads = std::min<int>(total_threads, static_cast<int>(plan.rig.cameras.size()));
  state.render_threads = std::max(1, total_threads / state.camera_threads);
  if (write_kapture) state.kapture.emplace(out_dir, plan, options.lidar);
  if (write_tum) state.tum.emplace(out_dir, options.preset, plan, state.seed);
  state.summary.num_people = static_cast<int>(plan.layout.people.size());
  state.summary.target_person_share = plan.target_person_share;

  const std::vector<CaptureItem> items = ScheduleCapture(options, plan);
  Progress progress("synth " + options.preset, static_cast<int64_t>(items.size()));
  for (const CaptureItem& item : items) {
    WriteItem(item, &state);
    scene.ReleaseWindowsBefore(SynthSeconds(item.us) - 0.2);
    progress.Advance();
  }
  progress.Finish();
  SynthSummary& summary = state.summary;
  const double num_images = static_cast<double>(summary.num_images);
  summary.person_pixel_share = summary.num_images ? state.share_sum / num_images : 0.0;
  summary.people_per_image = summary.num_images ? state.visible_sum / num_images : 0.0;

  Provenance provenance = MakeProvenance(options, plan);
  if (state.kapture) state.kapture->Finish(provenance);
  if (state.tum) state.tum->Finish(provenance);
  const fs::path oracle_dir = out_dir / "oracle";
  WriteFileAtomic(oracle_dir / "people.jsonl", state.people_lines);
  const nlohmann::json scene_json =
      OracleSceneJson(options, plan, summary, state.tum ? &state.tum->kinect() : nullptr);
  WriteFileAtomic(oracle_dir / "scene.json", scene_json.dump(2) + "\n");
  provenance.WriteToDirectory(oracle_dir);
  if (options.scene_ply) WriteFileAtomic(out_dir / "scene.ply", ScenePly(plan.layout));
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  provenance.notes.push_back(StrCat("person pixel share ", summary.person_pixel_share,
                                    ", people per image ", summary.people_per_image));
  provenance.WriteToDirectory(out_dir);
  return summary;
}

}  // namespace dnd
