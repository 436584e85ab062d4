// Text forms shared by the generator's writers (kapture, TUM, oracle): numbers that read back
// exactly, TUM timestamps, kapture pose fields, and the capture's clock.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "core/rigid3d.h"

namespace dnd {

// Trajectory knots every 10 ms (100 Hz) and LiDAR sweeps of 0.1 s (10 Hz), microseconds.
inline constexpr int64_t kSynthTrajectoryStepUs = 10000;
inline constexpr int64_t kSynthSweepUs = 100000;

// Returns the shortest decimal text that reads back as exactly `value` ("0" for -0).
std::string ShortestDecimal(double value);

// Returns a TUM timestamp: seconds with 6 decimals ("1600000000.005000").
std::string TumTimestamp(int64_t timestamp_us);

// Returns "qw, qx, qy, qz, tx, ty, tz" of a pose as kapture writes it (qw >= 0).
std::string KapturePoseFields(const Rigid3d& pose);

// Returns the seconds of a time in microseconds after the capture's t = 0.
inline double SynthSeconds(int64_t relative_us) { return static_cast<double>(relative_us) / 1e6; }

// Returns [x, y, z] as a JSON array.
nlohmann::json Vec3Json(const Eigen::Vector3d& v);

}  // namespace dnd
