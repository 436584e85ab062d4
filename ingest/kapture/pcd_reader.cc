// The PCD reader of ReadPcdSweep() (declared in lidar_ground_truth.h): every header line is
// checked, and all three encodings (ascii, binary, binary_compressed) are decoded here, so that
// no untrusted byte reaches PCL's parser (fuzzing found two segfaults in pcl::PCDReader on
// malformed headers). PCL is used only for LZF decompression (pcl::lzfDecompress, a bounded
// buffer-to-buffer function) and by ReadPcdSweepWithPcl(), the reference in the tests.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#ifdef DND_HAVE_PCL
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/lzf.h>
#include <pcl/io/pcd_io.h>
#endif

#include "ingest/kapture/lidar_ground_truth.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

// Names PCD writers give the laser index (Velodyne/PCL: ring; Ouster: ring; Hesai: ring;
// Livox/others: laser_id).
bool IsRingName(const std::string& name) {
  return name == "ring" || name == "laser_id" || name == "ring_id";
}

// A ring value as stored (values outside [0, 65535] or not finite become 0).
uint16_t RingOf(double value) {
  if (!std::isfinite(value) || value < 0 || value > 65535) return 0;
  return static_cast<uint16_t>(value);
}

// One field of a PCD header.
struct PcdField {
  std::string name;
  int size = 0;
  char type = 0;
  int count = 1;
  size_t offset = 0;  // bytes from the start of a point (all fields before it)
};

// A checked PCD header.
struct PcdHeader {
  std::vector<PcdField> fields;
  size_t points = 0;
  size_t step = 0;  // bytes of one point
  std::string data_kind;
  std::streamoff header_bytes = 0;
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
  uint64_t bits = 0;
  std::memcpy(&bits, data, static_cast<size_t>(size));
  if (type == 'U') return static_cast<double>(bits);
  const int shift = 64 - 8 * size;
  return static_cast<double>(static_cast<int64_t>(bits << shift) >> shift);
}

// Stores `value` as a field value of type `type` and `size` bytes (integers saturate).
void WritePcdValue(double value, char type, int size, char* data) {
  if (type == 'F' && size == 4) {
    const float v = static_cast<float>(value);
    std::memcpy(data, &v, 4);
    return;
  }
  if (type == 'F') {
    std::memcpy(data, &value, 8);
    return;
  }
  const int bits = 8 * size - (type == 'I' ? 1 : 0);
  // The largest stored value below 2^bits that a double holds exactly (casts stay in range).
  const double high =
      std::min(std::ldexp(1.0, bits) - 1, std::nextafter(std::ldexp(1.0, bits), 0.0));
  const double low = type == 'I' ? -std::ldexp(1.0, bits) : 0.0;
  const double clamped = std::isfinite(value) ? std::min(std::max(value, low), high) : 0.0;
  const uint64_t stored = type == 'I' ? static_cast<uint64_t>(static_cast<int64_t>(clamped))
                                      : static_cast<uint64_t>(clamped);
  std::memcpy(data, &stored, static_cast<size_t>(size));
}

// Reads and checks the header lines up to DATA (at most 64 lines; bare CR and blank lines and
// comments are skipped; anything but printable ASCII is refused).
PcdHeader ReadPcdHeader(std::istream& in, const fs::path& path) {
  PcdHeader header;
  std::vector<std::string> sizes, types, counts;
  int64_t width = -1, height = -1, points = -1;
  std::string line;
  int line_number = 0;
  auto bad = [&](const std::string& what) {
    Fail(path.string(), ": PCD header line ", line_number, ": ", what);
  };
  while (header.data_kind.empty() && line_number < 64 && std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    for (char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) {
        if (c != '\t') bad("not printable ASCII");
      }
    }
    std::istringstream words(line);
    std::string key;
    words >> key;
    std::vector<std::string> values;
    for (std::string value; words >> value;) values.push_back(value);
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (const std::string& name : values) header.fields.push_back({name, 0, 0, 1, 0});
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
      header.data_kind = values[0];
    } else {
      bad("unknown key '" + key.substr(0, 32) + "'");
    }
  }
  if (header.data_kind.empty()) {
    Fail(path.string(), ": PCD header has no DATA line in its first 64 lines");
  }
  if (header.fields.empty() || sizes.size() != header.fields.size() ||
      types.size() != header.fields.size() ||
      (!counts.empty() && counts.size() != header.fields.size())) {
    bad("FIELDS, SIZE, TYPE and COUNT disagree in length");
  }
  if (width <= 0 || height <= 0 || width > std::numeric_limits<int64_t>::max() / height ||
      points != width * height) {
    bad("POINTS must be WIDTH * HEIGHT > 0");
  }
  header.points = static_cast<size_t>(points);
  header.header_bytes = in.tellg();
  if (header.header_bytes < 0) Fail(path.string(), ": PCD file ends in its header");
  for (size_t i = 0; i < header.fields.size(); ++i) {
    PcdField& field = header.fields[i];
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
    field.offset = header.step;
    header.step += static_cast<size_t>(field.size) * static_cast<size_t>(field.count);
  }
  return header;
}

// Reads the points of a "DATA ascii" body into `data` (points x step bytes, point-major):
// one point a line, COUNT values per field; blank lines are skipped.
void ReadAsciiBody(std::istream& in, const PcdHeader& header, uintmax_t body_bytes,
                   const fs::path& path, std::string* data) {
  size_t values_per_point = 0;
  for (const PcdField& field : header.fields) values_per_point += field.count;
  // Every value takes at least one character: a header that promises more is refused before
  // anything is allocated.
  if (header.points > body_bytes / values_per_point) {
    Fail(path.string(), ": PCD header says ", header.points, " points of ", values_per_point,
         " values but the file holds ", body_bytes, " bytes of ascii data (truncated, or a ",
         "header that disagrees with its size)");
  }
  data->assign(header.points * header.step, '\0');
  std::string line;
  size_t point = 0;
  int64_t line_number = 0;
  while (point < header.points && std::getline(in, line)) {
    ++line_number;
    std::vector<std::string> words;
    std::istringstream split(line);
    for (std::string word; split >> word;) words.push_back(word);
    if (words.empty()) continue;
    if (words.size() != values_per_point) {
      Fail(path.string(), ": PCD data line ", line_number, " has ", words.size(),
           " values, the header ", values_per_point);
    }
    size_t w = 0;
    char* base = data->data() + point * header.step;
    for (const PcdField& field : header.fields) {
      for (int c = 0; c < field.count; ++c, ++w) {
        char* end = nullptr;
        const double value = std::strtod(words[w].c_str(), &end);
        if (end == words[w].c_str() || *end != '\0') {
          Fail(path.string(), ": PCD data line ", line_number, ": '", words[w].substr(0, 32),
               "' is not a number");
        }
        WritePcdValue(value, field.type, field.size,
                      base + field.offset + static_cast<size_t>(c) * field.size);
      }
    }
    ++point;
  }
  if (point < header.points) {
    Fail(path.string(), ": PCD data holds ", point, " points, the header ", header.points,
         " (truncated?)");
  }
}

// Reads a "DATA binary_compressed" body (uint32 compressed size, uint32 uncompressed size, LZF
// data holding each field's values for all points in turn) into `data`, point-major.
void ReadCompressedBody(std::istream& in, const PcdHeader& header, uintmax_t body_bytes,
                        const fs::path& path, std::string* data) {
  uint32_t sizes[2] = {0, 0};
  if (body_bytes < 8 || !in.read(reinterpret_cast<char*>(sizes), 8)) {
    Fail(path.string(), ": PCD binary_compressed data has no size fields (truncated?)");
  }
  const uint32_t compressed = sizes[0];
  const uint32_t uncompressed = sizes[1];
  if (compressed > body_bytes - 8) {
    Fail(path.string(), ": PCD binary_compressed data says ", compressed,
         " compressed bytes but the file holds ", body_bytes - 8, " (truncated?)");
  }
  if (header.points > std::numeric_limits<uint32_t>::max() / header.step ||
      uncompressed != header.points * header.step) {
    Fail(path.string(), ": PCD binary_compressed data says ", uncompressed,
         " bytes uncompressed but the header's ", header.points, " points take ",
         header.points * header.step);
  }
  // LZF expands at most 88x (a 3-byte back reference copies at most 264 bytes).
  if (uncompressed / 88 > compressed) {
    Fail(path.string(), ": PCD binary_compressed data: ", compressed, " bytes cannot hold ",
         uncompressed, " uncompressed bytes");
  }
#ifdef DND_HAVE_PCL
  std::string packed(compressed, '\0');
  if (!in.read(packed.data(), compressed)) {
    Fail(path.string(), ": cannot read ", compressed, " bytes of PCD data");
  }
  std::string by_field(uncompressed, '\0');
  const unsigned int got = uncompressed == 0 ? 0
                                             : pcl::lzfDecompress(packed.data(), compressed,
                                                                  by_field.data(), uncompressed);
  if (got != uncompressed) {
    Fail(path.string(), ": PCD binary_compressed data does not decompress to ", uncompressed,
         " bytes (corrupt)");
  }
  data->assign(uncompressed, '\0');
  for (const PcdField& field : header.fields) {
    const size_t bytes = static_cast<size_t>(field.size) * field.count;
    const char* from = by_field.data() + field.offset * header.points;
    for (size_t i = 0; i < header.points; ++i) {
      std::memcpy(data->data() + i * header.step + field.offset, from + i * bytes, bytes);
    }
  }
#else
  (void)in;
  (void)data;
  Fail(path.string(), ": this build has no PCL (LZF) for binary_compressed PCD files");
#endif
}

#ifdef DND_HAVE_PCL
// A PCL field value as double.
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
#endif

}  // namespace

LidarSweep ReadPcdSweep(const fs::path& path) {
  const int64_t file_bytes = FileSizeOrMinusOne(path);
  if (file_bytes < 0) Fail(path.string(), ": point cloud file is missing");
  if (file_bytes == 0) Fail(path.string(), ": point cloud file is empty (0 bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path.string(), ": cannot open point cloud file");
  const PcdHeader header = ReadPcdHeader(in, path);
  const uintmax_t body_bytes =
      static_cast<uintmax_t>(file_bytes) - static_cast<uintmax_t>(header.header_bytes);
  std::string data;
  if (header.data_kind == "binary") {
    // The header must agree with the file's size before anything is allocated.
    if (header.points > body_bytes / header.step) {
      Fail(path.string(), ": PCD header says ", header.points, " points of ", header.step,
           " bytes but the file holds ", body_bytes, " bytes of data (truncated, or a header ",
           "that disagrees with its size)");
    }
    data.assign(header.points * header.step, '\0');
    in.read(data.data(), static_cast<std::streamsize>(data.size()));
    if (static_cast<size_t>(in.gcount()) != data.size()) {
      Fail(path.string(), ": cannot read ", data.size(), " bytes of PCD data");
    }
  } else if (header.data_kind == "ascii") {
    ReadAsciiBody(in, header, body_bytes, path, &data);
  } else {
    ReadCompressedBody(in, header, body_bytes, path, &data);
  }
  const PcdField* fx = nullptr;
  const PcdField* fy = nullptr;
  const PcdField* fz = nullptr;
  const PcdField* ft = nullptr;
  const PcdField* fr = nullptr;
  for (const PcdField& field : header.fields) {
    if (field.name == "x") fx = &field;
    if (field.name == "y") fy = &field;
    if (field.name == "z") fz = &field;
    if (field.name == "t") ft = &field;
    if (IsRingName(field.name) && field.type != 'F' && field.count == 1) fr = &field;
  }
  if (fx == nullptr || fy == nullptr || fz == nullptr) {
    Fail(path.string(), ": PCD has no x, y, z fields");
  }
  const bool time_is_float = ft != nullptr && ft->type == 'F';
  LidarSweep sweep;
  sweep.points.reserve(header.points);
  if (ft != nullptr) sweep.time_offset_ns.reserve(header.points);
  if (fr != nullptr) sweep.ring.reserve(header.points);
  for (size_t i = 0; i < header.points; ++i) {
    const char* base = data.data() + i * header.step;
    const Eigen::Vector3f p(
        static_cast<float>(ReadPcdValue(base + fx->offset, fx->type, fx->size)),
        static_cast<float>(ReadPcdValue(base + fy->offset, fy->type, fy->size)),
        static_cast<float>(ReadPcdValue(base + fz->offset, fz->type, fz->size)));
    if (!p.allFinite()) continue;
    sweep.points.push_back(p);
    if (ft != nullptr) {
      const double t = ReadPcdValue(base + ft->offset, ft->type, ft->size);
      const double ns = time_is_float ? t * 1e9 : t;
      sweep.time_offset_ns.push_back(
          std::isfinite(ns) && std::fabs(ns) < 9e18 ? static_cast<int64_t>(std::llround(ns)) : 0);
    }
    if (fr != nullptr)
      sweep.ring.push_back(RingOf(ReadPcdValue(base + fr->offset, fr->type, fr->size)));
  }
  return sweep;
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
    if (IsRingName(field.name) && field.datatype != pcl::PCLPointField::FLOAT32 &&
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
    if (fr != nullptr) sweep.ring.push_back(RingOf(ReadField(base + fr->offset, fr->datatype)));
  }
  return sweep;
#else
  Fail(path.string(), ": this build has no PCL; cannot read PCD files");
#endif
}

}  // namespace dnd
