// Orientation noise for the sparse input (issue 14's orientation-noise experiment): a frame's
// pose rotated by a fixed angle about a random axis through its camera centre.
//
// The axis is uniform on the sphere, drawn from a std::mt19937_64 seeded with
// FNV-1a-64(frame id) XOR seed (three std::normal_distribution draws, normalised), so a frame
// gets the same axis for the same seed whatever the other frames are. The noisy pose is
// noise_from_cam * cam_from_world with noise_from_cam = AngleAxis(angle, axis) and no
// translation: the camera centre stays where it is and only the viewing direction turns.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>

#include "core/rigid3d.h"

namespace dnd {

// Returns the unit rotation axis (in camera coordinates) of frame `frame_id` under `seed`.
Eigen::Vector3d NoiseAxis(uint64_t seed, const std::string& frame_id);

// Returns cam_from_world turned by `angle_deg` degrees about `axis_cam` (camera coordinates,
// unit) through the camera centre.
Rigid3d RotateAboutCameraCentre(const Rigid3d& cam_from_world, const Eigen::Vector3d& axis_cam,
                                double angle_deg);

// Returns cam_from_world turned by `angle_deg` about NoiseAxis(seed, frame_id).
Rigid3d OrientationNoisePose(const Rigid3d& cam_from_world, double angle_deg, uint64_t seed,
                             const std::string& frame_id);

}  // namespace dnd
