// Readers of the TUM RGB-D benchmark's sequence files.
//
// rgb.txt, depth.txt: one "timestamp filename" per line, e.g. "1305031102.175304
// rgb/1305031102.175304.png";
//   timestamps are decimal seconds (4 to 6 decimals), parsed exactly to int64 nanoseconds;
//   lines starting with '#' and blank lines are comments.
// groundtruth.txt: "timestamp tx ty tz qx qy qz qw": the colour camera's pose in the mocap world
//   (world_from_cam), quaternion scalar LAST; the mocap world is z-up.
// Depth PNGs: 16-bit unsigned, depth_m = value / 5000, 0 = no value; registered to the colour
//   camera by the benchmark.
// Timestamps must be strictly increasing in rgb.txt and depth.txt (unsorted or duplicate:
// dnd::Error naming file and line); groundtruth.txt must be sorted, and its rows that repeat a
// timestamp are dropped and counted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"

namespace dnd {

// Values per metre of TUM depth PNGs.
inline constexpr double kTumDepthScale = 5000.0;

// One line of rgb.txt or depth.txt.
struct TumListEntry {
  int64_t timestamp_ns = 0;
  // Path relative to the sequence folder.
  std::string path;
  // 1-based line number in the file.
  int line = 0;
};

// One line of groundtruth.txt.
struct TumPoseEntry {
  int64_t timestamp_ns = 0;
  Rigid3d world_from_cam;
  int line = 0;
};

// Reads rgb.txt or depth.txt; throws dnd::Error naming file and line for malformed lines,
// unsorted or duplicate timestamps.
std::vector<TumListEntry> ReadTumFileList(const std::filesystem::path& path);

// Reads groundtruth.txt (world_from_cam, quaternion scalar last); throws dnd::Error naming file
// and line for malformed lines, non-unit quaternions (|1 - |q|| > 1e-3) and unsorted
// timestamps. Rows that repeat the previous row's timestamp (real files have a few, the
// times being rounded to 0.1 ms) are dropped and counted in `num_duplicates` (may be null);
// the first row of a timestamp is kept.
std::vector<TumPoseEntry> ReadTumGroundtruth(const std::filesystem::path& path,
                                             int64_t* num_duplicates = nullptr);

// Options of AssociateTimestamps() (the benchmark's associate.py).
struct TumAssociationOptions {
  // Pairs must differ by less than this (associate.py's --max_difference, 0.02 s).
  int64_t max_difference_ns = 20'000'000;
  // Added to the second list's timestamps before comparing (associate.py's --offset).
  int64_t offset_ns = 0;
};

// Associates two timestamp lists one to one as associate.py does: all pairs with
// |a - (b + offset)| < max_difference are sorted by (difference, a, b) and taken greedily when
// neither side is used yet. Returns (index in first, index in second) sorted by the first.
std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<int64_t>& first,
                                                           const std::vector<int64_t>& second,
                                                           const TumAssociationOptions& options);

// A published TUM calibration: the colour camera and its OpenCV distortion (k1 k2 p1 p2 k3).
struct TumCalibration {
  // "fr1", "fr2" or "fr3".
  std::string name;
  // PINHOLE in COLMAP's pixel convention (published cx, cy + 0.5).
  Camera camera;
  // k1, k2, p1, p2, k3 (all zero for fr3, whose images are already undistorted).
  std::vector<double> distortion;
  // True when any distortion coefficient is non-zero.
  bool HasDistortion() const;
};

// Returns the published calibration of the sequence whose folder name contains "freiburg1",
// "freiburg2" or "freiburg3" (or "fr1", "fr2", "fr3"); throws dnd::Error otherwise (pass a
// calibration file instead).
TumCalibration TumPublishedCalibration(const std::string& sequence_name);

// Reads a TUM depth PNG (16-bit, / 5000) as metres; throws dnd::Error naming the file when it is
// missing, not 16-bit or not 1-channel.
DepthMap ReadTumDepth(const std::filesystem::path& path);

}  // namespace dnd
