#include "ingest/kapture/lidar_ground_truth.h"

#include <cmath>
#include <cstring>
#include <limits>

#ifdef DND_HAVE_PCL
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#endif

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

#ifdef DND_HAVE_PCL
namespace {

double ReadField(const uint8_t* data, uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: {
      int8_t v;
      std::memcpy(&v, data, 1);
      return v;
    }
    case pcl::PCLPointField::UINT8: {
      uint8_t v;
      std::memcpy(&v, data, 1);
      return v;
    }
    case pcl::PCLPointField::INT16: {
      int16_t v;
      std::memcpy(&v, data, 2);
      return v;
    }
    case pcl::PCLPointField::UINT16: {
      uint16_t v;
      std::memcpy(&v, data, 2);
      return v;
    }
    case pcl::PCLPointField::INT32: {
      int32_t v;
      std::memcpy(&v, data, 4);
      return v;
    }
    case pcl::PCLPointField::UINT32: {
      uint32_t v;
      std::memcpy(&v, data, 4);
      return v;
    }
    case pcl::PCLPointField::FLOAT32: {
      float v;
      std::memcpy(&v, data, 4);
      return v;
    }
    case pcl::PCLPointField::FLOAT64: {
      double v;
      std::memcpy(&v, data, 8);
      return v;
    }
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace
#endif

LidarSweep ReadPcdSweep(const fs::path& path) {
  const int64_t size = FileSizeOrMinusOne(path);
  if (size < 0) Fail(path.string(), ": point cloud file is missing");
  if (size == 0) Fail(path.string(), ": point cloud file is empty (0 bytes)");
#ifdef DND_HAVE_PCL
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  // PCL prints its own complaints to stderr; the error below names the file.
  int status = -1;
  try {
    status = reader.read(path.string(), cloud);
  } catch (const std::exception& error) {
    Fail(path.string(), ": unreadable PCD file: ", error.what());
  }
  if (status < 0) Fail(path.string(), ": unreadable PCD file");
  const pcl::PCLPointField* fx = nullptr;
  const pcl::PCLPointField* fy = nullptr;
  const pcl::PCLPointField* fz = nullptr;
  const pcl::PCLPointField* ft = nullptr;
  for (const pcl::PCLPointField& field : cloud.fields) {
    if (field.name == "x") fx = &field;
    if (field.name == "y") fy = &field;
    if (field.name == "z") fz = &field;
    if (field.name == "t") ft = &field;
  }
  if (fx == nullptr || fy == nullptr || fz == nullptr) {
    Fail(path.string(), ": PCD has no x, y, z fields");
  }
  const bool time_is_float = ft != nullptr && (ft->datatype == pcl::PCLPointField::FLOAT32 ||
                                               ft->datatype == pcl::PCLPointField::FLOAT64);
  const size_t count = static_cast<size_t>(cloud.width) * cloud.height;
  if (cloud.data.size() < count * cloud.point_step) Fail(path.string(), ": PCD data is truncated");
  LidarSweep sweep;
  sweep.points.reserve(count);
  if (ft != nullptr) sweep.time_offset_ns.reserve(count);
  const bool fast = fx->datatype == pcl::PCLPointField::FLOAT32 &&
                    fy->datatype == pcl::PCLPointField::FLOAT32 &&
                    fz->datatype == pcl::PCLPointField::FLOAT32;
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* base = cloud.data.data() + i * cloud.point_step;
    Eigen::Vector3f p;
    if (fast) {
      std::memcpy(&p.x(), base + fx->offset, 4);
      std::memcpy(&p.y(), base + fy->offset, 4);
      std::memcpy(&p.z(), base + fz->offset, 4);
    } else {
      p = Eigen::Vector3f(static_cast<float>(ReadField(base + fx->offset, fx->datatype)),
                          static_cast<float>(ReadField(base + fy->offset, fy->datatype)),
                          static_cast<float>(ReadField(base + fz->offset, fz->datatype)));
    }
    if (!p.allFinite()) continue;
    sweep.points.push_back(p);
    if (ft != nullptr) {
      const double t = ReadField(base + ft->offset, ft->datatype);
      sweep.time_offset_ns.push_back(
          std::isfinite(t) ? static_cast<int64_t>(std::llround(time_is_float ? t * 1e9 : t)) : 0);
    }
  }
  return sweep;
#else
  Fail(path.string(), ": this build has no PCL; cannot read PCD files");
#endif
}

std::vector<Eigen::Vector3f> DeskewSweepToWorld(
    const LidarSweep& sweep, int64_t record_timestamp_ns,
    const std::function<std::optional<Rigid3d>(int64_t)>& world_from_lidar_at,
    int64_t* num_without_pose) {
  std::vector<Eigen::Vector3f> out;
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
        rotation = pose->rotation.toRotationMatrix().cast<float>();
        translation = pose->translation.cast<float>();
      }
    }
    if (!pose) {
      ++missing;
      continue;
    }
    out.push_back(rotation * sweep.points[i] + translation);
  }
  if (num_without_pose != nullptr) *num_without_pose += missing;
  return out;
}

void GroundTruthProjectionOptions::Check() const {
  dnd::Check(min_depth_m > 0 && max_depth_m > min_depth_m,
             "ground truth: need 0 < min depth < max depth");
  dnd::Check(zbuffer_radius_px >= 0 && zbuffer_radius_px <= 32,
             "ground truth: z-buffer radius must be in [0, 32] px");
  dnd::Check(occlusion_tolerance >= 0 && occlusion_tolerance < 1,
             "ground truth: occlusion tolerance must be in [0, 1)");
  dnd::Check(occlusion_radius_px >= 0 && occlusion_radius_px <= 64,
             "ground truth: occlusion radius must be in [0, 64] px");
  dnd::Check(occlusion_cell_px >= 1 && occlusion_cell_px <= 64,
             "ground truth: occlusion cell must be in [1, 64] px");
}

GroundTruthImage ProjectGroundTruth(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options, bool keep_points) {
  options.Check();
  GroundTruthImage out;
  const int w = camera.width, h = camera.height;
  out.depth = DepthMap(w, h, 1, 0.0f);
  out.confidence = DepthMap(w, h, 1, 0.0f);
  struct Hit {
    double u, v;
    float z;
    int x, y;
  };
  std::vector<Hit> hits;
  const Eigen::Matrix3d r = cam_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d t = cam_from_world.translation;
  const bool pinhole = camera.IsPinhole();
  const double fx = camera.FocalX(), fy = camera.FocalY();
  const double cx = camera.PrincipalX(), cy = camera.PrincipalY();
  for (const std::vector<Eigen::Vector3f>* cloud : clouds) {
    out.num_input += static_cast<int64_t>(cloud->size());
    hits.reserve(hits.size() + cloud->size() / 4);
    for (const Eigen::Vector3f& pw : *cloud) {
      const Eigen::Vector3d p = r * pw.cast<double>() + t;
      if (!(p.z() >= options.min_depth_m) || p.z() > options.max_depth_m) continue;
      Eigen::Vector2d pixel;
      if (pinhole) {
        pixel = Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
      } else {
        pixel = camera.ImgFromCam(p);
      }
      if (!(pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() < w && pixel.y() < h)) continue;
      hits.push_back({pixel.x(), pixel.y(), static_cast<float>(p.z()), static_cast<int>(pixel.x()),
                      static_cast<int>(pixel.y())});
    }
  }
  out.num_in_view = static_cast<int64_t>(hits.size());
  // Nearest point per pixel, then the nearest within the disc radius.
  DepthMap nearest(w, h, 1, std::numeric_limits<float>::infinity());
  for (const Hit& hit : hits) {
    float& z = nearest.at(hit.x, hit.y);
    if (hit.z < z) z = hit.z;
  }
  DepthMap zbuffer = nearest;
  const int radius = static_cast<int>(std::floor(options.zbuffer_radius_px));
  if (radius > 0) {
    const double r2 = options.zbuffer_radius_px * options.zbuffer_radius_px;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float z = nearest.at(x, y);
        if (!std::isfinite(z)) continue;
        for (int dy = -radius; dy <= radius; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= h) continue;
          for (int dx = -radius; dx <= radius; ++dx) {
            const int xx = x + dx;
            if (xx < 0 || xx >= w || dx * dx + dy * dy > r2) continue;
            float& target = zbuffer.at(xx, yy);
            if (z < target) target = z;
          }
        }
      }
    }
  }
  const float tolerance = static_cast<float>(1.0 + options.occlusion_tolerance);
  // Coarse cells holding the nearest point, for the surrounded-point test.
  const int cell = options.occlusion_cell_px;
  const int cells_x = (w + cell - 1) / cell, cells_y = (h + cell - 1) / cell;
  const int reach = static_cast<int>(std::ceil(options.occlusion_radius_px / cell));
  DepthMap cells(cells_x, cells_y, 1, std::numeric_limits<float>::infinity());
  if (reach > 0) {
    for (const Hit& hit : hits) {
      float& z = cells.at(hit.x / cell, hit.y / cell);
      if (hit.z < z) z = hit.z;
    }
  }
  auto surrounded = [&](const Hit& hit) {
    if (reach <= 0) return false;
    const int cx = hit.x / cell, cy = hit.y / cell;
    const float limit = hit.z / tolerance;
    // Sides: 0 left, 1 right, 2 up, 3 down, 4 up-left, 5 down-right, 6 up-right, 7 down-left.
    bool side[8] = {false, false, false, false, false, false, false, false};
    for (int dy = -reach; dy <= reach; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= cells_y) continue;
      for (int dx = -reach; dx <= reach; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= cells_x || (dx == 0 && dy == 0)) continue;
        if (!(cells.at(x, y) < limit)) continue;
        if (dx < 0 && dy == 0) side[0] = true;
        if (dx > 0 && dy == 0) side[1] = true;
        if (dy < 0 && dx == 0) side[2] = true;
        if (dy > 0 && dx == 0) side[3] = true;
        if (dx < 0 && dy < 0) side[4] = true;
        if (dx > 0 && dy > 0) side[5] = true;
        if (dx > 0 && dy < 0) side[6] = true;
        if (dx < 0 && dy > 0) side[7] = true;
      }
    }
    return (side[0] && side[1]) || (side[2] && side[3]) || (side[4] && side[5]) ||
           (side[6] && side[7]);
  };
  if (keep_points) out.points.reserve(hits.size());
  std::vector<uint8_t> kept_flags(hits.size(), 0);
  for (size_t i = 0; i < hits.size(); ++i) {
    const Hit& hit = hits[i];
    const bool kept = hit.z <= zbuffer.at(hit.x, hit.y) * tolerance && !surrounded(hit);
    kept_flags[i] = kept ? 1 : 0;
    if (!kept) ++out.num_occluded;
    if (keep_points) out.points.push_back({Eigen::Vector2d(hit.u, hit.v), hit.z, kept});
    if (!kept) continue;
    float& z = out.depth.at(hit.x, hit.y);
    if (z == 0.0f || hit.z < z) z = hit.z;
  }
  // Confidence: kept points of the pixel within the tolerance of the pixel's depth.
  for (size_t i = 0; i < hits.size(); ++i) {
    const Hit& hit = hits[i];
    const float z = out.depth.at(hit.x, hit.y);
    if (z > 0 && kept_flags[i] != 0 && hit.z <= z * tolerance) {
      out.confidence.at(hit.x, hit.y) += 1.0f;
    }
  }
  out.num_written = CountValidDepth(out.depth);
  return out;
}

std::vector<Eigen::Vector3f> DepthMapToWorld(const DepthMap& depth, const Camera& camera,
                                             const Rigid3d& sensor_from_world) {
  Check(depth.width == camera.width && depth.height == camera.height, "depth map is ", depth.width,
        "x", depth.height, " but its sensor is ", camera.width, "x", camera.height);
  const Rigid3d world_from_sensor = sensor_from_world.Inverse();
  const Eigen::Matrix3d r = world_from_sensor.rotation.toRotationMatrix();
  std::vector<Eigen::Vector3f> out;
  out.reserve(depth.NumPixels() / 2);
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float z = depth.at(x, y);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const Eigen::Vector2d ray = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d p(ray.x() * z, ray.y() * z, z);
      out.push_back((r * p + world_from_sensor.translation).cast<float>());
    }
  }
  return out;
}

}  // namespace dnd
