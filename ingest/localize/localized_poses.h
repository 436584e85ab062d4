// LOC/poses.jsonl of `dnd localize`: one JSON object per query frame, in the split's order.
//
//   id              string, the query's frame id in the split
//   status          "ok" | "failed" (failed: no pose; cam_from_world is null)
//   cam_from_world  {qw, qx, qy, qz, tx, ty, tz} (metres, the map's world) or null
//   inliers         int, 2D-3D inliers of the accepted pose (0 when failed)
//   retrieved       [frame id, ...] the map images retrieved for the query, best first
//   seconds         float, wall time spent on this query (the COLMAP method shares its steps'
//                   time equally among the queries)
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3d.h"

namespace dnd {

// One line of poses.jsonl.
struct LocalizedPose {
  std::string id;
  // Empty when the query failed to localize.
  std::optional<Rigid3d> cam_from_world;
  int64_t inliers = 0;
  std::vector<std::string> retrieved;
  double seconds = 0;

  // Returns whether the query got a pose.
  bool ok() const { return cam_from_world.has_value(); }
};

// Writes `poses` to `path` atomically.
void WriteLocalizedPoses(const std::filesystem::path& path,
                         const std::vector<LocalizedPose>& poses);

// Reads poses.jsonl; throws dnd::Error "path:line: ..." for malformed lines, an unknown status
// or a repeated id.
std::vector<LocalizedPose> ReadLocalizedPoses(const std::filesystem::path& path);

}  // namespace dnd
