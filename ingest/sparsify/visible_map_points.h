// Which points of a map (a COLMAP model) a view that is not in the map sees: the rule of
// `dnd sparsify --from-model`.
//
// A query has no track in the map, so its points are chosen by visibility:
//   1. the map is the split's COLMAP model without the points that any map image observes on its
//      person mask and without the weak ones (track shorter than 3 images or largest
//      triangulation angle under 2 degrees), as the kapture ingest drops them
//      (FilterMapPoints);
//   2. the support images are the query's retrieved map images (poses.jsonl `retrieved`), or,
//      without a retrieval, the K map images nearest to the frame's known pose
//      (NearestMapImages);
//   3. the candidates are the points the support images observe (PointsSeenBy);
//   4. they are projected with the chosen pose through a z-buffer with 2 px discs (a point is
//      kept only when no nearer disc covers it, so points behind walls do not leak through),
//      and points on the query's own person mask are dropped (core/projection.h).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "core/rigid3d.h"
#include "core/split.h"
#include "ingest/colmap/colmap_model.h"

namespace dnd {

// Options of FilterMapPoints() (the kapture ingest's defaults).
struct MapPointFilterOptions {
  bool drop_dynamic_points = true;
  int min_track_length = 3;
  double min_triangulation_angle_deg = 2.0;
};

// What FilterMapPoints() dropped.
struct MapPointFilterStats {
  int64_t model_points = 0;
  int64_t dynamic_points_dropped = 0;
  int64_t weak_points_dropped = 0;
  // Map images whose frame had no readable mask (their points were kept).
  int64_t images_without_mask = 0;
};

// Returns `model` without the points that a map image observes on its frame's person mask in
// `split` (image name <id>.png) and without the weak points; their observations are unset.
ColmapModel FilterMapPoints(const ColmapModel& model, const Split& split,
                            const MapPointFilterOptions& options, MapPointFilterStats* stats);

// Returns the names of the `k` map images whose centres are nearest to the centre of
// `cam_from_world` among those whose viewing direction is within `max_angle_deg` of its own
// (ties by name).
std::vector<std::string> NearestMapImages(const ColmapModel& model, const Rigid3d& cam_from_world,
                                          int k, double max_angle_deg = 60.0);

// Returns the points observed by the images `names` (each point once, by id; unknown names
// are ignored).
std::vector<Eigen::Vector3d> PointsSeenBy(const ColmapModel& model,
                                          const std::vector<std::string>& names);

}  // namespace dnd
