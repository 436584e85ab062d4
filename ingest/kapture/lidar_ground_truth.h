// LiDAR (and depth-sensor) ground truth for one image: accumulation of sweeps in a time window,
// per-point de-skew by firing time, z-buffered projection with an occlusion test, confidence.
//
// PCD files (any encoding: ascii, binary, binary_compressed) are read by ingest/kapture/
// pcd_reader.cc, which checks every header line and never hands the file to PCL's parser (it
// crashed on malformed headers under fuzzing); PCL only decompresses LZF. Fields
// x, y, z (metres, in the LiDAR frame) are required. An optional per-point firing time field
// `t` gives the time after the record's timestamp: a floating-point `t` is in seconds, an
// integer `t` in nanoseconds (the Ouster convention). Without `t` every point of a sweep is taken
// at the record's timestamp.
//
// De-skew (issue 4): p_cam = cam_from_rig * rig_from_world(t_image) * world_from_rig(tau) *
// rig_from_lidar * p_lidar, i.e. p_world = world_from_lidar(tau) * p_lidar with tau = record
// time + t, interpolated from the trajectory (sensor-level rows of the LiDAR when a capture has
// them, else the rig's rows composed with rigs.txt), then p_cam = cam_from_world(t_image) *
// p_world.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"
#include "ingest/kapture/person_ground_truth.h"

namespace dnd {

// One LiDAR sweep as stored in a PCD file.
struct LidarSweep {
  std::vector<Eigen::Vector3f> points;  // in the LiDAR frame, metres
  // Firing time after the record timestamp in ns (empty when the file has no `t` field).
  std::vector<int64_t> time_offset_ns;
  // Laser (ring) index of each point (empty when the file has no `ring` field).
  std::vector<uint16_t> ring;
};

// Reads a PCD file; throws dnd::Error naming the file when it is missing, empty, unreadable, or
// lacks x, y, z. Non-finite points are dropped. An integer `ring` field (any name of ring,
// laser_id, ring_id) fills LidarSweep::ring.
LidarSweep ReadPcdSweep(const std::filesystem::path& path);

// As ReadPcdSweep() but through pcl::PCDReader (the reference of the direct reader in tests;
// trusted files only: PCL crashes on some malformed headers).
LidarSweep ReadPcdSweepWithPcl(const std::filesystem::path& path);

// Transforms a sweep to world coordinates with per-point de-skew. `world_from_lidar_at(t_ns)`
// returns the LiDAR's pose at absolute time t_ns, or nullopt when the trajectory does not cover
// it. Points without a pose are dropped and counted in `num_without_pose` (may be null);
// `new_index` (may be null) receives, per sweep point, its index in the result or -1.
std::vector<Eigen::Vector3f> DeskewSweepToWorld(
    const LidarSweep& sweep, int64_t record_timestamp_ns,
    const std::function<std::optional<Rigid3d>(int64_t)>& world_from_lidar_at,
    int64_t* num_without_pose, std::vector<int32_t>* new_index = nullptr);

// As DeskewSweepToWorld() with any callable (inlined; the same result).
template <typename WorldFromLidarAt>
std::vector<Eigen::Vector3f> DeskewSweepToWorldWith(const LidarSweep& sweep,
                                                    int64_t record_timestamp_ns,
                                                    WorldFromLidarAt&& world_from_lidar_at,
                                                    int64_t* num_without_pose,
                                                    std::vector<int32_t>* new_index = nullptr) {
  std::vector<Eigen::Vector3f> out;
  if (new_index != nullptr) new_index->assign(sweep.points.size(), -1);
  out.reserve(sweep.points.size());
  int64_t missing = 0;
  const bool timed = sweep.time_offset_ns.size() == sweep.points.size();
  // Points come in firing order, many with equal times: reuse the last pose.
  int64_t last_time = std::numeric_limits<int64_t>::min();
  std::optional<Rigid3d> pose;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  for (size_t i = 0; i < sweep.points.size(); ++i) {
    const int64_t t = record_timestamp_ns + (timed ? sweep.time_offset_ns[i] : 0);
    if (t != last_time) {
      pose = world_from_lidar_at(t);
      last_time = t;
      if (pose) {
        rotation = pose->rotation.toRotationMatrix().template cast<float>();
        translation = pose->translation.template cast<float>();
      }
    }
    if (!pose) {
      ++missing;
      continue;
    }
    if (new_index != nullptr) (*new_index)[i] = static_cast<int32_t>(out.size());
    out.push_back(rotation * sweep.points[i] + translation);
  }
  if (num_without_pose != nullptr) *num_without_pose += missing;
  return out;
}

// Triangles as index triples into a point list (see lidar_surface.h).
using SurfaceTriangles = std::vector<std::array<uint32_t, 3>>;

// World points of one record (a LiDAR sweep or a depth map) and the surface they sample.
struct WorldCloud {
  std::vector<Eigen::Vector3f> points;
  // Triangles over `points` (lidar_surface.h); empty when the record has no grid structure.
  SurfaceTriangles triangles;
  // Triangles across depth discontinuities (lidar_surface.h), for the occlusion test only.
  SurfaceTriangles skirts;
  // Capture time of each point in ns (firing time for timed sweeps, the record's time
  // otherwise); empty when the capture has no time (sequence numbers).
  std::vector<int64_t> time_ns;
  // The sensor's pose in the middle of the record, for free-space tests (none: unknown).
  std::optional<Rigid3d> sensor_from_world;
};

// Options of ProjectGroundTruth().
struct GroundTruthProjectionOptions {
  double min_depth_m = 0.1;
  double max_depth_m = 100.0;
  // Occlusion test (issue 12):
  //   "surface" (default): a point is hidden when a rasterised record surface (the triangles of
  //              WorldCloud, lidar_surface.h) or the disc z-buffer lies nearer than the point
  //              by more than the tolerance (Tolerance()) at its pixel, or it is surrounded
  //              (below);
  //   "disc":    the disc z-buffer and the surrounded test only (the test before issue 12).
  std::string occlusion = "surface";
  // z-buffer disc radius in pixels: a point is dropped when a point nearer by more than
  // `occlusion_tolerance` (relative) covers its pixel within this radius.
  double zbuffer_radius_px = 2.0;
  // Negative: 0.06 with "surface" (its edge test below drops the single points beside edges
  // that a wider margin lets through), 0.03 with "disc" (the test before issue 12).
  double occlusion_tolerance = -1;
  // Second occlusion test for sparse foreground sampling (LiDAR rings leave gaps of many
  // pixels): the image is cut into cells of `occlusion_cell_px`; a point is dropped when cells
  // within `occlusion_radius_px` on two opposite sides (left and right, above and below, or
  // both diagonals' ends) hold a point nearer by more than the tolerance, i.e. the point lies
  // behind a surface that surrounds it. 0 disables the test.
  double occlusion_radius_px = 8.0;
  int occlusion_cell_px = 4;
  // The person-instance test and fill (person_ground_truth.h), applied when a mask is given.
  PersonGroundTruthOptions person;
  // Near-time window (total, seconds) around the image time, with the "surface" test and
  // point times: (1) on person pixels only points inside it count (a walking person moves
  // about 0.2 m in 0.15 s); (2) a point outside it is dropped as transient when it lies in
  // front of the surface that the near-time records see at its pixel (free space at the image
  // time: a person who has walked on). 0 disables both.
  double near_window_s = 0.1;
  // Write the rasterised record surfaces themselves as the depth (nearest surface per pixel;
  // kept points only where no surface covers a pixel): the registration of a dense depth map as
  // a surface (a mesh broken at discontinuities), instead of its pixels as points.
  bool dense_from_surface = false;
  // Dense surfaces with time partners (ProjectGroundTruth()): where a record's surface and its
  // partner's (the same sensor's record on the other side of the image time) differ by at most
  // this relative margin at a pixel, the two depths are interpolated linearly to the image time;
  // elsewhere (an edge that moved, a surface only one record saw) the record's own stands.
  double time_blend_margin = 0.05;
  // Edge test (surface test, point-written pixels only): a pixel within `edge_radius_px` of a
  // discontinuity of the rasterised record surfaces (nearest and farthest surface in the window
  // more than `edge_jump` apart, relative) keeps its depth only when at least `edge_min_points`
  // kept points agree on it (gt_confidence): a single point there may lie on the other side of
  // the edge from what the pixel's centre sees. 0 points = off.
  int edge_min_points = 2;
  int edge_radius_px = 1;
  double edge_jump = 0.1;
  // Also hide points behind the skirts of the record surfaces, reaching this fraction of the
  // way across each discontinuity's band (RasterizeSurfaces()); 0 = no skirts.
  double skirt_fraction = 0.5;

  // Returns occlusion_tolerance, or its default for the occlusion test when negative.
  double Tolerance() const;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// One world point as seen in the image.
struct ProjectedPoint {
  Eigen::Vector2d pixel;  // COLMAP pixel coordinates (sub-pixel)
  float z = 0;            // depth along the optical axis, metres
  bool kept = false;      // survived the occlusion test
};

// Bits of GroundTruthImage::reason (the split's gt_reason layer).
inline constexpr uint16_t kGtReasonPoint = 1;             // depth from a kept point
inline constexpr uint16_t kGtReasonPersonFilled = 2;      // depth from a person's own surface
inline constexpr uint16_t kGtReasonHiddenBySurface = 4;   // a point hidden by a record surface
inline constexpr uint16_t kGtReasonHiddenByPoints = 8;    // hidden by the disc / surrounded test
inline constexpr uint16_t kGtReasonPersonDropped = 16;    // dropped by the person-instance test
inline constexpr uint16_t kGtReasonTransient = 32;        // in free space at the image time
inline constexpr uint16_t kGtReasonSurface = 64;          // depth from a dense record surface
inline constexpr uint16_t kGtReasonEdgeDropped = 128;     // too few points beside a surface edge

// The ground truth of one image.
struct GroundTruthImage {
  DepthMap depth;       // nearest kept point per pixel (or person fill); 0 = none
  DepthMap confidence;  // number of kept points in the pixel that agree with `depth`
  InstanceMask reason;  // per pixel, the kGtReason* bits of what happened there
  int64_t num_input = 0;
  int64_t num_in_view = 0;
  int64_t num_occluded = 0;
  // Of num_occluded: points hidden only by a record surface (not by the disc or surrounded test).
  int64_t num_hidden_by_surface = 0;
  // Points dropped by the person-instance test (counted in num_occluded too), and person
  // pixels filled from a person's surface (counted apart from num_written).
  int64_t num_person_dropped = 0;
  int64_t num_person_filled = 0;
  // Points dropped as transient (counted in num_occluded too).
  int64_t num_transient = 0;
  // Pixels emptied by the edge test (not counted in num_written).
  int64_t num_edge_dropped = 0;
  int64_t num_written = 0;
  // Every point in view, when requested (tests, quality reports).
  std::vector<ProjectedPoint> points;
};

// Projects world points into a pinhole-or-distorted camera with a z-buffer and occlusion test;
// with `person_mask` (the image's instances, camera-sized; may be null) also the
// person-instance test and fill; with `image_time_ns` and point times the near-time tests.
// `time_partners` (may be null; else one entry per cloud, null for none; dense surfaces with
// `image_time_ns` only): the record of the same sensor on the other side of the image time,
// whose surface is blended with the cloud's to the image time (BlendDepthInTime()).
GroundTruthImage ProjectGroundTruth(const std::vector<const WorldCloud*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options,
                                    bool keep_points = false,
                                    const InstanceMask* person_mask = nullptr,
                                    std::optional<int64_t> image_time_ns = std::nullopt,
                                    const std::vector<const WorldCloud*>* time_partners = nullptr);

// As above for clouds without surfaces (the surface test then has nothing to rasterise).
GroundTruthImage ProjectGroundTruth(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options,
                                    bool keep_points = false);

// Unprojects a depth map of a depth sensor (z-depth, 0 = none) to world points with the sensor's
// camera and pose, for registration into another camera through the rig.
std::vector<Eigen::Vector3f> DepthMapToWorld(const DepthMap& depth, const Camera& camera,
                                             const Rigid3d& sensor_from_world);

}  // namespace dnd
