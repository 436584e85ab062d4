// Articulated people: the pose of every body part of a PersonSpec at a time, and the
// triangle meshes (one ellipsoid per part) the renderer ray-casts.
//
// Person frame: origin on the floor between the feet, x forward (walking direction), y left,
// z up. Joint angles swing with the gait phase (legs and arms in opposition, knees flexing in
// the swing phase), so the motion is non-rigid.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "synth/scene_layout.h"

namespace dnd {

// Body parts, in mesh order.
enum PersonPart {
  kPartPelvis = 0,
  kPartTorso,
  kPartHead,
  kPartUpperArmLeft,
  kPartLowerArmLeft,
  kPartUpperArmRight,
  kPartLowerArmRight,
  kPartUpperLegLeft,
  kPartLowerLegLeft,
  kPartUpperLegRight,
  kPartLowerLegRight,
  kPartFootLeft,
  kPartFootRight,
  kNumPersonParts
};

// Where a person is at one time.
struct PersonState {
  // Floor point between the feet, world frame.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // Heading about world z, radians (person x axis).
  double yaw_rad = 0.0;
  // Velocity of `position`, m/s.
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  // Gait phase, radians.
  double gait_phase_rad = 0.0;
};

// One body part: an ellipsoid with its centre, orientation and semi-axes in the world.
struct PartEllipsoid {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Ones();
};

// Returns the person's state at `time_s` (path following, ping-pong at the path's ends).
PersonState PersonStateAt(const PersonSpec& person, double time_s);

// Returns every part's ellipsoid in the world at `time_s`.
std::array<PartEllipsoid, kNumPersonParts> PersonPartsAt(const PersonSpec& person, double time_s);

// The unit-sphere mesh every part is made of.
struct UnitSphereMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
};

// Returns the shared unit-sphere mesh (built once).
const UnitSphereMesh& GetUnitSphereMesh();

// Writes the world positions of all vertices of the person's mesh at `time_s` to `xyz` as
// float triples with a fourth padding float (Embree's layout): kNumPersonParts * sphere
// vertices entries.
void PersonMeshVertices(const PersonSpec& person, double time_s, float* xyzw);

// Returns the number of vertices / triangles of one person's mesh.
int PersonMeshNumVertices();
int PersonMeshNumTriangles();

}  // namespace dnd
