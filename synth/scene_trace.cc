#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/people.h"
#include "synth/scene.h"
#include "synth/scene_embree.h"
#include "util/error.h"

// SynthScene's ray tracing: rays against the static boxes (refined in double precision), then
// against the people of their time window.

namespace dnd {

namespace {

// Fills an Embree ray from `origin` along the unit direction `d` over [tnear, tfar] at
// `ray_time` (window-relative), with no hit yet.
void SetRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& d, float tnear, float tfar,
            float ray_time, unsigned id, RTCRayHit* ray_hit) {
  ray_hit->ray.org_x = static_cast<float>(origin.x());
  ray_hit->ray.org_y = static_cast<float>(origin.y());
  ray_hit->ray.org_z = static_cast<float>(origin.z());
  ray_hit->ray.dir_x = static_cast<float>(d.x());
  ray_hit->ray.dir_y = static_cast<float>(d.y());
  ray_hit->ray.dir_z = static_cast<float>(d.z());
  ray_hit->ray.tnear = tnear;
  ray_hit->ray.tfar = tfar;
  ray_hit->ray.time = ray_time;
  ray_hit->ray.mask = 0xFFFFFFFFu;
  ray_hit->ray.id = id;
  ray_hit->ray.flags = 0;
  ray_hit->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  ray_hit->hit.primID = RTC_INVALID_GEOMETRY_ID;
  ray_hit->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

void SynthScene::TraceMany(const Window* window, const float* ray_times, bool shared_time,
                           const Eigen::Vector3d* origins, bool shared_origin,
                           const Eigen::Vector3d* directions, int count, double max_distance_m,
                           RayHit* out) const {
  thread_local std::vector<RTCRayHit> rays;
  rays.resize(static_cast<size_t>(count));
  const float max_t = static_cast<float>(std::min(max_distance_m, 1e30));
  auto fill = [&](int i, float tfar) {
    SetRay(origins[shared_origin ? 0 : i], directions[i], 0.f, tfar, ray_times[shared_time ? 0 : i],
           static_cast<unsigned>(i), &rays[i]);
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
    const int a = kBoxFaceAxis[face];
    // Refine against the face plane in double precision.
    const double local_origin = rotation.col(a).dot(origin - box.center);
    const double local_direction = rotation.col(a).dot(d);
    double t = ray_hit.ray.tfar;
    if (std::abs(local_direction) > 1e-12) {
      const double refined =
          (kBoxFaceSign[face] * box.size[a] / 2 - local_origin) / local_direction;
      if (std::abs(refined - t) <= 1e-4 * std::max(1.0, t)) t = refined;
    }
    if (t < max_distance_m) {
      best[i] = t;
      hit.hit = true;
      hit.distance_m = t;
      hit.box_index = box_index;
      hit.normal_world = rotation.col(a) * kBoxFaceSign[face];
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
    SetRay(origin, d, tnear, static_cast<float>(std::min(limit, 1e30)), ray_time, 0, &ray_hit);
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

}  // namespace dnd
