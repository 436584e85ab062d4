#include "ingest/kapture/lidar_ground_truth.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#ifdef DND_HAVE_PCL
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#endif

#include "ingest/kapture/lidar_surface.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

// Names PCD writers give the laser index (Velodyne/PCL: ring; Ouster: ring; Hesai: ring;
// Livox/others: laser_id).
bool IsRingFieldName(const std::string& name) {
  return name == "ring" || name == "laser_id" || name == "ring_id";
}

// A ring value as stored (values outside [0, 65535] or not finite become 0).
uint16_t RingValue(double value) {
  if (!std::isfinite(value) || value < 0 || value > 65535) return 0;
  return static_cast<uint16_t>(value);
}

}  // namespace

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

namespace {

// One field of a PCD header.
struct PcdField {
  std::string name;
  int size = 0;
  char type = 0;
  int count = 1;
  size_t offset = 0;
};

// Reads a field value of type `type` ('F', 'U', 'I') and `size` bytes as double.
double ReadPcdValue(const char* data, char type, int size) {
  if (type == 'F' && size == 4) {
    float v;
    std::memcpy(&v, data, 4);
    return v;
  }
  if (type == 'F' && size == 8) {
    double v;
    std::memcpy(&v, data, 8);
    return v;
  }
  if (type == 'U' || type == 'I') {
    uint64_t bits = 0;
    std::memcpy(&bits, data, static_cast<size_t>(size));
    if (type == 'U') return static_cast<double>(bits);
    const int shift = 64 - 8 * size;
    return static_cast<double>(static_cast<int64_t>(bits << shift) >> shift);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// The common layout read without PCL: "DATA binary", x y z as 4-byte floats with count 1, an
// optional `t` of any scalar type, POINTS = WIDTH * HEIGHT, complete data. Returns nullopt for
// anything else (PCL then reads the file and reports problems). Same values as the PCL path.
std::optional<LidarSweep> ReadBinaryPcdFast(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<PcdField> fields;
  std::vector<std::string> sizes, types, counts;
  int64_t width = -1, height = -1, points = -1;
  bool binary = false;
  std::string line;
  for (int line_number = 0; line_number < 64 && std::getline(in, line); ++line_number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    std::vector<std::string> values;
    for (std::string value; words >> value;) values.push_back(value);
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (const std::string& name : values) fields.push_back({name, 0, 0, 1, 0});
    } else if (key == "SIZE") {
      sizes = values;
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      counts = values;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      if (values.size() != 1) return std::nullopt;
      const std::optional<int64_t> v = ParseInt64(values[0]);
      if (!v || *v < 0) return std::nullopt;
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = *v;
    } else if (key == "DATA") {
      binary = values.size() == 1 && values[0] == "binary";
      break;
    } else {
      return std::nullopt;
    }
  }
  if (!binary || fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()) || width <= 0 || height <= 0 ||
      points != width * height) {
    return std::nullopt;
  }
  size_t step = 0;
  const PcdField* fx = nullptr;
  const PcdField* fy = nullptr;
  const PcdField* fz = nullptr;
  const PcdField* ft = nullptr;
  const PcdField* fr = nullptr;
  for (size_t i = 0; i < fields.size(); ++i) {
    PcdField& field = fields[i];
    const std::optional<int64_t> size = ParseInt64(sizes[i]);
    const std::optional<int64_t> count = counts.empty() ? 1 : ParseInt64(counts[i]);
    if (!size || !count || *count < 1 || *count > 4096 || types[i].size() != 1) return std::nullopt;
    field.size = static_cast<int>(*size);
    field.type = types[i][0];
    field.count = static_cast<int>(*count);
    const bool known = (field.type == 'F' && (field.size == 4 || field.size == 8)) ||
                       ((field.type == 'U' || field.type == 'I') &&
                        (field.size == 1 || field.size == 2 || field.size == 4 || field.size == 8));
    if (!known) return std::nullopt;
    field.offset = step;
    step += static_cast<size_t>(field.size) * static_cast<size_t>(field.count);
  }
  for (const PcdField& field : fields) {
    if (field.name == "x") fx = &field;
    if (field.name == "y") fy = &field;
    if (field.name == "z") fz = &field;
    if (field.name == "t") ft = &field;
    if (IsRingFieldName(field.name)) fr = &field;
  }
  if (fr != nullptr && (fr->type == 'F' || fr->count != 1)) fr = nullptr;
  for (const PcdField* f : {fx, fy, fz}) {
    if (f == nullptr || f->type != 'F' || f->size != 4 || f->count != 1) return std::nullopt;
  }
  if (ft != nullptr && ft->count != 1) return std::nullopt;
  const size_t count = static_cast<size_t>(points);
  std::string data(count * step, '\0');
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (static_cast<size_t>(in.gcount()) != data.size()) return std::nullopt;
  const bool time_is_float = ft != nullptr && ft->type == 'F';
  LidarSweep sweep;
  sweep.points.reserve(count);
  if (ft != nullptr) sweep.time_offset_ns.reserve(count);
  if (fr != nullptr) sweep.ring.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const char* base = data.data() + i * step;
    Eigen::Vector3f p;
    std::memcpy(&p.x(), base + fx->offset, 4);
    std::memcpy(&p.y(), base + fy->offset, 4);
    std::memcpy(&p.z(), base + fz->offset, 4);
    if (!p.allFinite()) continue;
    sweep.points.push_back(p);
    if (ft != nullptr) {
      const double t = ReadPcdValue(base + ft->offset, ft->type, ft->size);
      sweep.time_offset_ns.push_back(
          std::isfinite(t) ? static_cast<int64_t>(std::llround(time_is_float ? t * 1e9 : t)) : 0);
    }
    if (fr != nullptr) sweep.ring.push_back(RingValue(ReadPcdValue(base + fr->offset, fr->type, fr->size)));
  }
  return sweep;
}

}  // namespace

LidarSweep ReadPcdSweep(const fs::path& path) {
  const int64_t size = FileSizeOrMinusOne(path);
  if (size < 0) Fail(path.string(), ": point cloud file is missing");
  if (size == 0) Fail(path.string(), ": point cloud file is empty (0 bytes)");
  if (std::optional<LidarSweep> sweep = ReadBinaryPcdFast(path)) return std::move(*sweep);
  return ReadPcdSweepWithPcl(path);
}

LidarSweep ReadPcdSweepWithPcl(const fs::path& path) {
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
  const pcl::PCLPointField* fr = nullptr;
  for (const pcl::PCLPointField& field : cloud.fields) {
    if (field.name == "x") fx = &field;
    if (field.name == "y") fy = &field;
    if (field.name == "z") fz = &field;
    if (field.name == "t") ft = &field;
    if (IsRingFieldName(field.name) && field.datatype != pcl::PCLPointField::FLOAT32 &&
        field.datatype != pcl::PCLPointField::FLOAT64 && field.count == 1) {
      fr = &field;
    }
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
    if (fr != nullptr) sweep.ring.push_back(RingValue(ReadField(base + fr->offset, fr->datatype)));
  }
  return sweep;
#else
  Fail(path.string(), ": this build has no PCL; cannot read PCD files");
#endif
}

std::vector<Eigen::Vector3f> DeskewSweepToWorld(
    const LidarSweep& sweep, int64_t record_timestamp_ns,
    const std::function<std::optional<Rigid3d>(int64_t)>& world_from_lidar_at,
    int64_t* num_without_pose, std::vector<int32_t>* new_index) {
  return DeskewSweepToWorldWith(sweep, record_timestamp_ns, world_from_lidar_at, num_without_pose,
                                new_index);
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
  person.Check();
  dnd::Check(skirt_fraction >= 0 && skirt_fraction <= 1,
             "ground truth: skirt fraction must be in [0, 1]");
  dnd::Check(near_window_s >= 0 && near_window_s <= 10,
             "ground truth: near-time window must be in [0, 10] s");
  dnd::Check(occlusion == "surface" || occlusion == "disc", "ground truth: unknown occlusion test '",
             occlusion, "' (expected surface or disc)");
}

namespace {

// ProjectGroundTruth() over point lists, with the record surfaces of `surfaces` (may be empty).
GroundTruthImage ProjectPoints(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                               const std::vector<const WorldCloud*>& surfaces,
                               const Rigid3d& cam_from_world, const Camera& camera,
                               const GroundTruthProjectionOptions& options, bool keep_points,
                               const InstanceMask* person_mask,
                               std::optional<int64_t> image_time_ns) {
  options.Check();
  GroundTruthImage out;
  const int w = camera.width, h = camera.height;
  out.depth = DepthMap(w, h, 1, 0.0f);
  out.confidence = DepthMap(w, h, 1, 0.0f);
  out.reason = InstanceMask(w, h, 1, 0);
  if (person_mask != nullptr) {
    Check(person_mask->width == w && person_mask->height == h, "ground truth: person mask is ",
          person_mask->width, "x", person_mask->height, " but the camera is ", w, "x", h);
  }
  struct Hit {
    double u, v;
    float z;
    int x, y;
    uint32_t cloud, index;  // which point of which cloud
  };
  // Near-time flags per point of each surface cloud (all near without times).
  const int64_t half_window_ns = static_cast<int64_t>(std::llround(options.near_window_s * 0.5e9));
  const bool timed = image_time_ns.has_value() && options.near_window_s > 0 && !surfaces.empty();
  std::vector<std::vector<uint8_t>> near_time(surfaces.size());
  bool any_far = false;
  for (size_t c = 0; c < surfaces.size(); ++c) {
    const WorldCloud& cloud = *surfaces[c];
    std::vector<uint8_t>& near = near_time[c];
    near.assign(cloud.points.size(), 1);
    if (!timed || cloud.time_ns.size() != cloud.points.size()) continue;
    for (size_t i = 0; i < near.size(); ++i) {
      near[i] = std::abs(cloud.time_ns[i] - *image_time_ns) <= half_window_ns ? 1 : 0;
      any_far = any_far || near[i] == 0;
    }
  }
  auto is_near = [&](uint32_t cloud, uint32_t index) {
    return cloud >= near_time.size() || near_time[cloud][index] != 0;
  };
  std::vector<Hit> hits;
  const Eigen::Matrix3d r = cam_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d t = cam_from_world.translation;
  const bool pinhole = camera.IsPinhole();
  const double fx = camera.FocalX(), fy = camera.FocalY();
  const double cx = camera.PrincipalX(), cy = camera.PrincipalY();
  size_t total = 0;
  for (const std::vector<Eigen::Vector3f>* cloud : clouds) total += cloud->size();
  hits.reserve(total / 4);
  // Depth row of cam_from_world, for an early rejection of points behind the camera (with a
  // margin, so that the exact test below decides every point near the limit).
  // For pinhole cameras also of points far outside the image sides (margin 0.5 px).
  const double r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2), tz = t.z();
  const double r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2), tx = t.x();
  const double r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2), ty = t.y();
  const double reject_below = options.min_depth_m - 1e-6 * (1.0 + std::abs(options.min_depth_m));
  const double margin_px = 0.5;
  for (size_t cloud_index = 0; cloud_index < clouds.size(); ++cloud_index) {
    const std::vector<Eigen::Vector3f>* cloud = clouds[cloud_index];
    out.num_input += static_cast<int64_t>(cloud->size());
    for (size_t point_index = 0; point_index < cloud->size(); ++point_index) {
      const Eigen::Vector3f& pw = (*cloud)[point_index];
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
                      static_cast<int>(pixel.y()), static_cast<uint32_t>(cloud_index),
                      static_cast<uint32_t>(point_index)});
    }
  }
  out.num_in_view = static_cast<int64_t>(hits.size());
  // Row order (a stable counting sort by y) makes the per-pixel passes below walk the maps
  // sequentially; every result is independent of the order of the hits (minima, counts, per-hit
  // tests), and `points` keeps the projection order.
  if (!keep_points && hits.size() > 1024) {
    std::vector<uint32_t> row_start(static_cast<size_t>(h) + 1, 0);
    for (const Hit& hit : hits) ++row_start[static_cast<size_t>(hit.y) + 1];
    for (int y = 0; y < h; ++y) row_start[y + 1] += row_start[y];
    std::vector<Hit> sorted(hits.size());
    for (const Hit& hit : hits) sorted[row_start[hit.y]++] = hit;
    hits.swap(sorted);
  }
  // z-buffer: the nearest point within the disc radius of each pixel (spread from the points
  // themselves; min is exact, so this equals spreading each pixel's nearest point).
  DepthMap zbuffer(w, h, 1, std::numeric_limits<float>::infinity());
  const int radius = static_cast<int>(std::floor(options.zbuffer_radius_px));
  std::vector<std::pair<int, int>> disc;
  const double r2 = options.zbuffer_radius_px * options.zbuffer_radius_px;
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy <= r2) disc.emplace_back(dx, dy);
    }
  }
  for (const Hit& hit : hits) {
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
      if ((side[0] && side[1]) || (side[2] && side[3]) || (side[4] && side[5]) ||
          (side[6] && side[7])) {
        return true;
      }
    }
    return (side[0] && side[1]) || (side[2] && side[3]) || (side[4] && side[5]) ||
           (side[6] && side[7]);
  };
  const bool surface_test = options.occlusion == "surface" && !surfaces.empty();
  const DepthMap surface =
      surface_test ? RasterizeSurfaces(surfaces, cam_from_world, camera, options.min_depth_m,
                                       128.0, nullptr, nullptr,
                                       options.skirt_fraction > 0 && !options.dense_from_surface,
                                       options.skirt_fraction)
                   : DepthMap();
  std::vector<uint8_t> kept_flags(hits.size(), 0);
  for (size_t i = 0; i < hits.size(); ++i) {
    const Hit& hit = hits[i];
    const bool point_tests = hit.z <= zbuffer.at(hit.x, hit.y) * tolerance && !surrounded(hit);
    const bool surface_visible = !surface_test || hit.z <= surface.at(hit.x, hit.y) * tolerance;
    kept_flags[i] = point_tests && surface_visible ? 1 : 0;
    if (!point_tests) out.reason.at(hit.x, hit.y) |= kGtReasonHiddenByPoints;
    if (point_tests && !surface_visible) {
      ++out.num_hidden_by_surface;
      out.reason.at(hit.x, hit.y) |= kGtReasonHiddenBySurface;
    }
  }
  // Transient test: a far-time point lies in free space at the image time when a sensor saw a
  // near-time surface beyond it in its direction (free-space carving in the sensor's own view).
  if (surface_test && timed && any_far) {
    std::vector<SensorRangeImage> views;
    for (size_t c = 0; c < surfaces.size(); ++c) {
      views.emplace_back(*surfaces[c], &near_time[c]);
      if (views.back().empty()) views.pop_back();
    }
    for (size_t i = 0; i < hits.size() && !views.empty(); ++i) {
      const Hit& hit = hits[i];
      if (kept_flags[i] == 0 || is_near(hit.cloud, hit.index)) continue;
      const Eigen::Vector3f& world_point = surfaces[hit.cloud]->points[hit.index];
      for (const SensorRangeImage& view : views) {
        if (!view.SeesBeyond(world_point, options.occlusion_tolerance)) continue;
        kept_flags[i] = 0;
        ++out.num_transient;
        out.reason.at(hit.x, hit.y) |= kGtReasonTransient;
        break;
      }
    }
  }
  // Person-instance test: on each instance's pixels only its nearest depth cluster is kept.
  std::map<uint16_t, PersonDepthRange> person_ranges;
  const bool person_test = person_mask != nullptr && options.person.enabled;
  if (person_test) {
    std::vector<std::pair<uint16_t, float>> instance_depths;
    for (size_t i = 0; i < hits.size(); ++i) {
      const uint16_t id = person_mask->at(hits[i].x, hits[i].y);
      if (kept_flags[i] != 0 && id != 0 && is_near(hits[i].cloud, hits[i].index)) {
        instance_depths.emplace_back(id, hits[i].z);
      }
    }
    person_ranges = NearestPersonClusters(std::move(instance_depths), options.person);
    for (size_t i = 0; i < hits.size(); ++i) {
      const Hit& hit = hits[i];
      const uint16_t id = person_mask->at(hit.x, hit.y);
      if (kept_flags[i] == 0 || id == 0) continue;
      const auto range = person_ranges.find(id);
      if (!is_near(hit.cloud, hit.index) || range == person_ranges.end() ||
          hit.z * tolerance < range->second.near_m ||
          hit.z > range->second.far_m * tolerance) {
        kept_flags[i] = 0;
        ++out.num_person_dropped;
        out.reason.at(hit.x, hit.y) |= kGtReasonPersonDropped;
      }
    }
  }
  // Band beside each instance: that instance's returns from other moments of the window.
  if (person_test && options.person.band_m > 0 && !person_ranges.empty()) {
    const NearestPersonMap nearest = ComputeNearestPerson(*person_mask);
    const double focal = 0.5 * (camera.FocalX() + camera.FocalY());
    for (size_t i = 0; i < hits.size(); ++i) {
      const Hit& hit = hits[i];
      const size_t pixel = static_cast<size_t>(hit.y) * w + hit.x;
      const uint16_t id = nearest.id.data[pixel];
      if (kept_flags[i] == 0 || person_mask->data[pixel] != 0 || id == 0) continue;
      const auto range = person_ranges.find(id);
      if (range == person_ranges.end()) continue;
      const double band_px = focal * options.person.band_m / range->second.near_m;
      if (nearest.distance_px[pixel] > band_px) continue;
      if (hit.z * tolerance >= range->second.near_m && hit.z <= range->second.far_m * tolerance) {
        kept_flags[i] = 0;
        ++out.num_person_dropped;
        out.reason.at(hit.x, hit.y) |= kGtReasonPersonDropped;
      }
    }
  }
  if (keep_points) out.points.reserve(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) {
    const Hit& hit = hits[i];
    const bool kept = kept_flags[i] != 0;
    if (!kept) ++out.num_occluded;
    if (keep_points) out.points.push_back({Eigen::Vector2d(hit.u, hit.v), hit.z, kept});
    if (!kept) continue;
    out.reason.at(hit.x, hit.y) |= kGtReasonPoint;
    float& z = out.depth.at(hit.x, hit.y);
    if (z == 0.0f) ++out.num_written;
    if (z == 0.0f || hit.z < z) z = hit.z;
  }
  // Dense surfaces (depth cameras): the nearest surface is the depth wherever one exists.
  if (options.dense_from_surface && surface_test) {
    for (size_t k = 0; k < surface.data.size(); ++k) {
      const float z = surface.data[k];
      if (!std::isfinite(z) || z > options.max_depth_m) continue;
      if (out.depth.data[k] == 0.0f) ++out.num_written;
      out.depth.data[k] = z;
      out.reason.data[k] |= kGtReasonSurface;
    }
  }
  // Person fill: empty person pixels take the depth of their instance's own surface.
  if (person_test && options.person.fill && !surfaces.empty() && !options.dense_from_surface) {
    std::vector<std::vector<uint16_t>> vertex_instance(surfaces.size());
    for (size_t c = 0; c < surfaces.size(); ++c) {
      vertex_instance[c].assign(surfaces[c]->points.size(), 0);
    }
    for (size_t i = 0; i < hits.size(); ++i) {
      const uint16_t id = person_mask->at(hits[i].x, hits[i].y);
      if (kept_flags[i] != 0 && id != 0) vertex_instance[hits[i].cloud][hits[i].index] = id;
    }
    const DepthMap fill = RasterizeInstanceSurfaces(surfaces, vertex_instance, *person_mask,
                                                    cam_from_world, camera, options.min_depth_m);
    for (size_t k = 0; k < fill.data.size(); ++k) {
      if (fill.data[k] > 0 && out.depth.data[k] == 0.0f) {
        out.depth.data[k] = fill.data[k];
        out.reason.data[k] |= kGtReasonPersonFilled;
        ++out.num_person_filled;
      }
    }
  }
  // Confidence: kept points of the pixel within the tolerance of the pixel's depth.
  for (size_t i = 0; i < hits.size(); ++i) {
    const Hit& hit = hits[i];
    const float z = out.depth.at(hit.x, hit.y);
    if (z > 0 && kept_flags[i] != 0 && hit.z <= z * tolerance) {
      out.confidence.at(hit.x, hit.y) += 1.0f;
    }
  }
  return out;
}

}  // namespace

GroundTruthImage ProjectGroundTruth(const std::vector<const std::vector<Eigen::Vector3f>*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options, bool keep_points) {
  return ProjectPoints(clouds, {}, cam_from_world, camera, options, keep_points, nullptr,
                       std::nullopt);
}

GroundTruthImage ProjectGroundTruth(const std::vector<const WorldCloud*>& clouds,
                                    const Rigid3d& cam_from_world, const Camera& camera,
                                    const GroundTruthProjectionOptions& options, bool keep_points,
                                    const InstanceMask* person_mask,
                                    std::optional<int64_t> image_time_ns) {
  std::vector<const std::vector<Eigen::Vector3f>*> points;
  points.reserve(clouds.size());
  for (const WorldCloud* cloud : clouds) points.push_back(&cloud->points);
  return ProjectPoints(points, clouds, cam_from_world, camera, options, keep_points, person_mask,
                       image_time_ns);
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
