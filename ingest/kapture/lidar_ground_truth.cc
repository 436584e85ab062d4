#include "ingest/kapture/lidar_ground_truth.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#ifdef DND_HAVE_PCL
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#endif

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

// Reads and checks the header (every line, before PCL sees the file: PCL crashes on some
// malformed headers, found by fuzzing), then reads the common layout without PCL: "DATA
// binary", x y z as 4-byte floats with count 1, an optional `t` of any scalar type. Returns
// nullopt for other valid layouts (ascii, binary_compressed, other x y z types), which PCL
// reads. Same values as the PCL path.
std::optional<LidarSweep> ReadBinaryPcdFast(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path.string(), ": cannot open point cloud file");
  std::vector<PcdField> fields;
  std::vector<std::string> sizes, types, counts;
  int64_t width = -1, height = -1, points = -1;
  std::string data_kind;
  std::string line;
  int line_number = 0;
  auto bad = [&](const std::string& what) {
    Fail(path.string(), ": PCD header line ", line_number, ": ", what);
  };
  while (data_kind.empty() && line_number < 64 && std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    for (char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) {
        bad("not printable ASCII");
      }
    }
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
      const std::optional<int64_t> v = values.size() == 1 ? ParseInt64(values[0]) : std::nullopt;
      if (!v || *v < 0) bad(key + " needs one non-negative integer");
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = *v;
    } else if (key == "DATA") {
      if (values.size() != 1 ||
          (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed")) {
        bad("DATA must be ascii, binary or binary_compressed");
      }
      data_kind = values[0];
    } else {
      bad("unknown key '" + key.substr(0, 32) + "'");
    }
  }
  if (data_kind.empty()) Fail(path.string(), ": PCD header has no DATA line in its first 64 lines");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size())) {
    bad("FIELDS, SIZE, TYPE and COUNT disagree in length");
  }
  if (width <= 0 || height <= 0 || width > std::numeric_limits<int64_t>::max() / height ||
      points != width * height) {
    bad("POINTS must be WIDTH * HEIGHT > 0");
  }
  const std::streamoff header_bytes = in.tellg();
  if (header_bytes < 0) Fail(path.string(), ": PCD file ends in its header");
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
    if (!size || !count || *count < 1 || *count > 4096 || types[i].size() != 1) {
      bad("field '" + field.name.substr(0, 32) + "' has a bad SIZE, TYPE or COUNT");
    }
    field.size = static_cast<int>(*size);
    field.type = types[i][0];
    field.count = static_cast<int>(*count);
    const bool known = (field.type == 'F' && (field.size == 4 || field.size == 8)) ||
                       ((field.type == 'U' || field.type == 'I') &&
                        (field.size == 1 || field.size == 2 || field.size == 4 || field.size == 8));
    if (!known) bad("field '" + field.name.substr(0, 32) + "' has an unknown SIZE/TYPE");
    field.offset = step;
    step += static_cast<size_t>(field.size) * static_cast<size_t>(field.count);
  }
  const size_t count = static_cast<size_t>(points);
  if (data_kind == "binary") {
    // The header must agree with the file's size before anything is allocated.
    const uintmax_t data_bytes = fs::file_size(path) - static_cast<uintmax_t>(header_bytes);
    if (count > data_bytes / step) {
      Fail(path.string(), ": PCD header says ", points, " points of ", step, " bytes but the ",
           "file holds ", data_bytes, " bytes of data (truncated, or a header that disagrees ",
           "with its size)");
    }
  } else {
    return std::nullopt;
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
  std::string data(count * step, '\0');
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (static_cast<size_t>(in.gcount()) != data.size()) {
    Fail(path.string(), ": cannot read ", data.size(), " bytes of PCD data");
  }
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
  // PCL would print its own complaints to stderr; the error below names the file instead.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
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
