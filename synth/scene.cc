#include "synth/scene.h"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/people.h"
#include "synth/random.h"
#include "synth/texture.h"
#include "util/error.h"
#include "util/parallel_for.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Face order of a box: +x, -x, +y, -y, +z, -z.
constexpr int kFaceAxis[6] = {0, 0, 1, 1, 2, 2};
constexpr double kFaceSign[6] = {1, -1, 1, -1, 1, -1};

void CheckDevice(RTCDevice device, const char* what) {
  const RTCError error = rtcGetDeviceError(device);
  Check(error == RTC_ERROR_NONE, "synth: Embree failed while ", what, " (error code ",
        static_cast<int>(error), ")");
}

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

struct SynthScene::EmbreeState {
  RTCDevice device = nullptr;
  RTCScene static_scene = nullptr;
  ~EmbreeState() {
    if (static_scene != nullptr) rtcReleaseScene(static_scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

struct SynthScene::Window {
  RTCScene scene = nullptr;
  double start_s = 0.0;
  ~Window() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

SynthScene::SynthScene(SceneLayout layout) : layout_(std::move(layout)), embree_(new EmbreeState) {
  for (size_t i = 0; i < layout_.people.size(); ++i) {
    Check(layout_.people[i].id >= 1 && layout_.people[i].id <= 65535, "synth: person ", i,
          " has instance id ", layout_.people[i].id, " (must be 1..65535)");
  }
  // One builder thread: the BVH (and thus tie-breaking between coplanar faces) is the same in
  // every run, whatever the number of rendering threads.
  embree_->device = rtcNewDevice("threads=1");
  Check(embree_->device != nullptr, "synth: cannot create an Embree device");
  embree_->static_scene = rtcNewScene(embree_->device);
  rtcSetSceneFlags(embree_->static_scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(embree_->static_scene, RTC_BUILD_QUALITY_HIGH);
  box_rotations_.reserve(layout_.boxes.size());
  if (!layout_.boxes.empty()) {
    // Large faces are split into tiles of at most kTileM so that the BVH stays tight.
    constexpr double kTileM = 2.0;
    std::vector<float> vertices;
    std::vector<unsigned> indices;
    for (size_t b = 0; b < layout_.boxes.size(); ++b) {
      const SceneBox& box = layout_.boxes[b];
      Check(box.size.minCoeff() > 0, "synth: box ", b, " (", box.kind, ") has a non-positive size");
      const Eigen::Matrix3d rotation =
          Eigen::AngleAxisd(box.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      box_rotations_.push_back(rotation);
      const Eigen::Vector3d half = box.size / 2;
      for (int face = 0; face < 6; ++face) {
        const int a = kFaceAxis[face];
        const int u_axis = (a + 1) % 3, v_axis = (a + 2) % 3;
        const int nu = std::max(1, static_cast<int>(std::ceil(box.size[u_axis] / kTileM)));
        const int nv = std::max(1, static_cast<int>(std::ceil(box.size[v_axis] / kTileM)));
        const unsigned base = static_cast<unsigned>(vertices.size() / 4);
        for (int j = 0; j <= nv; ++j) {
          for (int i = 0; i <= nu; ++i) {
            Eigen::Vector3d local;
            local[a] = kFaceSign[face] * half[a];
            local[u_axis] = (-1.0 + 2.0 * i / nu) * half[u_axis];
            local[v_axis] = (-1.0 + 2.0 * j / nv) * half[v_axis];
            const Eigen::Vector3d world = box.center + rotation * local;
            vertices.insert(vertices.end(),
                            {static_cast<float>(world.x()), static_cast<float>(world.y()),
                             static_cast<float>(world.z()), 0.f});
          }
        }
        for (int j = 0; j < nv; ++j) {
          for (int i = 0; i < nu; ++i) {
            const unsigned v00 = base + static_cast<unsigned>(j * (nu + 1) + i);
            const unsigned v10 = v00 + 1, v01 = v00 + static_cast<unsigned>(nu + 1), v11 = v01 + 1;
            indices.insert(indices.end(), {v00, v10, v11, v00, v11, v01});
            for (int k = 0; k < 2; ++k) {
              prim_box_.push_back(static_cast<int>(b));
              prim_face_.push_back(static_cast<uint8_t>(face));
            }
          }
        }
      }
    }
    RTCGeometry geometry = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vertex_buffer = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                4 * sizeof(float), vertices.size() / 4));
    std::copy(vertices.begin(), vertices.end(), vertex_buffer);
    unsigned* index_buffer = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), indices.size() / 3));
    std::copy(indices.begin(), indices.end(), index_buffer);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(embree_->static_scene, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(embree_->static_scene);
  CheckDevice(embree_->device, "building the static scene");
}

SynthScene::~SynthScene() {
  {
    std::lock_guard<std::mutex> lock(windows_mutex_);
    windows_.clear();
  }
  embree_.reset();
}

std::shared_ptr<const SynthScene::Window> SynthScene::GetSnapshot(double time_s) const {
  std::lock_guard<std::mutex> lock(windows_mutex_);
  for (const auto& snapshot : snapshots_) {
    if (snapshot->start_s == time_s) return snapshot;
  }
  auto window = std::make_shared<Window>();
  window->start_s = time_s;
  BuildPeople(window.get(), 1);
  snapshots_.push_back(window);
  if (snapshots_.size() > 8) snapshots_.erase(snapshots_.begin());
  return window;
}

std::shared_ptr<const SynthScene::Window> SynthScene::GetWindow(double time_s,
                                                                int64_t* index) const {
  const int64_t w = static_cast<int64_t>(std::floor(time_s / kWindowSeconds));
  *index = w;
  std::lock_guard<std::mutex> lock(windows_mutex_);
  auto it = windows_.find(w);
  if (it != windows_.end()) return it->second;
  auto window = std::make_shared<Window>();
  window->start_s = w * kWindowSeconds;
  BuildPeople(window.get(), kWindowTimeSteps);
  windows_[w] = window;
  return window;
}

void SynthScene::BuildPeople(Window* window, int time_steps) const {
  window->scene = rtcNewScene(embree_->device);
  rtcSetSceneFlags(window->scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(window->scene, RTC_BUILD_QUALITY_LOW);
  if (layout_.people.empty()) {
    rtcCommitScene(window->scene);
    return;
  }
  // All people in one mesh: triangle k belongs to person k / PersonMeshNumTriangles().
  const UnitSphereMesh& sphere = GetUnitSphereMesh();
  const int num_vertices = PersonMeshNumVertices();
  const int num_triangles = PersonMeshNumTriangles();
  const int sphere_vertices = static_cast<int>(sphere.vertices.size());
  const int sphere_triangles = static_cast<int>(sphere.triangles.size());
  const size_t num_people = layout_.people.size();
  RTCGeometry geometry = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_LOW);
  if (time_steps > 1) rtcSetGeometryTimeStepCount(geometry, static_cast<unsigned>(time_steps));
  for (int step = 0; step < time_steps; ++step) {
    float* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, step, RTC_FORMAT_FLOAT3,
                                4 * sizeof(float), num_vertices * num_people));
    const double t = time_steps > 1 ? window->start_s + kWindowSeconds * step / (time_steps - 1)
                                    : window->start_s;
    for (size_t p = 0; p < num_people; ++p) {
      PersonMeshVertices(layout_.people[p], t, vertices + 4 * p * num_vertices);
    }
  }
  unsigned* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), num_triangles * num_people));
  for (size_t p = 0; p < num_people; ++p) {
    for (int part = 0; part < kNumPersonParts; ++part) {
      for (int k = 0; k < sphere_triangles; ++k) {
        for (int c = 0; c < 3; ++c) {
          indices[3 * (p * num_triangles + part * sphere_triangles + k) + c] =
              sphere.triangles[k][c] +
              static_cast<unsigned>(p * num_vertices + part * sphere_vertices);
        }
      }
    }
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(window->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(window->scene);
  CheckDevice(embree_->device, "building the people of a time window");
}

void SynthScene::ReleaseWindowsBefore(double time_s) const {
  std::lock_guard<std::mutex> lock(windows_mutex_);
  for (auto it = windows_.begin(); it != windows_.end();) {
    if ((it->first + 1) * kWindowSeconds < time_s) {
      it = windows_.erase(it);
    } else {
      ++it;
    }
  }
  snapshots_.erase(std::remove_if(snapshots_.begin(), snapshots_.end(),
                                  [time_s](const std::shared_ptr<const Window>& snapshot) {
                                    return snapshot->start_s < time_s;
                                  }),
                   snapshots_.end());
}

void SynthScene::TraceMany(const Window* window, const float* ray_times, bool shared_time,
                           const Eigen::Vector3d* origins, bool shared_origin,
                           const Eigen::Vector3d* directions, int count, double max_distance_m,
                           RayHit* out) const {
  thread_local std::vector<RTCRayHit> rays;
  rays.resize(static_cast<size_t>(count));
  const float max_t = static_cast<float>(std::min(max_distance_m, 1e30));
  auto fill = [&](int i, float tfar) {
    RTCRayHit& ray_hit = rays[i];
    const Eigen::Vector3d& d = directions[i];
    const Eigen::Vector3d& origin = origins[shared_origin ? 0 : i];
    ray_hit.ray.org_x = static_cast<float>(origin.x());
    ray_hit.ray.org_y = static_cast<float>(origin.y());
    ray_hit.ray.org_z = static_cast<float>(origin.z());
    ray_hit.ray.dir_x = static_cast<float>(d.x());
    ray_hit.ray.dir_y = static_cast<float>(d.y());
    ray_hit.ray.dir_z = static_cast<float>(d.z());
    ray_hit.ray.tnear = 0.f;
    ray_hit.ray.tfar = tfar;
    ray_hit.ray.time = ray_times[shared_time ? 0 : i];
    ray_hit.ray.mask = 0xFFFFFFFFu;
    ray_hit.ray.id = static_cast<unsigned>(i);
    ray_hit.ray.flags = 0;
    ray_hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    ray_hit.hit.primID = RTC_INVALID_GEOMETRY_ID;
    ray_hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  };
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags =
      count > 1 ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  // Static scene first.
  for (int i = 0; i < count; ++i) fill(i, max_t);
  if (count == 1) {
    rtcIntersect1(embree_->static_scene, &context, &rays[0]);
  } else {
    rtcIntersect1M(embree_->static_scene, &context, rays.data(), static_cast<unsigned>(count),
                   sizeof(RTCRayHit));
  }
  thread_local std::vector<double> best;
  best.assign(static_cast<size_t>(count), std::numeric_limits<double>::infinity());
  for (int i = 0; i < count; ++i) {
    RayHit& hit = out[i];
    hit = RayHit();
    const RTCRayHit& ray_hit = rays[i];
    if (ray_hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
    const Eigen::Vector3d& d = directions[i];
    const Eigen::Vector3d& origin = origins[shared_origin ? 0 : i];
    const int box_index = prim_box_[ray_hit.hit.primID];
    const int face = prim_face_[ray_hit.hit.primID];
    const SceneBox& box = layout_.boxes[box_index];
    const Eigen::Matrix3d& rotation = box_rotations_[box_index];
    const int a = kFaceAxis[face];
    // Refine against the face plane in double precision.
    const double local_origin = rotation.col(a).dot(origin - box.center);
    const double local_direction = rotation.col(a).dot(d);
    double t = ray_hit.ray.tfar;
    if (std::abs(local_direction) > 1e-12) {
      const double refined = (kFaceSign[face] * box.size[a] / 2 - local_origin) / local_direction;
      if (std::abs(refined - t) <= 1e-4 * std::max(1.0, t)) t = refined;
    }
    if (t < max_distance_m) {
      best[i] = t;
      hit.hit = true;
      hit.distance_m = t;
      hit.box_index = box_index;
      hit.normal_world = rotation.col(a) * kFaceSign[face];
    }
  }
  if (window != nullptr) {
    for (int i = 0; i < count; ++i)
      fill(i, static_cast<float>(std::min(best[i], static_cast<double>(max_t))));
    if (count == 1) {
      rtcIntersect1(window->scene, &context, &rays[0]);
    } else {
      rtcIntersect1M(window->scene, &context, rays.data(), static_cast<unsigned>(count),
                     sizeof(RTCRayHit));
    }
    const int triangles_per_part = static_cast<int>(GetUnitSphereMesh().triangles.size());
    const int triangles_per_person = PersonMeshNumTriangles();
    for (int i = 0; i < count; ++i) {
      const RTCRayHit& ray_hit = rays[i];
      if (ray_hit.hit.geomID == RTC_INVALID_GEOMETRY_ID || !(ray_hit.ray.tfar < best[i])) continue;
      RayHit& hit = out[i];
      hit.hit = true;
      hit.distance_m = ray_hit.ray.tfar;
      hit.box_index = -1;
      const int person_index = static_cast<int>(ray_hit.hit.primID) / triangles_per_person;
      hit.person_id = layout_.people[person_index].id;
      hit.person_index = person_index;
      hit.part = (static_cast<int>(ray_hit.hit.primID) % triangles_per_person) / triangles_per_part;
      hit.normal_world = Eigen::Vector3d(ray_hit.hit.Ng_x, ray_hit.hit.Ng_y, ray_hit.hit.Ng_z);
      const double n = hit.normal_world.norm();
      hit.normal_world =
          n > 0 ? Eigen::Vector3d(hit.normal_world / n) : Eigen::Vector3d(-directions[i]);
    }
  }
  for (int i = 0; i < count; ++i) {
    RayHit& hit = out[i];
    if (!hit.hit) continue;
    hit.point_world = origins[shared_origin ? 0 : i] + directions[i] * hit.distance_m;
    if (hit.normal_world.dot(directions[i]) > 0) hit.normal_world = -hit.normal_world;
  }
}

RayHit SynthScene::Trace(const Window* window, float ray_time, const Eigen::Vector3d& origin,
                         const Eigen::Vector3d& d, double max_distance_m) const {
  RayHit out;
  TraceMany(window, &ray_time, true, &origin, true, &d, 1, max_distance_m, &out);
  return out;
}

RayHit SynthScene::CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                           double time_s, bool static_only, double max_distance_m) const {
  const double norm = direction.norm();
  Check(norm > 0 && std::isfinite(norm), "synth: CastRay needs a finite non-zero direction");
  const Eigen::Vector3d d = direction / norm;
  std::shared_ptr<const Window> window;
  float ray_time = 0.f;
  if (!static_only && !layout_.people.empty()) {
    int64_t index = 0;
    window = GetWindow(time_s, &index);
    ray_time =
        static_cast<float>(std::clamp((time_s - window->start_s) / kWindowSeconds, 0.0, 1.0));
  }
  return Trace(window.get(), ray_time, origin, d, max_distance_m);
}

void SynthScene::CastRays(const Eigen::Vector3d* origins, const Eigen::Vector3d* directions,
                          const double* times_s, int count, bool static_only, double max_distance_m,
                          RayHit* hits) const {
  thread_local std::vector<Eigen::Vector3d> unit;
  thread_local std::vector<float> ray_times;
  unit.resize(static_cast<size_t>(count));
  ray_times.assign(static_cast<size_t>(count), 0.f);
  for (int i = 0; i < count; ++i) {
    const double norm = directions[i].norm();
    Check(norm > 0 && std::isfinite(norm), "synth: CastRays needs finite non-zero directions");
    unit[i] = directions[i] / norm;
  }
  if (static_only || layout_.people.empty()) {
    TraceMany(nullptr, ray_times.data(), true, origins, false, unit.data(), count, max_distance_m,
              hits);
    return;
  }
  // Runs of rays in the same people window are traced together.
  int begin = 0;
  while (begin < count) {
    int64_t index = 0;
    const std::shared_ptr<const Window> window = GetWindow(times_s[begin], &index);
    int end = begin;
    while (end < count &&
           static_cast<int64_t>(std::floor(times_s[end] / kWindowSeconds)) == index) {
      ray_times[end] = static_cast<float>(
          std::clamp((times_s[end] - window->start_s) / kWindowSeconds, 0.0, 1.0));
      ++end;
    }
    if (end == begin) {  // a time on a window boundary rounding differently
      ray_times[end] = static_cast<float>(
          std::clamp((times_s[end] - window->start_s) / kWindowSeconds, 0.0, 1.0));
      ++end;
    }
    TraceMany(window.get(), ray_times.data() + begin, false, origins + begin, false,
              unit.data() + begin, end - begin, max_distance_m, hits + begin);
    begin = end;
  }
}

std::vector<int> SynthScene::PeopleAlongRay(const Eigen::Vector3d& origin,
                                            const Eigen::Vector3d& direction, double time_s) const {
  std::vector<int> people;
  if (layout_.people.empty()) return people;
  const Eigen::Vector3d d = direction.normalized();
  const RayHit wall = Trace(nullptr, 0.f, origin, d, 1e30);
  const double limit = wall.hit ? wall.distance_m : 1e30;
  int64_t index = 0;
  const std::shared_ptr<const Window> window = GetWindow(time_s, &index);
  const float ray_time =
      static_cast<float>(std::clamp((time_s - window->start_s) / kWindowSeconds, 0.0, 1.0));
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  float tnear = 0.f;
  for (int iteration = 0; iteration < 256; ++iteration) {
    RTCRayHit ray_hit;
    ray_hit.ray.org_x = static_cast<float>(origin.x());
    ray_hit.ray.org_y = static_cast<float>(origin.y());
    ray_hit.ray.org_z = static_cast<float>(origin.z());
    ray_hit.ray.dir_x = static_cast<float>(d.x());
    ray_hit.ray.dir_y = static_cast<float>(d.y());
    ray_hit.ray.dir_z = static_cast<float>(d.z());
    ray_hit.ray.tnear = tnear;
    ray_hit.ray.tfar = static_cast<float>(std::min(limit, 1e30));
    ray_hit.ray.time = ray_time;
    ray_hit.ray.mask = 0xFFFFFFFFu;
    ray_hit.ray.id = 0;
    ray_hit.ray.flags = 0;
    ray_hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    ray_hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(window->scene, &context, &ray_hit);
    if (ray_hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    const int person = static_cast<int>(ray_hit.hit.primID) / PersonMeshNumTriangles();
    if (std::find(people.begin(), people.end(), person) == people.end()) people.push_back(person);
    tnear = std::nextafter(ray_hit.ray.tfar, 1e30f);
  }
  std::sort(people.begin(), people.end());
  return people;
}

double SynthScene::DepthAtPixel(const Camera& camera, const Rigid3d& cam_from_world,
                                const Eigen::Vector2d& pixel, double time_s,
                                bool static_only) const {
  const Eigen::Vector2d normalized = camera.CamFromImg(pixel);
  const Eigen::Vector3d ray_cam = Eigen::Vector3d(normalized.x(), normalized.y(), 1).normalized();
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const RayHit hit =
      CastRay(world_from_cam.translation, world_from_cam.rotation * ray_cam, time_s, static_only);
  return hit.hit ? hit.distance_m * ray_cam.z() : 0.0;
}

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
