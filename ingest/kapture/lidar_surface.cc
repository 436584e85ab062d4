#include "ingest/kapture/lidar_surface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "util/error.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

// True when the edge between returns p and q (relative to the sensor) lies on a surface, not
// along a beam (see the header).
bool OnSurface(const Eigen::Vector3f& p, const Eigen::Vector3f& q, double min_angle_rad) {
  const double dp = p.norm(), dq = q.norm();
  if (!(dp > 0) || !(dq > 0)) return false;
  const double cos_a = std::clamp(static_cast<double>(p.dot(q)) / (dp * dq), -1.0, 1.0);
  const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
  const double d1 = std::max(dp, dq), d2 = std::min(dp, dq);
  return std::atan2(d2 * sin_a, d1 - d2 * cos_a) >= min_angle_rad;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const size_t k = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

void SurfaceMeshOptions::Check() const {
  dnd::Check(min_edge_angle_deg >= 0 && min_edge_angle_deg < 90,
             "surface mesh: min edge angle must be in [0, 90) degrees");
  dnd::Check(max_azimuth_gap_steps >= 1, "surface mesh: max azimuth gap must be >= 1 step");
  dnd::Check(ring_gap_deg > 0 && ring_gap_deg < 10,
             "surface mesh: ring gap must be in (0, 10) degrees");
  dnd::Check(max_depth_jump_rel > 0 && max_depth_jump_rel < 1,
             "surface mesh: max depth jump must be in (0, 1)");
  dnd::Check(min_rings >= 2 && max_rings >= min_rings, "surface mesh: need 2 <= min rings <= max");
}

SurfaceTriangles TriangulateSweep(const LidarSweep& sweep, const SurfaceMeshOptions& options,
                                  SweepMeshStats* stats, SurfaceTriangles* skirts) {
  options.Check();
  if (skirts != nullptr) skirts->clear();
  SweepMeshStats local;
  SweepMeshStats& s = stats != nullptr ? *stats : local;
  s = SweepMeshStats();
  const size_t n = sweep.points.size();
  SurfaceTriangles triangles;
  if (n < 3) return triangles;
  std::vector<double> elevation(n), azimuth(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = sweep.points[i];
    elevation[i] = std::atan2(p.z(), std::hypot(p.x(), p.y())) * 180.0 / kPi;
    azimuth[i] = std::atan2(p.y(), p.x()) * 180.0 / kPi;
  }
  // Rings: lists of point indices.
  std::vector<std::vector<uint32_t>> rings;
  if (sweep.ring.size() == n) {
    s.rings_from_field = true;
    std::map<int, std::vector<uint32_t>> by_id;
    for (size_t i = 0; i < n; ++i) by_id[sweep.ring[i]].push_back(static_cast<uint32_t>(i));
    for (auto& [id, members] : by_id) rings.push_back(std::move(members));
  } else {
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(),
              [&](uint32_t a, uint32_t b) { return elevation[a] < elevation[b]; });
    rings.emplace_back();
    for (size_t k = 0; k < n; ++k) {
      if (k > 0 && elevation[order[k]] - elevation[order[k - 1]] > options.ring_gap_deg) {
        rings.emplace_back();
        if (static_cast<int>(rings.size()) > options.max_rings) break;
      }
      rings.back().push_back(order[k]);
    }
  }
  if (static_cast<int>(rings.size()) < options.min_rings ||
      static_cast<int>(rings.size()) > options.max_rings) {
    return triangles;
  }
  // Order rings by median elevation, each ring by azimuth.
  std::vector<std::pair<double, size_t>> ring_order;
  for (size_t r = 0; r < rings.size(); ++r) {
    std::vector<double> e;
    e.reserve(rings[r].size());
    for (uint32_t i : rings[r]) e.push_back(elevation[i]);
    ring_order.emplace_back(Median(e), r);
    std::sort(rings[r].begin(), rings[r].end(),
              [&](uint32_t a, uint32_t b) { return azimuth[a] < azimuth[b]; });
  }
  std::sort(ring_order.begin(), ring_order.end());
  std::vector<double> steps;
  for (const std::vector<uint32_t>& ring : rings) {
    for (size_t k = 1; k < ring.size(); ++k) {
      const double step = azimuth[ring[k]] - azimuth[ring[k - 1]];
      if (step > 0) steps.push_back(step);
    }
  }
  s.azimuth_step_deg = Median(steps);
  if (!(s.azimuth_step_deg > 0)) return triangles;
  s.rings = static_cast<int>(rings.size());
  const double max_gap = options.max_azimuth_gap_steps * s.azimuth_step_deg;
  const double min_angle = options.min_edge_angle_deg * kPi / 180.0;
  auto edge = [&](uint32_t a, uint32_t b) {
    return std::abs(azimuth[a] - azimuth[b]) <= max_gap &&
           OnSurface(sweep.points[a], sweep.points[b], min_angle);
  };
  auto near_in_azimuth = [&](uint32_t a, uint32_t b) {
    return std::abs(azimuth[a] - azimuth[b]) <= max_gap;
  };
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (edge(a, b) && edge(b, c) && edge(a, c)) {
      triangles.push_back({a, b, c});
    } else if (skirts != nullptr && near_in_azimuth(a, b) && near_in_azimuth(b, c) &&
               near_in_azimuth(a, c)) {
      skirts->push_back({a, b, c});
    }
  };
  triangles.reserve(2 * n);
  for (size_t r = 0; r + 1 < ring_order.size(); ++r) {
    const std::vector<uint32_t>& lower = rings[ring_order[r].second];
    const std::vector<uint32_t>& upper = rings[ring_order[r + 1].second];
    if (lower.empty() || upper.empty()) continue;
    // Zipper: walk both rings by azimuth, each step closing one triangle.
    size_t i = 0, j = 0;
    while (i + 1 < lower.size() || j + 1 < upper.size()) {
      bool advance_lower;
      if (i + 1 >= lower.size()) {
        advance_lower = false;
      } else if (j + 1 >= upper.size()) {
        advance_lower = true;
      } else {
        advance_lower = azimuth[lower[i + 1]] <= azimuth[upper[j + 1]];
      }
      if (advance_lower) {
        add(lower[i], lower[i + 1], upper[j]);
        ++i;
      } else {
        add(lower[i], upper[j + 1], upper[j]);
        ++j;
      }
    }
  }
  s.triangles = static_cast<int64_t>(triangles.size());
  return triangles;
}

SurfaceTriangles TriangulateDepthGrid(const DepthMap& depth, const SurfaceMeshOptions& options) {
  options.Check();
  const int w = depth.width, h = depth.height;
  std::vector<int64_t> index(depth.NumPixels(), -1);
  int64_t count = 0;
  for (size_t i = 0; i < depth.NumPixels(); ++i) {
    const float z = depth.data[i];
    if (z > 0 && std::isfinite(z)) index[i] = count++;
  }
  SurfaceTriangles triangles;
  auto valid = [&](int x, int y) { return index[static_cast<size_t>(y) * w + x] >= 0; };
  auto z_at = [&](int x, int y) { return depth.at(x, y); };
  // Joined when the depth step between neighbours is below the relative limit (a depth camera's
  // pixels are too close in angle for the beam-angle test: its quantisation steps would break
  // every flat surface).
  auto joined = [&](int x0, int y0, int x1, int y1) {
    const float a = z_at(x0, y0), b = z_at(x1, y1);
    return std::abs(a - b) <= options.max_depth_jump_rel * std::min(a, b);
  };
  auto id = [&](int x, int y) { return static_cast<uint32_t>(index[static_cast<size_t>(y) * w + x]); };
  for (int y = 0; y + 1 < h; ++y) {
    for (int x = 0; x + 1 < w; ++x) {
      const bool tl = valid(x, y), tr = valid(x + 1, y), bl = valid(x, y + 1),
                 br = valid(x + 1, y + 1);
      if (tl && tr && bl && joined(x, y, x + 1, y) && joined(x, y, x, y + 1) &&
          joined(x + 1, y, x, y + 1)) {
        triangles.push_back({id(x, y), id(x + 1, y), id(x, y + 1)});
      }
      if (tr && br && bl && joined(x + 1, y, x + 1, y + 1) && joined(x, y + 1, x + 1, y + 1) &&
          joined(x + 1, y, x, y + 1)) {
        triangles.push_back({id(x + 1, y), id(x + 1, y + 1), id(x, y + 1)});
      }
    }
  }
  return triangles;
}

SurfaceTriangles RemapTriangles(const SurfaceTriangles& triangles,
                                const std::vector<int32_t>& new_index) {
  SurfaceTriangles out;
  out.reserve(triangles.size());
  for (const std::array<uint32_t, 3>& t : triangles) {
    const int32_t a = new_index[t[0]], b = new_index[t[1]], c = new_index[t[2]];
    if (a < 0 || b < 0 || c < 0) continue;
    out.push_back({static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c)});
  }
  return out;
}

namespace {

// Image position and inverse depth of a vertex (inverse depth 0 = unusable).
struct ImageVertex {
  double u = 0, v = 0, inv_z = 0;
};

// Projects every point of `cloud` into the camera (see ImageVertex).
void ProjectVertices(const WorldCloud& cloud, const Rigid3d& cam_from_world, const Camera& camera,
                     double min_depth_m, std::vector<ImageVertex>* vertices) {
  const Eigen::Matrix3d r = cam_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d t = cam_from_world.translation;
  const bool pinhole = camera.IsPinhole();
  const double fx = camera.FocalX(), fy = camera.FocalY();
  const double cx = camera.PrincipalX(), cy = camera.PrincipalY();
  vertices->assign(cloud.points.size(), ImageVertex());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d p = r * cloud.points[i].cast<double>() + t;
    if (!(p.z() >= min_depth_m)) continue;
    Eigen::Vector2d pixel;
    if (pinhole) {
      pixel = Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
    } else {
      pixel = camera.ImgFromCam(p);
    }
    if (!pixel.allFinite()) continue;
    (*vertices)[i] = {pixel.x(), pixel.y(), 1.0 / p.z()};
  }
}

// Calls visit(x, y, z) for every pixel centre of a w x h image inside triangle abc (inclusive
// edges), z interpolated as 1/z. Returns false when the triangle is unusable or too large.
template <typename Visit>
bool RasterizeTriangle(const ImageVertex& a, const ImageVertex& b, const ImageVertex& c, int w,
                       int h, double max_extent_px, Visit&& visit) {
  if (a.inv_z == 0 || b.inv_z == 0 || c.inv_z == 0) return false;
  const double u_min = std::min({a.u, b.u, c.u}), u_max = std::max({a.u, b.u, c.u});
  const double v_min = std::min({a.v, b.v, c.v}), v_max = std::max({a.v, b.v, c.v});
  if (u_max < 0 || v_max < 0 || u_min > w || v_min > h) return false;
  if (u_max - u_min > max_extent_px || v_max - v_min > max_extent_px) return false;
  const double area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
  if (std::abs(area) < 1e-12) return false;
  // Pixel x covers [x, x + 1) with its centre at x + 0.5.
  const int x0 = std::max(0, static_cast<int>(std::ceil(u_min - 0.5)));
  const int x1 = std::min(w - 1, static_cast<int>(std::floor(u_max - 0.5)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(v_min - 0.5)));
  const int y1 = std::min(h - 1, static_cast<int>(std::floor(v_max - 0.5)));
  bool any = false;
  const double inv_area = 1.0 / area;
  for (int y = y0; y <= y1; ++y) {
    const double pv = y + 0.5;
    for (int x = x0; x <= x1; ++x) {
      const double pu = x + 0.5;
      const double wa = ((b.u - pu) * (c.v - pv) - (b.v - pv) * (c.u - pu)) * inv_area;
      const double wb = ((c.u - pu) * (a.v - pv) - (c.v - pv) * (a.u - pu)) * inv_area;
      const double wc = 1.0 - wa - wb;
      if (wa < 0 || wb < 0 || wc < 0) continue;
      const double inv_z = wa * a.inv_z + wb * b.inv_z + wc * c.inv_z;
      if (!(inv_z > 0)) continue;
      visit(x, y, static_cast<float>(1.0 / inv_z));
      any = true;
    }
  }
  return any;
}

}  // namespace

DepthMap RasterizeSurfaces(const std::vector<const WorldCloud*>& clouds,
                           const Rigid3d& cam_from_world, const Camera& camera, double min_depth_m,
                           double max_extent_px, int64_t* num_drawn,
                           const std::vector<std::vector<uint8_t>>* vertex_allowed,
                           bool include_skirts, double skirt_fraction) {
  const int w = camera.width, h = camera.height;
  DepthMap surface(w, h, 1, std::numeric_limits<float>::infinity());
  int64_t drawn = 0;
  std::vector<ImageVertex> vertices;
  auto nearest = [&](int x, int y, float z) {
    float& target = surface.at(x, y);
    if (z < target) target = z;
  };
  for (size_t c = 0; c < clouds.size(); ++c) {
    const WorldCloud* cloud = clouds[c];
    if (cloud == nullptr || cloud->triangles.empty()) continue;
    const std::vector<uint8_t>* allowed =
        vertex_allowed != nullptr && c < vertex_allowed->size() ? &(*vertex_allowed)[c] : nullptr;
    if (allowed != nullptr && allowed->size() != cloud->points.size()) allowed = nullptr;
    ProjectVertices(*cloud, cam_from_world, camera, min_depth_m, &vertices);
    if (include_skirts && !cloud->skirts.empty() && cloud->sensor_from_world) {
      // A skirt's vertices pulled in to its nearest vertex's range from the sensor.
      const Eigen::Vector3d origin = cloud->sensor_from_world->Inverse().translation;
      WorldCloud pulled;
      for (const std::array<uint32_t, 3>& tri : cloud->skirts) {
        double nearest = std::numeric_limits<double>::infinity();
        Eigen::Vector3d anchor = Eigen::Vector3d::UnitX();
        for (uint32_t i : tri) {
          const Eigen::Vector3d ray = cloud->points[i].cast<double>() - origin;
          if (ray.norm() < nearest) {
            nearest = ray.norm();
            anchor = ray.normalized();
          }
        }
        for (uint32_t i : tri) {
          const Eigen::Vector3d ray = (cloud->points[i].cast<double>() - origin).normalized();
          const Eigen::Vector3d toward =
              (anchor + skirt_fraction * (ray - anchor)).normalized();
          pulled.points.push_back((origin + toward * nearest).cast<float>());
        }
      }
      std::vector<ImageVertex> skirt_vertices;
      ProjectVertices(pulled, cam_from_world, camera, min_depth_m, &skirt_vertices);
      for (size_t k = 0; k + 2 < skirt_vertices.size(); k += 3) {
        RasterizeTriangle(skirt_vertices[k], skirt_vertices[k + 1], skirt_vertices[k + 2], w, h,
                          max_extent_px, nearest);
      }
    }
    for (const std::array<uint32_t, 3>& tri : cloud->triangles) {
      if (allowed != nullptr &&
          ((*allowed)[tri[0]] == 0 || (*allowed)[tri[1]] == 0 || (*allowed)[tri[2]] == 0)) {
        continue;
      }
      drawn += RasterizeTriangle(vertices[tri[0]], vertices[tri[1]], vertices[tri[2]], w, h,
                                 max_extent_px, nearest)
                   ? 1
                   : 0;
    }
  }
  if (num_drawn != nullptr) *num_drawn = drawn;
  return surface;
}

SensorRangeImage::SensorRangeImage(const WorldCloud& cloud, const std::vector<uint8_t>* allowed,
                                   double bin_deg)
    : bin_deg_(bin_deg) {
  if (!cloud.sensor_from_world || cloud.triangles.empty()) return;
  if (allowed != nullptr && allowed->size() != cloud.points.size()) return;
  sensor_from_world_ = *cloud.sensor_from_world;
  width_ = static_cast<int>(std::lround(360.0 / bin_deg));
  height_ = static_cast<int>(std::lround(90.0 / bin_deg));
  std::vector<ImageVertex> vertices(cloud.points.size());
  const Eigen::Matrix3d r = sensor_from_world_.rotation.toRotationMatrix();
  const Eigen::Vector3d t = sensor_from_world_.translation;
  // Only the band of rows the allowed vertices span is stored (a sweep covers +-15 degrees).
  double v_min = std::numeric_limits<double>::infinity(), v_max = -v_min;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (allowed != nullptr && (*allowed)[i] == 0) continue;
    const Eigen::Vector3d p = r * cloud.points[i].cast<double>() + t;
    const double range = p.norm();
    if (!(range > 0)) continue;
    const double azimuth = std::atan2(p.y(), p.x()) * 180.0 / kPi;
    const double elevation = std::asin(std::clamp(p.z() / range, -1.0, 1.0)) * 180.0 / kPi;
    vertices[i] = {(azimuth + 180.0) / bin_deg, (45.0 - elevation) / bin_deg, 1.0 / range};
    v_min = std::min(v_min, vertices[i].v);
    v_max = std::max(v_max, vertices[i].v);
  }
  if (!(v_max >= 0) || !(v_min < height_)) return;
  row0_ = std::max(0, static_cast<int>(std::floor(v_min)));
  const int row1 = std::min(height_ - 1, static_cast<int>(std::ceil(v_max)));
  band_height_ = row1 - row0_ + 1;
  for (ImageVertex& vertex : vertices) vertex.v -= row0_;
  range_m_.assign(static_cast<size_t>(width_) * band_height_,
                  std::numeric_limits<float>::infinity());
  for (const std::array<uint32_t, 3>& tri : cloud.triangles) {
    const bool drawn = RasterizeTriangle(
        vertices[tri[0]], vertices[tri[1]], vertices[tri[2]], width_, band_height_, 64.0,
        [&](int x, int y, float range) {
          float& target = range_m_[static_cast<size_t>(y) * width_ + x];
          if (range < target) target = range;
        });
    empty_ = empty_ && !drawn;
  }
}

bool SensorRangeImage::SeesBeyond(const Eigen::Vector3f& world_point, double tolerance) const {
  if (empty_) return false;
  const Eigen::Vector3d p = sensor_from_world_ * world_point.cast<double>();
  const double range = p.norm();
  if (!(range > 0)) return false;
  const double azimuth = std::atan2(p.y(), p.x()) * 180.0 / kPi;
  const double elevation = std::asin(std::clamp(p.z() / range, -1.0, 1.0)) * 180.0 / kPi;
  const int x = static_cast<int>(std::floor((azimuth + 180.0) / bin_deg_));
  const int y = static_cast<int>(std::floor((45.0 - elevation) / bin_deg_)) - row0_;
  if (x < 0 || y < 0 || x >= width_ || y >= band_height_) return false;
  const float seen = range_m_[static_cast<size_t>(y) * width_ + x];
  return std::isfinite(seen) && range * (1.0 + tolerance) < seen;
}

void BlendDepthInTime(const DepthMap& partner, double partner_weight, double margin,
                      DepthMap* depth) {
  Check(partner.width == depth->width && partner.height == depth->height,
        "time blend: partner surface is ", partner.width, "x", partner.height, " but the surface is ",
        depth->width, "x", depth->height);
  Check(partner_weight >= 0 && partner_weight <= 1, "time blend: weight ", partner_weight,
        " is outside [0, 1]");
  const float w = static_cast<float>(partner_weight);
  const float limit = static_cast<float>(margin);
  for (size_t k = 0; k < depth->data.size(); ++k) {
    float& z0 = depth->data[k];
    const float z1 = partner.data[k];
    if (!(z0 > 0) || !(z1 > 0) || !std::isfinite(z0) || !std::isfinite(z1)) continue;
    if (std::abs(z1 - z0) > limit * std::min(z0, z1)) continue;
    z0 = (1.0f - w) * z0 + w * z1;
  }
}

DepthMap RasterizeInstanceSurfaces(const std::vector<const WorldCloud*>& clouds,
                                   const std::vector<std::vector<uint16_t>>& vertex_instance,
                                   const InstanceMask& mask, const Rigid3d& cam_from_world,
                                   const Camera& camera, double min_depth_m,
                                   double max_extent_px) {
  const int w = camera.width, h = camera.height;
  DepthMap surface(w, h, 1, 0.0f);
  std::vector<ImageVertex> vertices;
  for (size_t c = 0; c < clouds.size(); ++c) {
    const WorldCloud* cloud = clouds[c];
    if (cloud == nullptr || cloud->triangles.empty() || c >= vertex_instance.size()) continue;
    const std::vector<uint16_t>& instance = vertex_instance[c];
    bool any_vertex = false;
    for (uint16_t id : instance) any_vertex = any_vertex || id != 0;
    if (!any_vertex) continue;
    ProjectVertices(*cloud, cam_from_world, camera, min_depth_m, &vertices);
    for (const std::array<uint32_t, 3>& tri : cloud->triangles) {
      const uint16_t id = instance[tri[0]];
      if (id == 0 || instance[tri[1]] != id || instance[tri[2]] != id) continue;
      RasterizeTriangle(vertices[tri[0]], vertices[tri[1]], vertices[tri[2]], w, h, max_extent_px,
                        [&](int x, int y, float z) {
                          if (mask.at(x, y) != id) return;
                          float& target = surface.at(x, y);
                          if (target == 0.0f || z < target) target = z;
                        });
    }
  }
  return surface;
}

}  // namespace dnd
