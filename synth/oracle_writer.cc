#include "synth/oracle_writer.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <map>

#include "core/split.h"
#include "synth/capture_text.h"
#include "util/error.h"
#include "synth/people.h"

namespace dnd {

namespace {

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

nlohmann::json BoxesJson(const SceneLayout& layout) {
  nlohmann::json boxes = nlohmann::json::array();
  for (const SceneBox& box : layout.boxes) {
    boxes.push_back({{"kind", box.kind},
                     {"center", Vec3Json(box.center)},
                     {"size", Vec3Json(box.size)},
                     {"yaw_rad", box.yaw_rad},
                     {"material", MaterialName(box.material.kind)}});
  }
  return boxes;
}

nlohmann::json PeopleJson(const SceneLayout& layout) {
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
  return people;
}

nlohmann::json RigJson(const SynthCapturePlan& plan) {
  nlohmann::json rig_json;
  for (const RigCamera& camera : plan.rig.cameras) {
    rig_json["cameras"].push_back({{"id", camera.id},
                                   {"camera", CameraToJson(camera.camera)},
                                   {"cam_from_rig", PoseToJson(camera.cam_from_rig)}});
  }
  for (const RigLidar& lidar : plan.rig.lidars) {
    rig_json["lidars"].push_back({{"id", lidar.id},
                                  {"lidar_from_rig", PoseToJson(lidar.lidar_from_rig)},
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
    rig_json["depth_sensors"].push_back({{"id", sensor.id},
                                         {"camera", CameraToJson(sensor.camera)},
                                         {"depth_from_rig", PoseToJson(sensor.depth_from_rig)},
                                         {"fps", sensor.fps},
                                         {"first_frame_us", sensor.first_frame_us},
                                         {"model", sensor.writes_exact ? "exact" : "kinect"},
                                         {"kinect",
                                          {{"focal_px", model.focal_px},
                                           {"baseline_m", model.baseline_m},
                                           {"subpixel", model.subpixel},
                                           {"disparity_noise_px", model.disparity_noise_px},
                                           {"min_depth_m", model.min_depth_m},
                                           {"max_depth_m", model.max_depth_m}}}});
  }
  rig_json["frame"] = "x forward, y left, z up; origin on the floor";
  return rig_json;
}

}  // namespace

OraclePeopleRecord MakeOraclePeopleRecord(const SceneLayout& layout, const OracleImageRef& image,
                                          const Rigid3d& cam_from_world, double time_s,
                                          const InstanceMask& mask) {
  const MaskStats stats = ComputeMaskStats(mask);
  const int64_t num_pixels = static_cast<int64_t>(mask.NumPixels());
  OraclePeopleRecord record;
  record.person_pixel_share = static_cast<double>(stats.person_pixels) / num_pixels;
  record.num_people = CountVisiblePeople(stats, num_pixels);
  nlohmann::json line;
  line["timestamp_us"] = image.timestamp_us;
  line["sensor_id"] = image.sensor_id;
  if (!image.kapture_image.empty()) line["kapture_image"] = image.kapture_image;
  if (!image.tum_image.empty()) {
    line["tum_sequence"] = image.tum_sequence;
    line["tum_image"] = image.tum_image;
  }
  line["person_pixel_share"] = record.person_pixel_share;
  line["num_people"] = record.num_people;
  nlohmann::json people = nlohmann::json::array();
  const Eigen::Vector3d cam_center = ProjectionCenter(cam_from_world);
  for (const auto& [id, pixels] : stats.pixels) {
    const PersonSpec& person = layout.people[id - 1];
    const PersonState state = PersonStateAt(person, time_s);
    nlohmann::json entry;
    entry["id"] = id;
    entry["pixels"] = pixels;
    const auto& b = stats.bbox.at(id);
    entry["bbox"] = {b[0], b[1], b[2], b[3]};
    entry["position_world"] = Vec3Json(state.position);
    entry["velocity_world"] = Vec3Json(state.velocity);
    entry["distance_m"] =
        (state.position + Eigen::Vector3d(0, 0, 0.55 * person.height_m) - cam_center).norm();
    entry["height_m"] = person.height_m;
    entry["walking"] = person.walking;
    entry["role"] = person.role;
    people.push_back(entry);
  }
  line["people"] = people;
  record.line = line.dump() + "\n";
  return record;
}

nlohmann::json OracleSceneJson(const SynthOptions& options, const SynthCapturePlan& plan,
                               const SynthSummary& summary, const KinectOptions* tum_kinect) {
  const SceneLayout& layout = plan.layout;
  nlohmann::json scene_json;
  scene_json["world_up"] = {0.0, 0.0, 1.0};
  scene_json["units"] = "metres";
  scene_json["preset"] = options.preset;
  scene_json["seed"] = options.seed;
  scene_json["time_origin_us"] = kSynthTimeOriginUs;
  scene_json["duration_s"] = SynthSeconds(plan.frame_us.back());
  scene_json["fps"] = options.fps;
  scene_json["floor_bounds"] = {layout.floor_bounds[0], layout.floor_bounds[1],
                                layout.floor_bounds[2], layout.floor_bounds[3]};
  scene_json["ceiling_height_m"] = layout.ceiling_height_m;
  scene_json["boxes"] = BoxesJson(layout);
  scene_json["people"] = PeopleJson(layout);
  scene_json["rig"] = RigJson(plan);
  scene_json["crowd"] = {{"target_person_share", plan.target_person_share},
                         {"num_people", static_cast<int>(layout.people.size())},
                         {"num_candidates", static_cast<size_t>(plan.num_candidates)},
                         {"preview_person_share", plan.preview_person_share},
                         {"person_pixel_share", summary.person_pixel_share},
                         {"people_per_image", summary.people_per_image}};
  if (tum_kinect != nullptr) {
    const KinectOptions& kinect = *tum_kinect;
    scene_json["kinect"] = {
        {"focal_px", kinect.focal_px},       {"baseline_m", kinect.baseline_m},
        {"subpixel", kinect.subpixel},       {"min_depth_m", kinect.min_depth_m},
        {"max_depth_m", kinect.max_depth_m}, {"depth_factor", kinect.depth_factor}};
  }
  return scene_json;
}

}  // namespace dnd
