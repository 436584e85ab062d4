// Surfaces for the ground truth's occlusion test (issue 12): the triangle mesh that a LiDAR
// sweep or a depth map samples, broken at depth discontinuities.
//
// A spinning LiDAR samples the scene on a grid of rings (elevation) x azimuth steps; a depth
// camera on its pixel grid. Neighbours on that grid are joined into triangles unless the edge
// between them looks along the beam, the range-image segmentation criterion of Bogoslavskyi and
// Stachniss (2016): for two returns at ranges d1 >= d2 whose beams are alpha apart, the angle
// beta = atan2(d2 sin(alpha), d1 - d2 cos(alpha)) between the edge and the farther beam is
// near 0 at a depth discontinuity (a person in front of a wall) and near 90 degrees on a
// surface facing the sensor. An edge is kept when beta >= min_edge_angle_deg. Rasterised into
// the image, the triangles cover the gaps between rings (about 18 px at f = 512 px for a
// VLP-16's 2 degrees), so a wall point between two rings on a person is hidden by the person's
// surface, which a point-sized z-buffer never sees.
//
// Rings: from the PCD's `ring` field when present; otherwise the returns' elevations (atan2(z,
// hypot(x, y)) in the sensor frame, whose z is the spin axis) are clustered, a new ring
// starting wherever sorted elevations jump by more than ring_gap_deg. Rings are ordered by
// their median elevation, so any vendor's numbering works.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"
#include "ingest/kapture/lidar_ground_truth.h"

namespace dnd {

// Options of TriangulateSweep() and TriangulateDepthGrid().
struct SurfaceMeshOptions {
  // Smallest angle between an edge and the farther beam (see above), degrees.
  double min_edge_angle_deg = 10.0;
  // Largest azimuth gap of an edge, in units of the sweep's median azimuth step (missing
  // returns, e.g. open space, leave larger gaps that must not be bridged).
  double max_azimuth_gap_steps = 4.0;
  // Elevation jump that starts a new ring when the sweep has no ring field, degrees.
  double ring_gap_deg = 0.25;
  // Largest relative depth step between neighbouring pixels of a depth map that stays one
  // surface (depth grids only).
  double max_depth_jump_rel = 0.05;
  // Sweeps with fewer or more rings than this are not triangulated.
  int min_rings = 2;
  int max_rings = 512;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// What TriangulateSweep() found.
struct SweepMeshStats {
  int rings = 0;                // 0 when the sweep could not be triangulated
  bool rings_from_field = false;
  double azimuth_step_deg = 0;  // median step between neighbours on a ring
  int64_t triangles = 0;
};

// Triangulates a LiDAR sweep (points in the sensor frame) between neighbouring returns on the
// same and adjacent rings. Returns indices into sweep.points; empty when the sweep has no ring
// structure (fewer than min_rings, more than max_rings).
// `skirts` (may be null) receives the triangles between grid neighbours that a depth
// discontinuity broke (their azimuth gaps are small): the unknown band beside a silhouette.
SurfaceTriangles TriangulateSweep(const LidarSweep& sweep, const SurfaceMeshOptions& options,
                                  SweepMeshStats* stats = nullptr,
                                  SurfaceTriangles* skirts = nullptr);

// Triangulates a depth map (z-depth, 0 = none) on its pixel grid, breaking at discontinuities.
// Indices count the valid pixels in row-major order, the order of DepthMapToWorld()'s points.
SurfaceTriangles TriangulateDepthGrid(const DepthMap& depth, const SurfaceMeshOptions& options);

// Returns the triangles of `triangles` whose vertices all survive `new_index` (old index ->
// new index, -1 = dropped), renumbered.
SurfaceTriangles RemapTriangles(const SurfaceTriangles& triangles,
                                const std::vector<int32_t>& new_index);

// Rasterises the triangles of `clouds` into the image of `camera` at cam_from_world: returns the
// nearest surface z per pixel (+infinity where none), interpolating 1/z (perspective-correct)
// at pixel centres. Triangles with a vertex nearer than min_depth_m, or wider or taller than
// max_extent_px, are skipped; `num_drawn` (may be null) counts the triangles that cover a pixel.
// With `vertex_allowed` (per cloud, per point; may be null) only triangles whose three vertices
// are allowed are drawn. With `include_skirts`, each cloud's skirts are drawn too, their
// vertices moved to the range of the skirt's nearest vertex and `skirt_fraction` of the way
// from its direction toward theirs: the foreground is assumed to reach that far into the
// unknown band beside its silhouette (0.5: to the middle, where the nearest-return rule puts
// the edge), so that a background point another viewpoint saw there is hidden.
DepthMap RasterizeSurfaces(const std::vector<const WorldCloud*>& clouds,
                           const Rigid3d& cam_from_world, const Camera& camera, double min_depth_m,
                           double max_extent_px = 128.0, int64_t* num_drawn = nullptr,
                           const std::vector<std::vector<uint8_t>>* vertex_allowed = nullptr,
                           bool include_skirts = false, double skirt_fraction = 0.5);

// Blends `depth`, a record's surface at time t0 (z per pixel, +infinity or 0 = none), with
// `partner`, the same sensor's surface at t1 on the other side of the image time t, to t:
// partner_weight = (t - t0) / (t1 - t0) in [0, 1]. Where both exist and differ by at most
// `margin` relative to the nearer, z = (1 - w) z0 + w z1 (exact for a plane moving at constant
// velocity); elsewhere `depth` is left as it is.
void BlendDepthInTime(const DepthMap& partner, double partner_weight, double margin,
                      DepthMap* depth);

// Rasterises, per person instance k, the triangles whose three vertices are marked k in
// `vertex_instance` (per cloud, per point; 0 = unmarked) onto the pixels where mask == k:
// returns the nearest such surface z per pixel (0 where none).
DepthMap RasterizeInstanceSurfaces(const std::vector<const WorldCloud*>& clouds,
                                   const std::vector<std::vector<uint16_t>>& vertex_instance,
                                   const InstanceMask& mask, const Rigid3d& cam_from_world,
                                   const Camera& camera, double min_depth_m,
                                   double max_extent_px = 128.0);

// A sensor's own view of a record's surface: the range at which the (allowed) triangles of
// `cloud` lie per direction, on a grid of bin_deg x bin_deg in azimuth x elevation (elevation
// within +-45 degrees) in the frame cloud.sensor_from_world. Used for free-space tests: a point
// lies in free space for the sensor when the sensor saw a surface beyond it in its direction.
class SensorRangeImage {
 public:
  // Rasterises the triangles of `cloud` whose vertices are all allowed (`allowed` per point;
  // may be null). An image without cloud.sensor_from_world is empty.
  SensorRangeImage(const WorldCloud& cloud, const std::vector<uint8_t>* allowed,
                   double bin_deg = 0.2);

  // Returns true when the sensor saw a surface beyond `world_point` by more than the relative
  // `tolerance` in its direction.
  bool SeesBeyond(const Eigen::Vector3f& world_point, double tolerance) const;

  // Returns true when nothing was rasterised.
  bool empty() const { return empty_; }

 private:
  Rigid3d sensor_from_world_;
  double bin_deg_ = 0.2;
  int width_ = 0, height_ = 0;
  int row0_ = 0, band_height_ = 0;  // the stored band of rows
  std::vector<float> range_m_;
  bool empty_ = true;
};

}  // namespace dnd
