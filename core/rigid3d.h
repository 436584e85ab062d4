// Rigid transforms named by direction: `b_from_a` maps points in frame a to frame b.
//
// Examples: cam_from_world (COLMAP images.txt, kapture trajectories), sensor_from_rig (kapture
// rigs.txt), tp_from_t (camera at frame t into its neighbour t'). Never "extrinsic".
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace dnd {

// A rigid transform: unit quaternion rotation then translation, x_b = R * x_a + t.
struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  // Creates a transform from a quaternion in (w, x, y, z) order and a translation; the
  // quaternion is renormalised (readers call this).
  static Rigid3d FromWxyz(double qw, double qx, double qy, double qz, double tx, double ty,
                          double tz);

  // Returns the inverse transform (a_from_b for b_from_a).
  Rigid3d Inverse() const;

  // Returns the 3x4 matrix [R | t].
  Eigen::Matrix<double, 3, 4> ToMatrix3x4() const;

  // Applies the transform to a point.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation * point + translation;
  }
};

// Composes transforms: (c_from_b * b_from_a) = c_from_a.
Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a);

// Returns |1 - |q|| of a quaternion given in (w, x, y, z) order.
double QuaternionNormError(double qw, double qx, double qy, double qz);

// Largest quaternion norm error `validate` accepts.
inline constexpr double kMaxQuaternionNormError = 1e-5;

// Returns the centre of a camera (its position in the world) from cam_from_world.
Eigen::Vector3d ProjectionCenter(const Rigid3d& cam_from_world);

// Returns the relative pose of a neighbour: tp_from_t = cam_from_world[t'] * cam_from_world[t]^-1.
Rigid3d RelativePose(const Rigid3d& cam_from_world_t, const Rigid3d& cam_from_world_tp);

// Returns the rotation angle between two transforms' rotations, in degrees.
double RotationDifferenceDeg(const Rigid3d& a, const Rigid3d& b);

}  // namespace dnd
