#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "synth/people.h"
#include "synth/random.h"
#include "synth/scene.h"
#include "synth/scene_embree.h"
#include "synth/texture.h"
#include "util/error.h"
#include "util/parallel_for.h"

// SynthScene's rendering: shading of hits, colour / depth / mask images, and pixel rays.

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

float GammaEncode(float linear) {
  static const std::vector<float> table = [] {
    std::vector<float> out(4097);
    for (int i = 0; i <= 4096; ++i) out[i] = 255.0f * std::pow(i / 4096.0f, 1.0f / 2.2f);
    return out;
  }();
  const float c = std::min(1.0f, std::max(0.0f, linear));
  return table[static_cast<int>(c * 4096.0f + 0.5f)];
}

}  // namespace

DepthMap SynthScene::RenderDepth(const Camera& camera, const Rigid3d& cam_from_world, double time_s,
                                 bool include_people, int num_threads) const {
  RenderSettings settings;
  settings.include_people = include_people;
  settings.rgb = false;
  settings.num_threads = num_threads;
  RenderOutput output;
  Render(camera, cam_from_world, time_s, settings, &output);
  return std::move(output.depth);
}

Eigen::Vector3f SynthScene::Shade(const RayHit& hit, const Eigen::Vector3d& direction,
                                  double time_s, double footprint_m, Eigen::Vector3f* albedo_out,
                                  bool* glossy_out) const {
  Eigen::Vector3f albedo(0.5f, 0.5f, 0.5f);
  bool glossy = false;
  bool emissive = false;
  if (hit.box_index >= 0) {
    const SceneBox& box = layout_.boxes[hit.box_index];
    const Eigen::Matrix3d& rotation = box_rotations_[hit.box_index];
    const Eigen::Vector3d local = rotation.transpose() * (hit.point_world - box.center);
    const Eigen::Vector3d normal_local = rotation.transpose() * hit.normal_world;
    int a = 0;
    normal_local.cwiseAbs().maxCoeff(&a);
    SurfaceCoords coords;
    coords.footprint_m = footprint_m;
    if (a == 2) {
      coords.u = local.x();
      coords.v = local.y();
      coords.u_size = box.size.x();
      coords.v_size = box.size.y();
      coords.horizontal = true;
    } else {
      const int u_axis = a == 0 ? 1 : 0;
      // u runs to the right when looking at the face from outside.
      const double sign =
          (a == 0 ? (normal_local.x() > 0 ? 1.0 : -1.0) : (normal_local.y() > 0 ? -1.0 : 1.0));
      coords.u = sign * local[u_axis];
      coords.v = local.z();
      coords.u_size = box.size[u_axis];
      coords.v_size = box.size.z();
    }
    // Shift the coordinates per box so equal materials on different boxes differ, except
    // for continuous surfaces (floor, tiles, ceiling) whose patterns are world-aligned.
    const MaterialKind kind = box.material.kind;
    if (kind == MaterialKind::kTiles || kind == MaterialKind::kCeiling ||
        kind == MaterialKind::kNoise) {
      const Eigen::Vector3d world = hit.point_world;
      if (a == 2) {
        coords.u = world.x();
        coords.v = world.y();
      } else {
        const Eigen::Vector3d u_dir = rotation.col(a == 0 ? 1 : 0);
        coords.u = world.dot(u_dir);
        coords.v = world.z();
      }
    }
    albedo = MaterialAlbedo(box.material, coords);
    glossy = kind == MaterialKind::kGlossy;
    emissive = kind == MaterialKind::kCeiling && albedo.minCoeff() > 0.96f;
  } else if (hit.person_id > 0) {
    const PersonSpec* person = nullptr;
    if (hit.person_index >= 0 && hit.person_index < static_cast<int>(layout_.people.size())) {
      person = &layout_.people[hit.person_index];
    }
    if (person != nullptr) {
      const PersonState state = PersonStateAt(*person, time_s);
      const Eigen::Matrix3d world_from_person =
          Eigen::AngleAxisd(state.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d local =
          world_from_person.transpose() * (hit.point_world - state.position);
      albedo = PersonAlbedo(*person, hit.part, local, footprint_m);
    }
  }
  if (albedo_out != nullptr) *albedo_out = albedo;
  if (glossy_out != nullptr) *glossy_out = glossy;
  if (emissive) return albedo;
  const Eigen::Vector3d light = Eigen::Vector3d(0.25, 0.35, 1.0).normalized();
  const double diffuse = 0.62 + 0.38 * std::max(0.0, hit.normal_world.dot(light));
  const double lamps = 0.88 + 0.12 * std::cos(2 * kPi * hit.point_world.x() / 8.0);
  Eigen::Vector3f color = albedo * static_cast<float>(diffuse * lamps);
  if (glossy) {
    const Eigen::Vector3d r = direction - 2 * direction.dot(hit.normal_world) * hit.normal_world;
    const float environment = ValueNoise(std::atan2(r.y(), r.x()) * 4.0, r.z() * 5.0, 77u) * 0.35f;
    const double specular = std::pow(std::max(0.0, r.dot(light)), 40.0) * 0.8;
    color = 0.6f * color + Eigen::Vector3f::Constant(environment + static_cast<float>(specular));
  }
  return color;
}

void SynthScene::Render(const Camera& camera, const Rigid3d& cam_from_world, double time_s,
                        const RenderSettings& settings, RenderOutput* output) const {
  const std::string problem = camera.Validate();
  Check(problem.empty(), "synth: cannot render: ", problem);
  const std::shared_ptr<const PixelRays> rays_ptr = RaysFor(camera);
  const PixelRays& rays = *rays_ptr;
  const int width = camera.width, height = camera.height;
  output->depth = DepthMap(width, height, 1, 0.f);
  output->mask = InstanceMask(width, height, 1, 0);
  output->rgb = settings.rgb ? RgbImage(width, height, 3, 0) : RgbImage();
  if (settings.surface_flags) {
    output->albedo_luma = Image<float>(width, height, 1, 0.f);
    output->glossy = Image<uint8_t>(width, height, 1, 0);
    output->incidence_cos = Image<float>(width, height, 1, 0.f);
  } else {
    output->albedo_luma = Image<float>();
    output->glossy = Image<uint8_t>();
    output->incidence_cos = Image<float>();
  }
  std::shared_ptr<const Window> window;
  float ray_time = 0.f;
  if (settings.include_people && !layout_.people.empty()) window = GetSnapshot(time_s);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Matrix3d rotation = world_from_cam.rotation.toRotationMatrix();
  const Eigen::Vector3d origin = world_from_cam.translation;
  const double pixel_angle = 1.0 / std::max(camera.FocalX(), camera.FocalY());
  ParallelFor(static_cast<size_t>(height), settings.num_threads, [&](size_t row) {
    const int y = static_cast<int>(row);
    thread_local std::vector<Eigen::Vector3d> directions;
    thread_local std::vector<RayHit> hits;
    directions.resize(static_cast<size_t>(width));
    hits.resize(static_cast<size_t>(width));
    for (int x = 0; x < width; ++x) {
      directions[x] = rotation * rays.directions[static_cast<size_t>(y) * width + x].cast<double>();
    }
    TraceMany(window.get(), &ray_time, true, &origin, true, directions.data(), width, 1e30,
              hits.data());
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const Eigen::Vector3d ray_cam = rays.directions[i].cast<double>();
      const Eigen::Vector3d& d = directions[x];
      const RayHit& hit = hits[x];
      if (!hit.hit) continue;
      output->depth.data[i] = static_cast<float>(hit.distance_m * ray_cam.z());
      output->mask.data[i] = static_cast<uint16_t>(hit.person_id);
      if (!settings.rgb && !settings.surface_flags) continue;
      const double cos_incidence = std::abs(hit.normal_world.dot(d));
      const double footprint = hit.distance_m * pixel_angle / std::max(0.25, cos_incidence);
      Eigen::Vector3f albedo;
      bool glossy = false;
      const Eigen::Vector3f color = Shade(hit, d, time_s, footprint, &albedo, &glossy);
      if (settings.surface_flags) {
        output->albedo_luma.data[i] =
            0.2126f * albedo.x() + 0.7152f * albedo.y() + 0.0722f * albedo.z();
        output->glossy.data[i] = glossy ? 1 : 0;
        output->incidence_cos.data[i] = static_cast<float>(cos_incidence);
      }
      if (settings.rgb) {
        const uint64_t pixel_hash =
            Hash3(settings.noise_seed, static_cast<uint64_t>(y), static_cast<uint64_t>(x));
        for (int c = 0; c < 3; ++c) {
          float value = GammaEncode(color[c]);
          if (settings.rgb_noise_sigma > 0) {
            // Approximately normal: the sum of four uniforms, scaled to unit variance.
            const uint64_t h = SplitMix64(pixel_hash + static_cast<uint64_t>(c));
            const double sum =
                static_cast<double>(h & 0xFFFF) + static_cast<double>((h >> 16) & 0xFFFF) +
                static_cast<double>((h >> 32) & 0xFFFF) + static_cast<double>(h >> 48);
            const double normal = (sum / 65536.0 - 2.0) * 1.7320508075688772;
            value += static_cast<float>(settings.rgb_noise_sigma * normal);
          }
          output->rgb.data[3 * i + c] =
              static_cast<uint8_t>(std::min(255.0f, std::max(0.0f, value + 0.5f)));
        }
      }
    }
  });
}

std::shared_ptr<const PixelRays> SynthScene::RaysFor(const Camera& camera) const {
  std::lock_guard<std::mutex> lock(rays_mutex_);
  for (const auto& entry : rays_cache_) {
    if (entry.first == camera) return entry.second;
  }
  auto rays = std::make_shared<const PixelRays>(PixelRays::ForCamera(camera));
  if (rays_cache_.size() >= 8) rays_cache_.erase(rays_cache_.begin());
  rays_cache_.emplace_back(camera, rays);
  return rays;
}

PixelRays PixelRays::ForCamera(const Camera& camera) {
  PixelRays rays;
  rays.width = camera.width;
  rays.height = camera.height;
  rays.directions.resize(static_cast<size_t>(camera.width) * camera.height);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d n = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      rays.directions[static_cast<size_t>(y) * camera.width + x] =
          Eigen::Vector3d(n.x(), n.y(), 1).normalized().cast<float>();
    }
  }
  return rays;
}

}  // namespace dnd
