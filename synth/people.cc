#include "synth/people.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSphereLongitudes = 10;
constexpr int kSphereLatitudes = 6;

// Rotation that swings a downward limb forward (towards +x) by `angle` for angle > 0.
Eigen::Matrix3d Swing(double angle) {
  return Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

Eigen::Matrix3d RollX(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

Eigen::Matrix3d YawZ(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Position and direction on a polyline at arc length `s` in [0, length].
void PointOnPolyline(const std::vector<Eigen::Vector2d>& path, double s, Eigen::Vector2d* point,
                     Eigen::Vector2d* direction) {
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d segment = path[i + 1] - path[i];
    const double length = segment.norm();
    if (s <= length || i + 2 == path.size()) {
      const Eigen::Vector2d dir =
          length > 0 ? Eigen::Vector2d(segment / length) : Eigen::Vector2d(1, 0);
      *point = path[i] + dir * std::clamp(s, 0.0, length);
      *direction = dir;
      return;
    }
    s -= length;
  }
  *point = path.empty() ? Eigen::Vector2d::Zero() : path.front();
  *direction = Eigen::Vector2d(1, 0);
}

double PolylineLength(const std::vector<Eigen::Vector2d>& path) {
  double length = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i) length += (path[i + 1] - path[i]).norm();
  return length;
}

}  // namespace

PersonState PersonStateAt(const PersonSpec& person, double time_s) {
  PersonState state;
  const double length = PolylineLength(person.path);
  if (!person.walking || length <= 0) {
    state.position = Eigen::Vector3d(person.stand_xy.x(), person.stand_xy.y(), 0);
    state.yaw_rad = person.stand_yaw_rad;
    state.gait_phase_rad = person.gait_phase_rad;
    return state;
  }
  const double walked = person.path_offset_m + person.speed_mps * time_s;
  double m = std::fmod(walked, 2 * length);
  if (m < 0) m += 2 * length;
  Eigen::Vector2d point, direction;
  if (m <= length) {
    PointOnPolyline(person.path, m, &point, &direction);
  } else {
    PointOnPolyline(person.path, 2 * length - m, &point, &direction);
    direction = -direction;
  }
  state.position = Eigen::Vector3d(point.x(), point.y(), 0);
  state.yaw_rad = std::atan2(direction.y(), direction.x());
  state.velocity = Eigen::Vector3d(direction.x(), direction.y(), 0) * person.speed_mps;
  const double stride_m = 0.8 * person.height_m;
  state.gait_phase_rad = person.gait_phase_rad + 2 * kPi * walked / stride_m;
  return state;
}

std::array<PartEllipsoid, kNumPersonParts> PersonPartsAt(const PersonSpec& person, double time_s) {
  const PersonState state = PersonStateAt(person, time_s);
  const double h = person.height_m;
  const double b = person.build;
  const double phi = state.gait_phase_rad;
  const bool walking = person.walking;
  // Joint angles.
  double hip_left, hip_right, knee_left, knee_right, shoulder_left, shoulder_right, elbow_left,
      elbow_right, lean;
  if (walking) {
    const double s = std::sin(phi), c = std::cos(phi);
    hip_left = 0.42 * s;
    hip_right = -0.42 * s;
    knee_left = -0.05 - 0.65 * std::max(0.0, c);
    knee_right = -0.05 - 0.65 * std::max(0.0, -c);
    shoulder_left = -0.38 * s;
    shoulder_right = 0.38 * s;
    elbow_left = 0.25 + 0.2 * std::max(0.0, -s);
    elbow_right = 0.25 + 0.2 * std::max(0.0, s);
    lean = 0.05;
  } else {
    const double sway = std::sin(2 * kPi * 0.25 * time_s + phi);
    hip_left = 0.03 * sway;
    hip_right = 0.03 * sway;
    knee_left = knee_right = -0.03;
    shoulder_left = 0.05 + 0.06 * sway;
    shoulder_right = 0.05 - 0.06 * sway;
    elbow_left = 0.35 + 0.1 * sway;
    elbow_right = 0.3 - 0.1 * sway;
    lean = 0.02 * sway;
  }
  const double bob = walking ? 0.012 * h * (std::cos(2 * phi) - 1) * 0.5 : 0.0;

  std::array<PartEllipsoid, kNumPersonParts> parts;
  auto set = [&parts](int part, const Eigen::Vector3d& center, const Eigen::Matrix3d& rotation,
                      const Eigen::Vector3d& semi_axes) {
    parts[part].center = center;
    parts[part].rotation = rotation;
    parts[part].semi_axes = semi_axes;
  };
  const Eigen::Vector3d down(0, 0, -1);
  // Pelvis, torso, head (in the person frame, before yaw and translation).
  const Eigen::Matrix3d lean_rotation = Swing(-lean);  // lean forward: top towards +x
  const Eigen::Vector3d pelvis_center(0, 0, 0.52 * h + bob);
  set(kPartPelvis, pelvis_center, Eigen::Matrix3d::Identity(),
      Eigen::Vector3d(0.07 * h * b, 0.1 * h * b, 0.065 * h));
  const Eigen::Vector3d torso_base = pelvis_center + Eigen::Vector3d(0, 0, 0.03 * h);
  set(kPartTorso, torso_base + lean_rotation * Eigen::Vector3d(0, 0, 0.15 * h), lean_rotation,
      Eigen::Vector3d(0.072 * h * b, 0.112 * h * b, 0.155 * h));
  set(kPartHead, torso_base + lean_rotation * Eigen::Vector3d(0.005 * h, 0, 0.385 * h),
      lean_rotation, Eigen::Vector3d(0.058 * h, 0.05 * h, 0.068 * h));
  // Arms.
  const double upper_arm = 0.17 * h, lower_arm = 0.2 * h;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    const double shoulder = side == 0 ? shoulder_left : shoulder_right;
    const double elbow = side == 0 ? elbow_left : elbow_right;
    const Eigen::Vector3d joint =
        torso_base + lean_rotation * Eigen::Vector3d(0, sign * 0.132 * h * b, 0.27 * h);
    const Eigen::Matrix3d r1 = RollX(sign * 0.09) * Swing(shoulder);
    const Eigen::Matrix3d r2 = RollX(sign * 0.09) * Swing(shoulder + elbow);
    const Eigen::Vector3d elbow_point = joint + r1 * down * upper_arm;
    set(side == 0 ? kPartUpperArmLeft : kPartUpperArmRight, joint + r1 * down * (upper_arm / 2), r1,
        Eigen::Vector3d(0.025 * h * b, 0.025 * h * b, upper_arm / 2 + 0.01 * h));
    set(side == 0 ? kPartLowerArmLeft : kPartLowerArmRight,
        elbow_point + r2 * down * (lower_arm / 2), r2,
        Eigen::Vector3d(0.02 * h * b, 0.02 * h * b, lower_arm / 2 + 0.008 * h));
  }
  // Legs.
  const double upper_leg = 0.245 * h, lower_leg = 0.235 * h;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    const double hip = side == 0 ? hip_left : hip_right;
    const double knee = side == 0 ? knee_left : knee_right;
    const Eigen::Vector3d joint =
        pelvis_center + Eigen::Vector3d(0, sign * 0.06 * h * b, -0.01 * h);
    const Eigen::Matrix3d r1 = RollX(sign * 0.02) * Swing(hip);
    const Eigen::Matrix3d r2 = RollX(sign * 0.02) * Swing(hip + knee);
    const Eigen::Vector3d knee_point = joint + r1 * down * upper_leg;
    const Eigen::Vector3d ankle = knee_point + r2 * down * lower_leg;
    set(side == 0 ? kPartUpperLegLeft : kPartUpperLegRight, joint + r1 * down * (upper_leg / 2), r1,
        Eigen::Vector3d(0.045 * h * b, 0.045 * h * b, upper_leg / 2 + 0.015 * h));
    set(side == 0 ? kPartLowerLegLeft : kPartLowerLegRight,
        knee_point + r2 * down * (lower_leg / 2), r2,
        Eigen::Vector3d(0.032 * h * b, 0.032 * h * b, lower_leg / 2 + 0.01 * h));
    const Eigen::Matrix3d foot_pitch =
        Eigen::AngleAxisd(0.5 * (hip + knee), Eigen::Vector3d::UnitY()).toRotationMatrix();
    set(side == 0 ? kPartFootLeft : kPartFootRight,
        ankle + foot_pitch * Eigen::Vector3d(0.04 * h, 0, -0.005 * h), foot_pitch,
        Eigen::Vector3d(0.075 * h, 0.03 * h, 0.022 * h));
  }
  // To the world.
  const Eigen::Matrix3d world_rotation = YawZ(state.yaw_rad);
  for (PartEllipsoid& part : parts) {
    part.center = state.position + world_rotation * part.center;
    part.rotation = world_rotation * part.rotation;
  }
  return parts;
}

const UnitSphereMesh& GetUnitSphereMesh() {
  static const UnitSphereMesh mesh = [] {
    UnitSphereMesh out;
    out.vertices.emplace_back(0.f, 0.f, 1.f);
    for (int lat = 1; lat < kSphereLatitudes; ++lat) {
      const double theta = kPi * lat / kSphereLatitudes;
      for (int lon = 0; lon < kSphereLongitudes; ++lon) {
        const double p = 2 * kPi * lon / kSphereLongitudes;
        out.vertices.emplace_back(static_cast<float>(std::sin(theta) * std::cos(p)),
                                  static_cast<float>(std::sin(theta) * std::sin(p)),
                                  static_cast<float>(std::cos(theta)));
      }
    }
    out.vertices.emplace_back(0.f, 0.f, -1.f);
    const uint32_t bottom = static_cast<uint32_t>(out.vertices.size() - 1);
    auto ring = [](int lat, int lon) {
      return static_cast<uint32_t>(1 + (lat - 1) * kSphereLongitudes + lon % kSphereLongitudes);
    };
    for (int lon = 0; lon < kSphereLongitudes; ++lon) {
      out.triangles.push_back({0, ring(1, lon), ring(1, lon + 1)});
    }
    for (int lat = 1; lat + 1 < kSphereLatitudes; ++lat) {
      for (int lon = 0; lon < kSphereLongitudes; ++lon) {
        out.triangles.push_back({ring(lat, lon), ring(lat + 1, lon), ring(lat + 1, lon + 1)});
        out.triangles.push_back({ring(lat, lon), ring(lat + 1, lon + 1), ring(lat, lon + 1)});
      }
    }
    for (int lon = 0; lon < kSphereLongitudes; ++lon) {
      out.triangles.push_back(
          {ring(kSphereLatitudes - 1, lon + 1), ring(kSphereLatitudes - 1, lon), bottom});
    }
    return out;
  }();
  return mesh;
}

int PersonMeshNumVertices() {
  return kNumPersonParts * static_cast<int>(GetUnitSphereMesh().vertices.size());
}

int PersonMeshNumTriangles() {
  return kNumPersonParts * static_cast<int>(GetUnitSphereMesh().triangles.size());
}

void PersonMeshVertices(const PersonSpec& person, double time_s, float* xyzw) {
  const UnitSphereMesh& sphere = GetUnitSphereMesh();
  const std::array<PartEllipsoid, kNumPersonParts> parts = PersonPartsAt(person, time_s);
  size_t k = 0;
  for (const PartEllipsoid& part : parts) {
    const Eigen::Matrix3d m = part.rotation * part.semi_axes.asDiagonal();
    for (const Eigen::Vector3f& v : sphere.vertices) {
      const Eigen::Vector3d p = part.center + m * v.cast<double>();
      xyzw[4 * k + 0] = static_cast<float>(p.x());
      xyzw[4 * k + 1] = static_cast<float>(p.y());
      xyzw[4 * k + 2] = static_cast<float>(p.z());
      xyzw[4 * k + 3] = 0.f;
      ++k;
    }
  }
}

}  // namespace dnd
