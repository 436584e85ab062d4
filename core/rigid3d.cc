#include "core/rigid3d.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dnd {

Rigid3d Rigid3d::FromWxyz(double qw, double qx, double qy, double qz, double tx, double ty,
                          double tz) {
  Rigid3d out;
  out.rotation = Eigen::Quaterniond(qw, qx, qy, qz);
  const double norm = out.rotation.norm();
  Check(norm > 1e-12 && std::isfinite(norm), "quaternion (", qw, ", ", qx, ", ", qy, ", ", qz,
        ") has zero or invalid norm");
  out.rotation.coeffs() /= norm;
  out.translation = Eigen::Vector3d(tx, ty, tz);
  return out;
}

Rigid3d Rigid3d::Inverse() const {
  Rigid3d out;
  out.rotation = rotation.conjugate();
  out.translation = -(out.rotation * translation);
  return out;
}

Eigen::Matrix<double, 3, 4> Rigid3d::ToMatrix3x4() const {
  Eigen::Matrix<double, 3, 4> matrix;
  matrix.leftCols<3>() = rotation.toRotationMatrix();
  matrix.col(3) = translation;
  return matrix;
}

Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a) {
  Rigid3d c_from_a;
  c_from_a.rotation = (c_from_b.rotation * b_from_a.rotation).normalized();
  c_from_a.translation = c_from_b.translation + c_from_b.rotation * b_from_a.translation;
  return c_from_a;
}

double QuaternionNormError(double qw, double qx, double qy, double qz) {
  return std::abs(1.0 - std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz));
}

Eigen::Vector3d ProjectionCenter(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

Rigid3d RelativePose(const Rigid3d& cam_from_world_t, const Rigid3d& cam_from_world_tp) {
  return cam_from_world_tp * cam_from_world_t.Inverse();
}

double RotationDifferenceDeg(const Rigid3d& a, const Rigid3d& b) {
  const double dot = std::min(1.0, std::abs(a.rotation.dot(b.rotation)));
  return 2.0 * std::acos(dot) * 180.0 / M_PI;
}

}  // namespace dnd
