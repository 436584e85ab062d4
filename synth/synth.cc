#include "synth/synth.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <thread>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "synth/depth_sensor.h"
#include "synth/float_tiff.h"
#include "synth/kinect.h"
#include "synth/lidar.h"
#include "synth/people.h"
#include "synth/presets.h"
#include "synth/random.h"
#include "synth/rig.h"
#include "synth/scene.h"
#include "synth/scene_ply.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kTrajectoryStepUs = 10000;  // 100 Hz
constexpr int64_t kSweepUs = 100000;          // 10 Hz

// Shortest decimal text that reads back as exactly `value` ("0" for -0).
std::string Num(double value) {
  if (value == 0) return "0";
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string TumTime(int64_t timestamp_us) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%" PRId64 ".%06" PRId64, timestamp_us / 1000000,
                timestamp_us % 1000000);
  return buffer;
}

std::string PoseFields(const Rigid3d& pose) {
  Eigen::Quaterniond q = pose.rotation;
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return StrCat(Num(q.w()), ", ", Num(q.x()), ", ", Num(q.y()), ", ", Num(q.z()), ", ",
                Num(pose.translation.x()), ", ", Num(pose.translation.y()), ", ",
                Num(pose.translation.z()));
}

double TimeOf(int64_t relative_us) { return static_cast<double>(relative_us) / 1e6; }

// Person statistics of one mask.
struct MaskStats {
  int64_t person_pixels = 0;
  std::map<int, int64_t> pixels;
  std::map<int, std::array<int, 4>> bbox;
};

MaskStats ComputeMaskStats(const InstanceMask& mask) {
  MaskStats stats;
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      const int id = mask.at(x, y);
      if (id == 0) continue;
      ++stats.person_pixels;
      auto [it, inserted] = stats.bbox.try_emplace(id, std::array<int, 4>{x, y, x + 1, y + 1});
      if (!inserted) {
        auto& b = it->second;
        b[0] = std::min(b[0], x);
        b[1] = std::min(b[1], y);
        b[2] = std::max(b[2], x + 1);
        b[3] = std::max(b[3], y + 1);
      }
      ++stats.pixels[id];
    }
  }
  return stats;
}

int CountVisiblePeople(const MaskStats& stats, int64_t num_pixels) {
  int count = 0;
  for (const auto& [id, pixels] : stats.pixels) {
    if (pixels >= std::max<int64_t>(1, num_pixels / 1000)) ++count;
  }
  return count;
}

// For low-resolution previews of all candidates: per pixel, the candidates seen before the
// static scene (see SynthScene::PeopleAlongRay).
std::vector<std::vector<int>> PreviewPeople(const SceneLayout& static_layout,
                                            const std::vector<PersonSpec>& candidates,
                                            const SynthRig& rig, const RigTrajectory& trajectory,
                                            const std::vector<double>& times, int threads) {
  SceneLayout layout = static_layout;
  layout.people = candidates;
  const SynthScene scene(layout);
  std::vector<std::vector<int>> people;
  for (double t : times) {
    for (const RigCamera& camera : rig.cameras) {
      const Camera small = camera.camera.Rescaled(std::max(8, camera.camera.width / 4),
                                                  std::max(8, camera.camera.height / 4));
      const PixelRays rays = PixelRays::ForCamera(small);
      const Rigid3d world_from_cam = trajectory.WorldFromRig(t) * camera.cam_from_rig.Inverse();
      const size_t offset = people.size();
      people.resize(offset + rays.directions.size());
      ParallelFor(rays.directions.size(), threads, [&](size_t i) {
        people[offset + i] =
            scene.PeopleAlongRay(world_from_cam.translation,
                                 world_from_cam.rotation * rays.directions[i].cast<double>(), t);
      });
    }
  }
  return people;
}

// Picks candidates in priority order, skipping any that would overshoot the target share of
// person pixels by more than a margin, until the share reaches the target. Returns the chosen
// candidate indices (ascending) and their preview share.
std::vector<int> SelectCrowd(const std::vector<std::vector<int>>& pixels, int num_candidates,
                             double target, double* share) {
  std::vector<std::vector<int>> pixels_of(num_candidates);
  for (size_t i = 0; i < pixels.size(); ++i) {
    for (int person : pixels[i]) pixels_of[person].push_back(static_cast<int>(i));
  }
  std::vector<char> covered(pixels.size(), 0);
  const double total = std::max<double>(1.0, static_cast<double>(pixels.size()));
  const double margin = 0.1 * target + 0.002;
  int64_t covered_count = 0;
  std::vector<int> chosen;
  for (int person = 0; person < num_candidates; ++person) {
    if (covered_count / total >= target - 0.05 * target) break;
    int64_t gain = 0;
    for (int i : pixels_of[person]) gain += covered[i] ? 0 : 1;
    if ((covered_count + gain) / total > target + margin) continue;
    for (int i : pixels_of[person]) covered[i] = 1;
    covered_count += gain;
    chosen.push_back(person);
  }
  *share = covered_count / total;
  return chosen;
}

nlohmann::json Vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json PoseJson(const Rigid3d& pose) { return PoseToJson(pose); }

std::string MaterialName(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::kPlain:
      return "plain";
    case MaterialKind::kNoise:
      return "noise";
    case MaterialKind::kTiles:
      return "tiles";
    case MaterialKind::kPoster:
      return "poster";
    case MaterialKind::kSign:
      return "sign";
    case MaterialKind::kGlossy:
      return "glossy";
    case MaterialKind::kShelf:
      return "shelf";
    case MaterialKind::kCeiling:
      return "ceiling";
    case MaterialKind::kStripes:
      return "stripes";
  }
  return "unknown";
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
  dnd::Check(std::isfinite(depth_fps) && depth_fps > 0 && depth_fps <= 1000, "--depth-fps: ",
             depth_fps, " (expected 0 < fps <= 1000)");
}

SynthCapturePlan PlanCapture(const SynthOptions& options) {
  options.Check();
  const uint64_t seed = static_cast<uint64_t>(options.seed);
  SynthCapturePlan plan;
  // Timing.
  plan.frame_us.resize(options.frames);
  for (int k = 0; k < options.frames; ++k) plan.frame_us[k] = std::llround(k * 1e6 / options.fps);
  const int64_t last_frame_us = plan.frame_us.back();
  plan.num_sweeps = options.lidar ? last_frame_us / kSweepUs + 1 : 0;
  plan.end_us = std::max(last_frame_us + 30000, plan.num_sweeps * kSweepUs) + kTrajectoryStepUs;
  const double duration_s = TimeOf(last_frame_us);

  // Scene, rig and trajectory.
  plan.layout = MakePresetStaticLayout(options.preset, seed);
  plan.rig =
      SynthRig::Default(options.cameras, options.width, options.height, options.lidar_noise_m);
  if (options.depth_sensor) {
    plan.depth_sensors.push_back(MakeKinectDepthSensor(plan.rig.cameras[0], options.depth_fps));
    // Depth frames until 30 ms after the last image (the trajectory covers 40 ms after it).
    plan.depth_frame_us.push_back(
        DepthFrameTimesUs(plan.depth_sensors.back(), last_frame_us + 30000));
  }
  const std::function<Rigid3d(double)> path = PresetRigPath(plan.layout);
  for (int64_t us = 0; us <= plan.end_us; us += kTrajectoryStepUs) {
    plan.trajectory.AddKnot(TimeOf(us), path(TimeOf(us)));
  }

  // Crowd: candidates in priority order, chosen on low-resolution previews.
  plan.target_person_share =
      options.crowd >= 0 ? options.crowd : PresetDefaultCrowdShare(options.preset);
  const int pool = options.preset == "store" ? 150 : 80;
  const std::vector<PersonSpec> candidates =
      MakeCrowdCandidates(plan.layout, plan.trajectory, duration_s, seed, pool);
  plan.num_candidates = static_cast<int>(candidates.size());
  std::vector<double> preview_times;
  const int num_previews = std::min(options.frames, 40);
  for (int k = 0; k < num_previews; ++k) {
    const int frame = num_previews == 1 ? 0 : k * (options.frames - 1) / (num_previews - 1);
    preview_times.push_back(TimeOf(plan.frame_us[frame]));
  }
  std::vector<int> chosen;
  if (plan.target_person_share > 0 && !candidates.empty()) {
    const std::vector<std::vector<int>> pixels = PreviewPeople(
        plan.layout, candidates, plan.rig, plan.trajectory, preview_times, options.threads);
    chosen = SelectCrowd(pixels, static_cast<int>(candidates.size()), plan.target_person_share,
                         &plan.preview_person_share);
  }
  // Instance ids 1..N in priority order.
  for (int index : chosen) {
    plan.layout.people.push_back(candidates[index]);
    plan.layout.people.back().id = static_cast<int>(plan.layout.people.size());
  }
  return plan;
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
  const uint64_t seed = static_cast<uint64_t>(options.seed);

  // Refuse to mix with an earlier output.
  const std::vector<fs::path> owned = {out_dir / "kapture", out_dir / "tum", out_dir / "oracle",
                                       out_dir / "scene.ply", out_dir / kProvenanceFileName};
  for (const fs::path& path : owned) {
    if (!fs::exists(path)) continue;
    Check(options.overwrite, out_dir.string(), ": already holds ", path.filename().string(),
          " from an earlier run; pass --overwrite to replace it");
    fs::remove_all(path);
  }
  CreateDirectories(out_dir);

  SynthCapturePlan plan = PlanCapture(options);
  const SceneLayout& layout = plan.layout;
  const SynthRig& rig = plan.rig;
  const RigTrajectory& trajectory = plan.trajectory;
  const std::vector<int64_t>& frame_us = plan.frame_us;
  const int64_t num_sweeps = plan.num_sweeps;
  const int64_t end_us = plan.end_us;
  const double duration_s = TimeOf(frame_us.back());
  const double target = plan.target_person_share;
  const double preview_share = plan.preview_person_share;
  const int num_people = static_cast<int>(layout.people.size());
  const size_t num_candidates = static_cast<size_t>(plan.num_candidates);
  const SynthScene scene(layout);

  const fs::path sensors_dir = out_dir / "kapture" / "sensors";
  const fs::path records_dir = sensors_dir / "records_data";
  const fs::path oracle_dir = out_dir / "oracle";
  CreateDirectories(oracle_dir);
  if (write_kapture) {
    for (const RigCamera& camera : rig.cameras) {
      CreateDirectories(records_dir / camera.id);
      CreateDirectories(oracle_dir / "kapture" / "masks" / camera.id);
      CreateDirectories(oracle_dir / "kapture" / "depth" / camera.id);
    }
    for (const RigLidar& lidar : rig.lidars) {
      if (options.lidar) CreateDirectories(records_dir / lidar.id);
    }
    for (const RigDepthSensor& sensor : plan.depth_sensors) {
      CreateDirectories(records_dir / sensor.id);
      CreateDirectories(oracle_dir / "kapture" / "depth_sensor" / sensor.id);
    }
  }
  std::vector<std::string> tum_rgb_lines(rig.cameras.size()), tum_depth_lines(rig.cameras.size());
  if (write_tum) {
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
      const fs::path seq = out_dir / "tum" / TumSequenceName(options.preset, static_cast<int>(k));
      CreateDirectories(seq / "rgb");
      CreateDirectories(seq / "depth");
      const fs::path oracle_seq =
          oracle_dir / "tum" / TumSequenceName(options.preset, static_cast<int>(k));
      CreateDirectories(oracle_seq / "masks" / "rgb");
      CreateDirectories(oracle_seq / "depth" / "rgb");
    }
  }

  SynthSummary summary;
  summary.num_people = num_people;
  summary.target_person_share = target;
  std::string records_camera, records_lidar, records_depth, people_lines;
  // Image and depth frame times between trajectory knots (each gets its own row).
  std::vector<int64_t> record_times_off_grid;
  double share_sum = 0.0;
  int64_t visible_sum = 0;
  const KinectOptions kinect;
  const int total_threads =
      options.threads > 0 ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int camera_threads = std::min<int>(total_threads, static_cast<int>(rig.cameras.size()));
  const int render_threads = std::max(1, total_threads / camera_threads);

  // Work items in time order: frames (all cameras), LiDAR sweeps and depth frames.
  struct Item {
    int64_t us;
    int kind;  // 0 frame, 1 sweep, 2 depth frame
    int64_t index;
    size_t sensor = 0;  // depth frames: index into plan.depth_sensors
  };
  std::vector<Item> items;
  for (int k = 0; k < options.frames; ++k) items.push_back({frame_us[k], 0, k});
  for (int64_t j = 0; j < num_sweeps; ++j) items.push_back({j * kSweepUs, 1, j});
  for (size_t s = 0; s < plan.depth_sensors.size(); ++s) {
    for (size_t j = 0; j < plan.depth_frame_us[s].size(); ++j) {
      items.push_back({plan.depth_frame_us[s][j], 2, static_cast<int64_t>(j), s});
    }
  }
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.us != b.us ? a.us < b.us : a.kind < b.kind;
  });
  Progress progress("synth " + options.preset, static_cast<int64_t>(items.size()));
  for (const Item& item : items) {
    const double t = TimeOf(item.us);
    const int64_t timestamp_us = kSynthTimeOriginUs + item.us;
    const Rigid3d world_from_rig = trajectory.WorldFromRig(t);
    if (item.kind == 0) {
      if (item.us % kTrajectoryStepUs != 0) record_times_off_grid.push_back(item.us);
      // Cameras in parallel (their files are independent), each rendering on its share of
      // the threads; results are gathered in camera order.
      struct CameraResult {
        std::string records_camera, people_line;
        double share = 0.0;
        int visible = 0;
        bool tum = false;
      };
      std::vector<CameraResult> results(rig.cameras.size());
      ParallelFor(rig.cameras.size(), camera_threads, [&](size_t k) {
        CameraResult& result = results[k];
        const RigCamera& camera = rig.cameras[k];
        const Rigid3d cam_from_world = camera.cam_from_rig * world_from_rig.Inverse();
        RenderSettings settings;
        settings.num_threads = render_threads;
        settings.noise_seed = Hash3(seed, 0x726762ULL + k, static_cast<uint64_t>(item.index));
        RenderOutput output;
        scene.Render(camera.camera, cam_from_world, t, settings, &output);
        const std::string image_name = StrCat(timestamp_us, ".png");
        const std::string kapture_image = camera.id + "/" + image_name;
        if (write_kapture) {
          WriteRgb(records_dir / kapture_image, output.rgb);
          WriteInstanceMask(oracle_dir / "kapture" / "masks" / kapture_image, output.mask);
          WriteFileAtomic(oracle_dir / "kapture" / "depth" / OracleDepthPath(kapture_image),
                          EncodeFloatTiff(output.depth));
          result.records_camera = StrCat(timestamp_us, ", ", camera.id, ", ", kapture_image, "\n");
        }
        std::string tum_image;
        const std::string sequence = TumSequenceName(options.preset, static_cast<int>(k));
        if (write_tum) {
          const fs::path seq = out_dir / "tum" / sequence;
          const fs::path oracle_seq = oracle_dir / "tum" / sequence;
          tum_image = "rgb/" + TumTime(timestamp_us) + ".png";
          WriteRgb(seq / tum_image, output.rgb);
          WriteInstanceMask(oracle_seq / "masks" / tum_image, output.mask);
          WriteFileAtomic(oracle_seq / "depth" / OracleDepthPath(tum_image),
                          EncodeFloatTiff(output.depth));
          tum_rgb_lines[k] += TumTime(timestamp_us) + " " + tum_image + "\n";
          // The depth frame comes 5..20 ms after the colour frame.
          const int64_t offset_us =
              5000 + static_cast<int64_t>(Hash3(seed, 0x6b696eULL + k, item.index) % 15001ULL);
          const double depth_t = TimeOf(item.us + offset_us);
          const Rigid3d depth_cam_from_world =
              camera.cam_from_rig * trajectory.WorldFromRig(depth_t).Inverse();
          const DepthMap measured =
              RenderKinectFrame(scene, camera.camera, depth_cam_from_world, depth_t, kinect,
                                Hash3(seed, 0x6465ULL + k, item.index), render_threads)
                  .measured;
          const std::string depth_name = "depth/" + TumTime(timestamp_us + offset_us) + ".png";
          DepthEncoding png16;
          png16.format = "png16";
          png16.scale = kinect.depth_factor;
          WriteDepth(seq / depth_name, measured, png16);
          tum_depth_lines[k] += TumTime(timestamp_us + offset_us) + " " + depth_name + "\n";
          result.tum = true;
        }
        // People statistics.
        const MaskStats stats = ComputeMaskStats(output.mask);
        const int64_t num_pixels = static_cast<int64_t>(output.mask.NumPixels());
        const double share = static_cast<double>(stats.person_pixels) / num_pixels;
        const int visible = CountVisiblePeople(stats, num_pixels);
        result.share = share;
        result.visible = visible;
        nlohmann::json line;
        line["timestamp_us"] = timestamp_us;
        line["sensor_id"] = camera.id;
        if (write_kapture) line["kapture_image"] = kapture_image;
        if (write_tum) {
          line["tum_sequence"] = sequence;
          line["tum_image"] = tum_image;
        }
        line["person_pixel_share"] = share;
        line["num_people"] = visible;
        nlohmann::json people = nlohmann::json::array();
        const Eigen::Vector3d cam_center = ProjectionCenter(cam_from_world);
        for (const auto& [id, pixels] : stats.pixels) {
          const PersonSpec& person = layout.people[id - 1];
          const PersonState state = PersonStateAt(person, t);
          nlohmann::json entry;
          entry["id"] = id;
          entry["pixels"] = pixels;
          const auto& b = stats.bbox.at(id);
          entry["bbox"] = {b[0], b[1], b[2], b[3]};
          entry["position_world"] = Vec(state.position);
          entry["velocity_world"] = Vec(state.velocity);
          entry["distance_m"] =
              (state.position + Eigen::Vector3d(0, 0, 0.55 * person.height_m) - cam_center).norm();
          entry["height_m"] = person.height_m;
          entry["walking"] = person.walking;
          entry["role"] = person.role;
          people.push_back(entry);
        }
        line["people"] = people;
        result.people_line = line.dump() + "\n";
      });
      for (const CameraResult& result : results) {
        records_camera += result.records_camera;
        people_lines += result.people_line;
        share_sum += result.share;
        visible_sum += result.visible;
        ++summary.num_images;
        if (result.tum) ++summary.num_tum_frames;
      }
    } else if (item.kind == 2) {
      if (item.us % kTrajectoryStepUs != 0) record_times_off_grid.push_back(item.us);
      const RigDepthSensor& sensor = plan.depth_sensors[item.sensor];
      const DepthSensorFrame frame = RenderDepthSensorFrame(
          scene, sensor, trajectory, t,
          Hash3(seed, 0x64657074ULL + item.sensor, static_cast<uint64_t>(item.index)),
          options.threads);
      const std::string name = StrCat(sensor.id, "/", timestamp_us, ".depth");
      DepthEncoding kapture_depth;
      kapture_depth.format = "kapture_depth";
      WriteDepth(records_dir / name, frame.measured, kapture_depth);
      WriteFileAtomic(oracle_dir / "kapture" / "depth_sensor" / OracleDepthPath(name),
                      EncodeFloatTiff(frame.exact));
      records_depth += StrCat(timestamp_us, ", ", sensor.id, ", ", name, "\n");
      ++summary.num_depth_frames;
    } else if (write_kapture) {
      for (size_t j = 0; j < rig.lidars.size(); ++j) {
        const RigLidar& lidar = rig.lidars[j];
        const std::vector<LidarPoint> points = CastLidarSweep(
            scene, lidar, trajectory, t, Hash3(seed, 0x6c6964ULL + j, item.index), options.threads);
        const std::string name = StrCat(lidar.id, "/", timestamp_us, ".pcd");
        WritePcd(records_dir / name, points);
        records_lidar += StrCat(timestamp_us, ", ", lidar.id, ", ", name, "\n");
        summary.num_lidar_points += static_cast<int64_t>(points.size());
      }
      ++summary.num_sweeps;
    }
    scene.ReleaseWindowsBefore(t - 0.2);
    progress.Advance();
  }
  progress.Finish();
  summary.person_pixel_share = summary.num_images ? share_sum / summary.num_images : 0.0;
  summary.people_per_image = summary.num_images ? double(visible_sum) / summary.num_images : 0.0;

  const std::string header = "# kapture format: 1.1\n";
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"preset", options.preset},
                        {"format", options.format},
                        {"frames", std::to_string(options.frames)},
                        {"cameras", std::to_string(options.cameras)},
                        {"width", std::to_string(options.width)},
                        {"height", std::to_string(options.height)},
                        {"fps", Num(options.fps)},
                        {"crowd", Num(target)},
                        {"seed", std::to_string(options.seed)},
                        {"threads", std::to_string(options.threads)},
                        {"lidar", options.lidar ? "true" : "false"},
                        {"lidar_noise_m", Num(options.lidar_noise_m)},
                        {"depth_sensor", options.depth_sensor ? "true" : "false"},
                        {"depth_fps", Num(options.depth_fps)}};
  provenance.versions["embree"] = "3";
  provenance.notes.push_back(StrCat("crowd calibrated on previews: ", num_people, " of ",
                                    num_candidates, " candidate people, preview share ",
                                    preview_share, " for target ", target));

  if (write_kapture) {
    std::string sensors = header + "# sensor_id, name, sensor_type, [sensor_params]+\n";
    for (const RigCamera& camera : rig.cameras) {
      std::string params;
      for (double p : camera.camera.params) params += ", " + Num(p);
      sensors +=
          StrCat(camera.id, ", ", camera.name, ", camera, ", CameraModelName(camera.camera.model),
                 ", ", camera.camera.width, ", ", camera.camera.height, params, "\n");
    }
    std::string rigs = header + "# rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz\n";
    for (const RigCamera& camera : rig.cameras) {
      rigs += StrCat("rig, ", camera.id, ", ", PoseFields(camera.cam_from_rig), "\n");
    }
    if (options.lidar) {
      for (const RigLidar& lidar : rig.lidars) {
        sensors += StrCat(lidar.id, ", ", lidar.name, ", lidar\n");
        rigs += StrCat("rig, ", lidar.id, ", ", PoseFields(lidar.lidar_from_rig), "\n");
      }
    }
    for (const RigDepthSensor& sensor : plan.depth_sensors) {
      std::string params;
      for (double p : sensor.camera.params) params += ", " + Num(p);
      sensors += StrCat(sensor.id, ", ", sensor.name, ", depth, ",
                        CameraModelName(sensor.camera.model), ", ", sensor.camera.width, ", ",
                        sensor.camera.height, params, "\n");
      rigs += StrCat("rig, ", sensor.id, ", ", PoseFields(sensor.depth_from_rig), "\n");
    }
    std::string trajectories = header + "# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n";
    std::vector<int64_t> rows;
    for (int64_t us = 0; us <= end_us; us += kTrajectoryStepUs) rows.push_back(us);
    rows.insert(rows.end(), record_times_off_grid.begin(), record_times_off_grid.end());
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    for (int64_t us : rows) {
      trajectories += StrCat(kSynthTimeOriginUs + us, ", rig, ",
                             PoseFields(trajectory.WorldFromRig(TimeOf(us)).Inverse()), "\n");
    }
    WriteFileAtomic(sensors_dir / "rigs.txt", rigs);
    WriteFileAtomic(sensors_dir / "trajectories.txt", trajectories);
    WriteFileAtomic(sensors_dir / "records_camera.txt",
                    header + "# timestamp, device_id, image_path\n" + records_camera);
    if (options.lidar) {
      WriteFileAtomic(sensors_dir / "records_lidar.txt",
                      header + "# timestamp, device_id, point_cloud_path\n" + records_lidar);
    }
    if (!plan.depth_sensors.empty()) {
      WriteFileAtomic(sensors_dir / "records_depth.txt",
                      header + "# timestamp, device_id, depth_map_path\n" + records_depth);
    }
    WriteFileAtomic(sensors_dir / "sensors.txt", sensors);
    provenance.WriteToDirectory(out_dir / "kapture");
  }
  if (write_tum) {
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
      const std::string sequence = TumSequenceName(options.preset, static_cast<int>(k));
      const fs::path seq = out_dir / "tum" / sequence;
      const RigCamera& camera = rig.cameras[k];
      WriteFileAtomic(seq / "rgb.txt", StrCat("# color images\n# file: '", sequence,
                                              "'\n# timestamp filename\n", tum_rgb_lines[k]));
      WriteFileAtomic(seq / "depth.txt", StrCat("# depth maps\n# file: '", sequence,
                                                "'\n# timestamp filename\n", tum_depth_lines[k]));
      std::string groundtruth = StrCat("# ground truth trajectory\n# file: '", sequence,
                                       "'\n# timestamp tx ty tz qx qy qz qw\n");
      for (int64_t us = 0; us <= end_us; us += kTrajectoryStepUs) {
        const Rigid3d world_from_cam =
            trajectory.WorldFromRig(TimeOf(us)) * camera.cam_from_rig.Inverse();
        const Eigen::Quaterniond& q = world_from_cam.rotation;
        groundtruth +=
            StrCat(TumTime(kSynthTimeOriginUs + us), " ", Num(world_from_cam.translation.x()), " ",
                   Num(world_from_cam.translation.y()), " ", Num(world_from_cam.translation.z()),
                   " ", Num(q.x()), " ", Num(q.y()), " ", Num(q.z()), " ", Num(q.w()), "\n");
      }
      WriteFileAtomic(seq / "groundtruth.txt", groundtruth);
      nlohmann::json calibration = CameraToJson(camera.camera);
      calibration["depth_factor"] = kinect.depth_factor;
      WriteFileAtomic(seq / "calibration.json", calibration.dump(2) + "\n");
      provenance.WriteToDirectory(seq);
    }
  }

  // Oracle: people per frame and the scene description.
  WriteFileAtomic(oracle_dir / "people.jsonl", people_lines);
  nlohmann::json scene_json;
  scene_json["world_up"] = {0.0, 0.0, 1.0};
  scene_json["units"] = "metres";
  scene_json["preset"] = options.preset;
  scene_json["seed"] = options.seed;
  scene_json["time_origin_us"] = kSynthTimeOriginUs;
  scene_json["duration_s"] = duration_s;
  scene_json["fps"] = options.fps;
  scene_json["floor_bounds"] = {layout.floor_bounds[0], layout.floor_bounds[1],
                                layout.floor_bounds[2], layout.floor_bounds[3]};
  scene_json["ceiling_height_m"] = layout.ceiling_height_m;
  nlohmann::json boxes = nlohmann::json::array();
  for (const SceneBox& box : layout.boxes) {
    boxes.push_back({{"kind", box.kind},
                     {"center", Vec(box.center)},
                     {"size", Vec(box.size)},
                     {"yaw_rad", box.yaw_rad},
                     {"material", MaterialName(box.material.kind)}});
  }
  scene_json["boxes"] = boxes;
  nlohmann::json people = nlohmann::json::array();
  for (const PersonSpec& person : layout.people) {
    nlohmann::json entry = {{"id", person.id},
                            {"height_m", person.height_m},
                            {"build", person.build},
                            {"walking", person.walking},
                            {"role", person.role}};
    if (person.walking) {
      nlohmann::json path_json = nlohmann::json::array();
      for (const Eigen::Vector2d& p : person.path) path_json.push_back({p.x(), p.y()});
      entry["path"] = path_json;
      entry["speed_mps"] = person.speed_mps;
      entry["path_offset_m"] = person.path_offset_m;
    } else {
      entry["stand_xy"] = {person.stand_xy.x(), person.stand_xy.y()};
      entry["stand_yaw_rad"] = person.stand_yaw_rad;
    }
    people.push_back(entry);
  }
  scene_json["people"] = people;
  nlohmann::json rig_json;
  for (const RigCamera& camera : rig.cameras) {
    rig_json["cameras"].push_back({{"id", camera.id},
                                   {"camera", CameraToJson(camera.camera)},
                                   {"cam_from_rig", PoseJson(camera.cam_from_rig)}});
  }
  for (const RigLidar& lidar : rig.lidars) {
    rig_json["lidars"].push_back({{"id", lidar.id},
                                  {"lidar_from_rig", PoseJson(lidar.lidar_from_rig)},
                                  {"rings", lidar.num_rings},
                                  {"min_elevation_deg", lidar.min_elevation_deg},
                                  {"max_elevation_deg", lidar.max_elevation_deg},
                                  {"azimuth_step_deg", lidar.azimuth_step_deg},
                                  {"rotation_hz", lidar.rotation_hz},
                                  {"range_noise_sigma_m", lidar.range_noise_sigma_m},
                                  {"max_range_m", lidar.max_range_m}});
  }
  for (const RigDepthSensor& sensor : plan.depth_sensors) {
    const KinectOptions& model = sensor.kinect;
    rig_json["depth_sensors"].push_back(
        {{"id", sensor.id},
         {"camera", CameraToJson(sensor.camera)},
         {"depth_from_rig", PoseJson(sensor.depth_from_rig)},
         {"fps", sensor.fps},
         {"first_frame_us", sensor.first_frame_us},
         {"kinect",
          {{"focal_px", model.focal_px},
           {"baseline_m", model.baseline_m},
           {"subpixel", model.subpixel},
           {"disparity_noise_px", model.disparity_noise_px},
           {"min_depth_m", model.min_depth_m},
           {"max_depth_m", model.max_depth_m}}}});
  }
  rig_json["frame"] = "x forward, y left, z up; origin on the floor";
  scene_json["rig"] = rig_json;
  scene_json["crowd"] = {{"target_person_share", target},
                         {"num_people", num_people},
                         {"num_candidates", num_candidates},
                         {"preview_person_share", preview_share},
                         {"person_pixel_share", summary.person_pixel_share},
                         {"people_per_image", summary.people_per_image}};
  if (write_tum) {
    scene_json["kinect"] = {
        {"focal_px", kinect.focal_px},       {"baseline_m", kinect.baseline_m},
        {"subpixel", kinect.subpixel},       {"min_depth_m", kinect.min_depth_m},
        {"max_depth_m", kinect.max_depth_m}, {"depth_factor", kinect.depth_factor}};
  }
  WriteFileAtomic(oracle_dir / "scene.json", scene_json.dump(2) + "\n");
  provenance.WriteToDirectory(oracle_dir);
  if (options.scene_ply) WriteFileAtomic(out_dir / "scene.ply", ScenePly(layout));
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  provenance.notes.push_back(StrCat("person pixel share ", summary.person_pixel_share,
                                    ", people per image ", summary.people_per_image));
  provenance.WriteToDirectory(out_dir);
  return summary;
}

}  // namespace dnd
