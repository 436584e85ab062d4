// Interpolation of device poses at a timestamp.
//
// The device's pose in the world (world_from_device) is interpolated: its centre linearly and
// its rotation by slerp along the shorter arc (the sign of one quaternion is flipped when their
// dot product is negative, so q and -q rows, as in real kapture files, interpolate correctly).
// Interpolating the centre rather than cam_from_world's translation keeps a camera that rotates
// in place at a fixed position.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/rigid3d.h"

namespace dnd {

// Spherical linear interpolation from `a` (alpha = 0) to `b` (alpha = 1) on the shorter arc.
Eigen::Quaterniond SlerpShortestArc(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b,
                                    double alpha);

// Interpolates world_from_device between two poses at `alpha` in [0, 1].
Rigid3d InterpolateWorldFromDevice(const Rigid3d& world_from_a, const Rigid3d& world_from_b,
                                   double alpha);

// Interpolates device_from_world (kapture / COLMAP direction) between two poses by
// interpolating world_from_device as described above.
Rigid3d InterpolateDeviceFromWorld(const Rigid3d& device_from_world_a,
                                   const Rigid3d& device_from_world_b, double alpha);

// A time-ordered trajectory of one device (device_from_world at timestamps in ns).
class PoseTimeline {
 public:
  // Adds a pose; timestamps may come in any order (sorted on first query).
  void Add(int64_t timestamp_ns, const Rigid3d& device_from_world);

  // Returns device_from_world at `timestamp_ns`: exact rows directly; otherwise interpolated
  // between the bracketing rows when they are at most `max_gap_ns` apart; nullopt outside the
  // covered time or across a larger gap.
  std::optional<Rigid3d> Interpolate(int64_t timestamp_ns, int64_t max_gap_ns) const;

  // Returns the number of poses.
  size_t size() const { return entries_.size(); }
  // Returns true when no pose was added.
  bool empty() const { return entries_.empty(); }
  // Returns the first and last timestamps (requires !empty()).
  int64_t first_timestamp_ns() const;
  int64_t last_timestamp_ns() const;

 private:
  void SortIfNeeded() const;
  struct Entry {
    int64_t timestamp_ns;
    Rigid3d device_from_world;
  };
  mutable std::vector<Entry> entries_;
  mutable bool sorted_ = true;
};

}  // namespace dnd
