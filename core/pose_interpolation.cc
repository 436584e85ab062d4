#include "core/pose_interpolation.h"

#include <algorithm>
#include <cmath>

namespace dnd {

Eigen::Quaterniond SlerpShortestArc(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b,
                                    double alpha) {
  Eigen::Vector4d qa = a.coeffs();
  Eigen::Vector4d qb = b.coeffs();
  double dot = qa.dot(qb);
  if (dot < 0) {
    qb = -qb;
    dot = -dot;
  }
  Eigen::Vector4d out;
  if (dot > 1.0 - 1e-12) {
    out = qa + alpha * (qb - qa);
  } else {
    const double theta = std::acos(std::min(1.0, dot));
    const double sin_theta = std::sin(theta);
    out = (std::sin((1 - alpha) * theta) / sin_theta) * qa +
          (std::sin(alpha * theta) / sin_theta) * qb;
  }
  out.normalize();
  Eigen::Quaterniond q;
  q.coeffs() = out;
  return q;
}

Rigid3d InterpolateWorldFromDevice(const Rigid3d& world_from_a, const Rigid3d& world_from_b,
                                   double alpha) {
  Rigid3d out;
  out.rotation = SlerpShortestArc(world_from_a.rotation, world_from_b.rotation, alpha);
  out.translation = (1 - alpha) * world_from_a.translation + alpha * world_from_b.translation;
  return out;
}

Rigid3d InterpolateDeviceFromWorld(const Rigid3d& device_from_world_a,
                                   const Rigid3d& device_from_world_b, double alpha) {
  return InterpolateWorldFromDevice(device_from_world_a.Inverse(), device_from_world_b.Inverse(),
                                    alpha)
      .Inverse();
}

void PoseTimeline::Add(int64_t timestamp_ns, const Rigid3d& device_from_world) {
  if (!entries_.empty() && timestamp_ns < entries_.back().timestamp_ns) sorted_ = false;
  entries_.push_back({timestamp_ns, device_from_world});
}

void PoseTimeline::SortIfNeeded() const {
  if (sorted_) return;
  std::stable_sort(entries_.begin(), entries_.end(),
                   [](const Entry& a, const Entry& b) { return a.timestamp_ns < b.timestamp_ns; });
  sorted_ = true;
}

int64_t PoseTimeline::first_timestamp_ns() const {
  SortIfNeeded();
  return entries_.front().timestamp_ns;
}

int64_t PoseTimeline::last_timestamp_ns() const {
  SortIfNeeded();
  return entries_.back().timestamp_ns;
}

std::optional<Rigid3d> PoseTimeline::Interpolate(int64_t timestamp_ns, int64_t max_gap_ns) const {
  SortIfNeeded();
  if (entries_.empty()) return std::nullopt;
  const auto upper =
      std::lower_bound(entries_.begin(), entries_.end(), timestamp_ns,
                       [](const Entry& entry, int64_t t) { return entry.timestamp_ns < t; });
  if (upper != entries_.end() && upper->timestamp_ns == timestamp_ns) {
    return upper->device_from_world;
  }
  if (upper == entries_.begin() || upper == entries_.end()) return std::nullopt;
  const Entry& before = *(upper - 1);
  const Entry& after = *upper;
  const int64_t gap = after.timestamp_ns - before.timestamp_ns;
  if (gap > max_gap_ns) return std::nullopt;
  const double alpha = static_cast<double>(timestamp_ns - before.timestamp_ns) / gap;
  return InterpolateDeviceFromWorld(before.device_from_world, after.device_from_world, alpha);
}

}  // namespace dnd
