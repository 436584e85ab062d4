// ProjectGroundTruth() (declared in lidar_ground_truth.h): projection of world points into an
// image and the ground truth's occlusion, free-space and person tests, one step per function.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/lidar_surface.h"
#include "ingest/kapture/person_ground_truth.h"
#include "util/error.h"

namespace dnd {

namespace {

// One point in view.
struct Hit {
  double u, v;
  float z;
  int x, y;
  uint32_t cloud, index;  // which point of which cloud
};

// What every step of one projection shares.
struct Projection {
  const std::vector<const std::vector<Eigen::Vector3f>*>& clouds;
  const std::vector<const WorldCloud*>& surfaces;
  const Rigid3d& cam_from_world;
  const Camera& camera;
  const GroundTruthProjectionOptions& options;
  const InstanceMask* person_mask;
  // Per surface cloud, the same sensor's record on the other side of the image time (may be
  // null), and the image time.
  const std::vector<const WorldCloud*>* time_partners = nullptr;
  std::optional<int64_t> image_time_ns;
  int w = 0, h = 0;
  float tolerance = 1.0f;
  std::vector<Hit> hits;
  std::vector<uint8_t> kept;
  // Per surface cloud, per point: fired inside the near-time window (all 1 without times).
  std::vector<std::vector<uint8_t>> near_time;
  bool timed = false, any_far = false;
  bool surface_test = false;
  DepthMap surface;  // nearest record surface per pixel (surface test only)
  std::map<uint16_t, PersonDepthRange> person_ranges;
  GroundTruthImage out;

  Projection(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds_in,
             const std::vector<const WorldCloud*>& surfaces_in, const Rigid3d& cam_from_world_in,
             const Camera& camera_in, const GroundTruthProjectionOptions& options_in,
             const InstanceMask* person_mask_in)
      : clouds(clouds_in),
        surfaces(surfaces_in),
        cam_from_world(cam_from_world_in),
        camera(camera_in),
        options(options_in),
        person_mask(person_mask_in) {}

  bool IsNear(const Hit& hit) const {
    return hit.cloud >= near_time.size() || near_time[hit.cloud][hit.index] != 0;
  }
  void Drop(size_t i, uint16_t reason, int64_t* counter) {
    kept[i] = 0;
    ++*counter;
    out.reason.at(hits[i].x, hits[i].y) |= reason;
  }
};

// Marks each surface point as near in time to the image or not.
void MarkNearTime(Projection& p, std::optional<int64_t> image_time_ns) {
  const int64_t half_window_ns =
      static_cast<int64_t>(std::llround(p.options.near_window_s * 0.5e9));
  p.timed = image_time_ns.has_value() && p.options.near_window_s > 0 && !p.surfaces.empty();
  p.near_time.resize(p.surfaces.size());
  for (size_t c = 0; c < p.surfaces.size(); ++c) {
    const WorldCloud& cloud = *p.surfaces[c];
    std::vector<uint8_t>& near = p.near_time[c];
    near.assign(cloud.points.size(), 1);
    if (!p.timed || cloud.time_ns.size() != cloud.points.size()) continue;
    for (size_t i = 0; i < near.size(); ++i) {
      near[i] = std::abs(cloud.time_ns[i] - *image_time_ns) <= half_window_ns ? 1 : 0;
      p.any_far = p.any_far || near[i] == 0;
    }
  }
}

// Projects every point into the image (hits), in row order unless points are kept.
void ProjectHits(Projection& p, bool keep_points) {
  const Eigen::Matrix3d r = p.cam_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d t = p.cam_from_world.translation;
  const bool pinhole = p.camera.IsPinhole();
  const double fx = p.camera.FocalX(), fy = p.camera.FocalY();
  const double cx = p.camera.PrincipalX(), cy = p.camera.PrincipalY();
  const int w = p.w, h = p.h;
  size_t total = 0;
  for (const std::vector<Eigen::Vector3f>* cloud : p.clouds) total += cloud->size();
  p.hits.reserve(total / 4);
  // Depth row of cam_from_world, for an early rejection of points behind the camera (with a
  // margin, so that the exact test below decides every point near the limit).
  // For pinhole cameras also of points far outside the image sides (margin 0.5 px).
  const double r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2), tz = t.z();
  const double r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2), tx = t.x();
  const double r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2), ty = t.y();
  const double min_depth = p.options.min_depth_m, max_depth = p.options.max_depth_m;
  const double reject_below = min_depth - 1e-6 * (1.0 + std::abs(min_depth));
  const double margin_px = 0.5;
  for (size_t cloud_index = 0; cloud_index < p.clouds.size(); ++cloud_index) {
    const std::vector<Eigen::Vector3f>& cloud = *p.clouds[cloud_index];
    p.out.num_input += static_cast<int64_t>(cloud.size());
    for (size_t point_index = 0; point_index < cloud.size(); ++point_index) {
      const Eigen::Vector3f& pw = cloud[point_index];
      const double x = pw.x(), y = pw.y(), zw = pw.z();
      const double z_estimate = r20 * x + r21 * y + r22 * zw + tz;
      if (z_estimate < reject_below) continue;
      if (pinhole && z_estimate > 0) {
        const double u_times_z = fx * (r00 * x + r01 * y + r02 * zw + tx) + cx * z_estimate;
        if (u_times_z < -margin_px * z_estimate || u_times_z > (w + margin_px) * z_estimate)
          continue;
        const double v_times_z = fy * (r10 * x + r11 * y + r12 * zw + ty) + cy * z_estimate;
        if (v_times_z < -margin_px * z_estimate || v_times_z > (h + margin_px) * z_estimate)
          continue;
      }
      const Eigen::Vector3d pc = r * pw.cast<double>() + t;
      if (!(pc.z() >= min_depth) || pc.z() > max_depth) continue;
      Eigen::Vector2d pixel;
      if (pinhole) {
        pixel = Eigen::Vector2d(fx * pc.x() / pc.z() + cx, fy * pc.y() / pc.z() + cy);
      } else {
        pixel = p.camera.ImgFromCam(pc);
      }
      if (!(pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() < w && pixel.y() < h)) continue;
      p.hits.push_back({pixel.x(), pixel.y(), static_cast<float>(pc.z()),
                        static_cast<int>(pixel.x()), static_cast<int>(pixel.y()),
                        static_cast<uint32_t>(cloud_index), static_cast<uint32_t>(point_index)});
    }
  }
  p.out.num_in_view = static_cast<int64_t>(p.hits.size());
  // Row order (a stable counting sort by y) makes the per-pixel passes below walk the maps
  // sequentially; every result is independent of the order of the hits (minima, counts, per-hit
  // tests), and `points` keeps the projection order.
  if (!keep_points && p.hits.size() > 1024) {
    std::vector<uint32_t> row_start(static_cast<size_t>(h) + 1, 0);
    for (const Hit& hit : p.hits) ++row_start[static_cast<size_t>(hit.y) + 1];
    for (int y = 0; y < h; ++y) row_start[y + 1] += row_start[y];
    std::vector<Hit> sorted(p.hits.size());
    for (const Hit& hit : p.hits) sorted[row_start[hit.y]++] = hit;
    p.hits.swap(sorted);
  }
}

// The nearest point within the disc radius of each pixel (spread from the points themselves;
// min is exact, so this equals spreading each pixel's nearest point).
DepthMap DiscZBuffer(const Projection& p) {
  const int w = p.w, h = p.h;
  DepthMap zbuffer(w, h, 1, std::numeric_limits<float>::infinity());
  const int radius = static_cast<int>(std::floor(p.options.zbuffer_radius_px));
  std::vector<std::pair<int, int>> disc;
  const double r2 = p.options.zbuffer_radius_px * p.options.zbuffer_radius_px;
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy <= r2) disc.emplace_back(dx, dy);
    }
  }
  for (const Hit& hit : p.hits) {
    if (hit.x >= radius && hit.y >= radius && hit.x < w - radius && hit.y < h - radius) {
      float* centre = &zbuffer.at(hit.x, hit.y);
      for (const auto& [dx, dy] : disc) {
        float& target = centre[static_cast<ptrdiff_t>(dy) * w + dx];
        if (hit.z < target) target = hit.z;
      }
      continue;
    }
    for (const auto& [dx, dy] : disc) {
      const int xx = hit.x + dx, yy = hit.y + dy;
      if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
      float& target = zbuffer.at(xx, yy);
      if (hit.z < target) target = hit.z;
    }
  }
  return zbuffer;
}

// The surrounded-point test: coarse cells hold the nearest point; a point is surrounded when
// cells on two opposite sides within the radius hold a point nearer by the tolerance.
class SurroundedTest {
 public:
  explicit SurroundedTest(const Projection& p)
      : cell_(p.options.occlusion_cell_px),
        cells_x_((p.w + cell_ - 1) / cell_),
        cells_y_((p.h + cell_ - 1) / cell_),
        reach_(static_cast<int>(std::ceil(p.options.occlusion_radius_px / cell_))),
        tolerance_(p.tolerance),
        cells_(cells_x_, cells_y_, 1, std::numeric_limits<float>::infinity()) {
    if (reach_ <= 0) return;
    for (const Hit& hit : p.hits) {
      float& z = cells_.at(hit.x / cell_, hit.y / cell_);
      if (hit.z < z) z = hit.z;
    }
  }

  bool operator()(const Hit& hit) const {
    if (reach_ <= 0) return false;
    const int cx = hit.x / cell_, cy = hit.y / cell_;
    const float limit = hit.z / tolerance_;
    // Sides: 0 left, 1 right, 2 up, 3 down, 4 up-left, 5 down-right, 6 up-right, 7 down-left.
    bool side[8] = {false, false, false, false, false, false, false, false};
    auto opposite = [&] {
      return (side[0] && side[1]) || (side[2] && side[3]) || (side[4] && side[5]) ||
             (side[6] && side[7]);
    };
    for (int dy = -reach_; dy <= reach_; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= cells_y_) continue;
      for (int dx = -reach_; dx <= reach_; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= cells_x_ || (dx == 0 && dy == 0)) continue;
        if (!(cells_.at(x, y) < limit)) continue;
        if (dx < 0 && dy == 0) side[0] = true;
        if (dx > 0 && dy == 0) side[1] = true;
        if (dy < 0 && dx == 0) side[2] = true;
        if (dy > 0 && dx == 0) side[3] = true;
        if (dx < 0 && dy < 0) side[4] = true;
        if (dx > 0 && dy > 0) side[5] = true;
        if (dx > 0 && dy < 0) side[6] = true;
        if (dx < 0 && dy > 0) side[7] = true;
      }
      if (opposite()) return true;
    }
    return opposite();
  }

 private:
  int cell_, cells_x_, cells_y_, reach_;
  float tolerance_;
  DepthMap cells_;
};

// Returns the weight of `partner` in the time blend of `cloud` to the image time, or nullopt
// when the two records do not bracket it.
std::optional<double> PartnerWeight(const WorldCloud& cloud, const WorldCloud& partner,
                                    int64_t image_time_ns) {
  if (cloud.time_ns.empty() || partner.time_ns.empty()) return std::nullopt;
  const int64_t t0 = cloud.time_ns.front(), t1 = partner.time_ns.front();
  if (t0 == t1) return std::nullopt;
  const double weight = static_cast<double>(image_time_ns - t0) / static_cast<double>(t1 - t0);
  if (!(weight >= 0 && weight <= 1)) return std::nullopt;
  return weight;
}

// Dense surfaces with time partners: each record's surface blended in time with its partner's
// (BlendDepthInTime()), then the nearest per pixel.
DepthMap BlendedDenseSurface(const Projection& p) {
  DepthMap nearest(p.w, p.h, 1, std::numeric_limits<float>::infinity());
  for (size_t c = 0; c < p.surfaces.size(); ++c) {
    DepthMap surface = RasterizeSurfaces({p.surfaces[c]}, p.cam_from_world, p.camera,
                                         p.options.min_depth_m);
    const WorldCloud* partner = (*p.time_partners)[c];
    const std::optional<double> weight =
        partner != nullptr ? PartnerWeight(*p.surfaces[c], *partner, *p.image_time_ns)
                           : std::nullopt;
    if (weight) {
      BlendDepthInTime(
          RasterizeSurfaces({partner}, p.cam_from_world, p.camera, p.options.min_depth_m),
          *weight, p.options.time_blend_margin, &surface);
    }
    for (size_t k = 0; k < surface.data.size(); ++k) {
      nearest.data[k] = std::min(nearest.data[k], surface.data[k]);
    }
  }
  return nearest;
}

// The disc z-buffer, surrounded and record-surface tests: sets `kept`.
void VisibilityTests(Projection& p) {
  const DepthMap zbuffer = DiscZBuffer(p);
  const SurroundedTest surrounded(p);
  p.surface_test = p.options.occlusion == "surface" && !p.surfaces.empty();
  const bool blend = p.surface_test && p.options.dense_from_surface &&
                     p.time_partners != nullptr && p.image_time_ns.has_value();
  if (blend) {
    p.surface = BlendedDenseSurface(p);
  } else if (p.surface_test) {
    p.surface = RasterizeSurfaces(p.surfaces, p.cam_from_world, p.camera, p.options.min_depth_m,
                                  128.0, nullptr, nullptr,
                                  p.options.skirt_fraction > 0 && !p.options.dense_from_surface,
                                  p.options.skirt_fraction);
  }
  p.kept.assign(p.hits.size(), 0);
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    const bool point_tests = hit.z <= zbuffer.at(hit.x, hit.y) * p.tolerance && !surrounded(hit);
    const bool surface_visible =
        !p.surface_test || hit.z <= p.surface.at(hit.x, hit.y) * p.tolerance;
    p.kept[i] = point_tests && surface_visible ? 1 : 0;
    if (!point_tests) p.out.reason.at(hit.x, hit.y) |= kGtReasonHiddenByPoints;
    if (point_tests && !surface_visible) {
      ++p.out.num_hidden_by_surface;
      p.out.reason.at(hit.x, hit.y) |= kGtReasonHiddenBySurface;
    }
  }
}

// A far-time point lies in free space at the image time when a sensor saw a near-time surface
// beyond it in its direction (free-space carving in the sensor's own view).
void TransientTest(Projection& p) {
  if (!p.surface_test || !p.timed || !p.any_far) return;
  std::vector<SensorRangeImage> views;
  for (size_t c = 0; c < p.surfaces.size(); ++c) {
    views.emplace_back(*p.surfaces[c], &p.near_time[c]);
    if (views.back().empty()) views.pop_back();
  }
  if (views.empty()) return;
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    if (p.kept[i] == 0 || p.IsNear(hit)) continue;
    const Eigen::Vector3f& world_point = p.surfaces[hit.cloud]->points[hit.index];
    for (const SensorRangeImage& view : views) {
      if (!view.SeesBeyond(world_point, p.options.Tolerance())) continue;
      p.Drop(i, kGtReasonTransient, &p.out.num_transient);
      break;
    }
  }
}

// On each person instance only near-time points of its nearest depth cluster are kept; beside
// it (the band), points at its depth are dropped.
void PersonTests(Projection& p) {
  const InstanceMask& mask = *p.person_mask;
  // Points beyond the depth the mask's size allows are not the person (PersonMaxDepths()).
  const std::map<uint16_t, float> max_depths =
      PersonMaxDepths(mask, p.camera.FocalX(), p.camera.FocalY(), p.options.person);
  std::vector<std::pair<uint16_t, float>> instance_depths;
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const uint16_t id = mask.at(p.hits[i].x, p.hits[i].y);
    if (p.kept[i] != 0 && id != 0 && p.IsNear(p.hits[i]) &&
        p.hits[i].z <= max_depths.at(id) * p.tolerance) {
      instance_depths.emplace_back(id, p.hits[i].z);
    }
  }
  p.person_ranges = NearestPersonClusters(std::move(instance_depths), p.options.person);
  auto in_range = [&](const PersonDepthRange& range, float z) {
    return z * p.tolerance >= range.near_m && z <= range.far_m * p.tolerance;
  };
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    const uint16_t id = mask.at(hit.x, hit.y);
    if (p.kept[i] == 0 || id == 0) continue;
    const auto range = p.person_ranges.find(id);
    if (!p.IsNear(hit) || range == p.person_ranges.end() || !in_range(range->second, hit.z)) {
      p.Drop(i, kGtReasonPersonDropped, &p.out.num_person_dropped);
    }
  }
  if (p.options.person.band_m <= 0 || p.person_ranges.empty()) return;
  const NearestPersonMap nearest = ComputeNearestPerson(mask);
  const double focal = 0.5 * (p.camera.FocalX() + p.camera.FocalY());
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    const size_t pixel = static_cast<size_t>(hit.y) * p.w + hit.x;
    const uint16_t id = nearest.id.data[pixel];
    if (p.kept[i] == 0 || mask.data[pixel] != 0 || id == 0) continue;
    const auto range = p.person_ranges.find(id);
    if (range == p.person_ranges.end()) continue;
    const double band_px = focal * p.options.person.band_m / range->second.near_m;
    if (nearest.distance_px[pixel] > band_px || !in_range(range->second, hit.z)) continue;
    p.Drop(i, kGtReasonPersonDropped, &p.out.num_person_dropped);
  }
}

// Writes the nearest kept point per pixel (and the points, when kept). Without `write_depth`
// (dense surfaces) points are only counted: a point's depth is that of its own
// sub-pixel position, not of the pixel centre, which on a slope the width of a pixel away is
// centimetres off (the border of a depth camera's view, both sides of every break in its mesh).
void WriteKeptPoints(Projection& p, bool keep_points, bool write_depth) {
  if (keep_points) p.out.points.reserve(p.hits.size());
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    const bool kept = p.kept[i] != 0;
    if (!kept) ++p.out.num_occluded;
    if (keep_points) p.out.points.push_back({Eigen::Vector2d(hit.u, hit.v), hit.z, kept});
    if (!kept || !write_depth) continue;
    p.out.reason.at(hit.x, hit.y) |= kGtReasonPoint;
    float& z = p.out.depth.at(hit.x, hit.y);
    if (z == 0.0f) ++p.out.num_written;
    if (z == 0.0f || hit.z < z) z = hit.z;
  }
}

// Dense surfaces (depth cameras): the nearest surface is the depth wherever one exists.
void WriteDenseSurface(Projection& p) {
  for (size_t k = 0; k < p.surface.data.size(); ++k) {
    const float z = p.surface.data[k];
    if (!std::isfinite(z) || z > p.options.max_depth_m) continue;
    if (p.out.depth.data[k] == 0.0f) ++p.out.num_written;
    p.out.depth.data[k] = z;
    p.out.reason.data[k] |= kGtReasonSurface;
  }
}

// Empty person pixels take the depth of their instance's own surface.
void FillPersons(Projection& p) {
  std::vector<std::vector<uint16_t>> vertex_instance(p.surfaces.size());
  for (size_t c = 0; c < p.surfaces.size(); ++c) {
    vertex_instance[c].assign(p.surfaces[c]->points.size(), 0);
  }
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const uint16_t id = p.person_mask->at(p.hits[i].x, p.hits[i].y);
    if (p.kept[i] != 0 && id != 0) vertex_instance[p.hits[i].cloud][p.hits[i].index] = id;
  }
  const DepthMap fill = RasterizeInstanceSurfaces(p.surfaces, vertex_instance, *p.person_mask,
                                                  p.cam_from_world, p.camera,
                                                  p.options.min_depth_m);
  for (size_t k = 0; k < fill.data.size(); ++k) {
    if (fill.data[k] > 0 && p.out.depth.data[k] == 0.0f) {
      p.out.depth.data[k] = fill.data[k];
      p.out.reason.data[k] |= kGtReasonPersonFilled;
      ++p.out.num_person_filled;
    }
  }
}

// Confidence: kept points of the pixel within the tolerance of the pixel's depth.
void CountConfidence(Projection& p) {
  for (size_t i = 0; i < p.hits.size(); ++i) {
    const Hit& hit = p.hits[i];
    const float z = p.out.depth.at(hit.x, hit.y);
    if (z > 0 && p.kept[i] != 0 && hit.z <= z * p.tolerance) {
      p.out.confidence.at(hit.x, hit.y) += 1.0f;
    }
  }
}

// Pixels beside a discontinuity of the record surfaces whose depth rests on fewer than
// edge_min_points kept points lose it (the pixel's centre may see either side of the edge).
void DropThinEdgePixels(Projection& p) {
  const int r = p.options.edge_radius_px;
  const float jump = static_cast<float>(1.0 + p.options.edge_jump);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // Window minimum and maximum of the finite surface, separably (rows, then columns).
  DepthMap row_min(p.w, p.h, 1, kInf), row_max(p.w, p.h, 1, -kInf);
  for (int y = 0; y < p.h; ++y) {
    for (int x = 0; x < p.w; ++x) {
      for (int dx = -r; dx <= r; ++dx) {
        if (x + dx < 0 || x + dx >= p.w) continue;
        const float z = p.surface.at(x + dx, y);
        if (!std::isfinite(z)) continue;
        row_min.at(x, y) = std::min(row_min.at(x, y), z);
        row_max.at(x, y) = std::max(row_max.at(x, y), z);
      }
    }
  }
  for (int y = 0; y < p.h; ++y) {
    for (int x = 0; x < p.w; ++x) {
      float& depth = p.out.depth.at(x, y);
      uint16_t& reason = p.out.reason.at(x, y);
      if (depth == 0.0f || (reason & kGtReasonPoint) == 0 || (reason & kGtReasonPersonFilled) != 0 ||
          p.out.confidence.at(x, y) >= static_cast<float>(p.options.edge_min_points)) {
        continue;
      }
      float lo = kInf, hi = -kInf;
      for (int dy = -r; dy <= r; ++dy) {
        if (y + dy < 0 || y + dy >= p.h) continue;
        lo = std::min(lo, row_min.at(x, y + dy));
        hi = std::max(hi, row_max.at(x, y + dy));
      }
      if (!(hi > lo * jump)) continue;
      depth = 0.0f;
      p.out.confidence.at(x, y) = 0.0f;
      reason |= kGtReasonEdgeDropped;
      --p.out.num_written;
      ++p.out.num_edge_dropped;
    }
  }
}

// ProjectGroundTruth() over point lists, with the record surfaces of `surfaces` (may be empty)
// and their time partners (may be null).
GroundTruthImage ProjectPoints(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                               const std::vector<const WorldCloud*>& surfaces,
                               const Rigid3d& cam_from_world, const Camera& camera,
                               const GroundTruthProjectionOptions& options, bool keep_points,
                               const InstanceMask* person_mask,
                               std::optional<int64_t> image_time_ns,
                               const std::vector<const WorldCloud*>* time_partners) {
  options.Check();
  Projection p(clouds, surfaces, cam_from_world, camera, options, person_mask);
  if (time_partners != nullptr) {
    Check(time_partners->size() == surfaces.size(), "ground truth: ", time_partners->size(),
          " time partners for ", surfaces.size(), " records");
    p.time_partners = time_partners;
  }
  p.image_time_ns = image_time_ns;
  p.w = camera.width;
  p.h = camera.height;
  p.tolerance = static_cast<float>(1.0 + options.Tolerance());
  p.out.depth = DepthMap(p.w, p.h, 1, 0.0f);
  p.out.confidence = DepthMap(p.w, p.h, 1, 0.0f);
  p.out.reason = InstanceMask(p.w, p.h, 1, 0);
  if (person_mask != nullptr) {
    Check(person_mask->width == p.w && person_mask->height == p.h,
          "ground truth: person mask is ", person_mask->width, "x", person_mask->height,
          " but the camera is ", p.w, "x", p.h);
  }
  MarkNearTime(p, image_time_ns);
  ProjectHits(p, keep_points);
  VisibilityTests(p);
  TransientTest(p);
  const bool person_test = person_mask != nullptr && options.person.enabled;
  if (person_test) PersonTests(p);
  const bool dense = options.dense_from_surface && p.surface_test;
  WriteKeptPoints(p, keep_points, !dense);
  if (dense) WriteDenseSurface(p);
  if (person_test && options.person.fill && !surfaces.empty() && !options.dense_from_surface) {
    FillPersons(p);
  }
  CountConfidence(p);
  if (options.edge_min_points > 0 && p.surface_test && !dense) DropThinEdgePixels(p);
  return std::move(p.out);
}

}  // namespace

GroundTruthImage ProjectGroundTruth(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options, bool keep_points) {
  return ProjectPoints(clouds, {}, cam_from_world, camera, options, keep_points, nullptr,
                       std::nullopt, nullptr);
}

GroundTruthImage ProjectGroundTruth(const std::vector<const WorldCloud*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options, bool keep_points,
                                    const InstanceMask* person_mask,
                                    std::optional<int64_t> image_time_ns,
                                    const std::vector<const WorldCloud*>* time_partners) {
  std::vector<const std::vector<Eigen::Vector3f>*> points;
  points.reserve(clouds.size());
  for (const WorldCloud* cloud : clouds) points.push_back(&cloud->points);
  return ProjectPoints(points, clouds, cam_from_world, camera, options, keep_points, person_mask,
                       image_time_ns, time_partners);
}

}  // namespace dnd
