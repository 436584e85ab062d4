#include "synth/capture_text.h"

#include <Eigen/Geometry>

#include <cinttypes>
#include <cstdio>
#include <cstdlib>

#include "util/error.h"

namespace dnd {

std::string ShortestDecimal(double value) {
  if (value == 0) return "0";
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string TumTimestamp(int64_t timestamp_us) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%" PRId64 ".%06" PRId64, timestamp_us / 1000000,
                timestamp_us % 1000000);
  return buffer;
}

std::string KapturePoseFields(const Rigid3d& pose) {
  Eigen::Quaterniond q = pose.rotation;
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const auto num = ShortestDecimal;
  return StrCat(num(q.w()), ", ", num(q.x()), ", ", num(q.y()), ", ", num(q.z()), ", ",
                num(pose.translation.x()), ", ", num(pose.translation.y()), ", ",
                num(pose.translation.z()));
}

nlohmann::json Vec3Json(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

}  // namespace dnd
