#include "ingest/colmap/colmap_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <limits>
#include <sstream>

#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

int64_t ColmapModel::NumObservations() const {
  int64_t count = 0;
  for (const auto& [id, point] : points3d) count += static_cast<int64_t>(point.track.size());
  return count;
}

const ColmapImage* ColmapModel::FindImageByName(const std::string& name) const {
  for (const auto& [id, image] : images) {
    if (image.name == name) return &image;
  }
  return nullptr;
}

void ColmapModel::CheckConsistency(const std::string& source) const {
  for (const auto& [id, image] : images) {
    if (cameras.count(image.camera_id) == 0) {
      Fail(source, ": image ", id, " (", image.name, ") uses unknown camera ", image.camera_id);
    }
    for (size_t i = 0; i < image.points2d.size(); ++i) {
      const int64_t pid = image.points2d[i].point3d_id;
      if (pid >= 0 && points3d.count(pid) == 0) {
        Fail(source, ": image ", id, " point2D ", i, " observes unknown 3D point ", pid);
      }
    }
  }
  for (const auto& [id, point] : points3d) {
    for (const ColmapTrackElement& element : point.track) {
      const auto image = images.find(element.image_id);
      if (image == images.end()) {
        Fail(source, ": point ", id, " has a track element in unknown image ", element.image_id);
      }
      if (element.point2d_idx < 0 ||
          element.point2d_idx >= static_cast<int64_t>(image->second.points2d.size())) {
        Fail(source, ": point ", id, " refers to point2D ", element.point2d_idx, " of image ",
             element.image_id, " which has ", image->second.points2d.size());
      }
      if (image->second.points2d[element.point2d_idx].point3d_id != id) {
        Fail(source, ": point ", id, " and image ", element.image_id, " point2D ",
             element.point2d_idx, " do not refer to each other");
      }
    }
  }
}

namespace {

// ---- text ----

struct TextLines {
  fs::path path;
  std::vector<std::string> lines;
  size_t next = 0;

  // Returns the next non-comment line (blank lines are data in images.txt: an image without
  // points has an empty second line), or false at the end.
  bool Next(std::string* line, int* number, bool keep_blank) {
    while (next < lines.size()) {
      const std::string_view text = Trim(lines[next]);
      ++next;
      if (!text.empty() && text.front() == '#') continue;
      if (text.empty() && !keep_blank) continue;
      *line = std::string(text);
      *number = static_cast<int>(next);
      return true;
    }
    return false;
  }
};

int64_t ToInt(const std::string& text, const fs::path& path, int line, const char* what) {
  const std::optional<int64_t> value = ParseInt64(text);
  if (!value) Fail(path.string(), ":", line, ": ", what, " '", text, "' is not an integer");
  return *value;
}

double ToDouble(const std::string& text, const fs::path& path, int line, const char* what) {
  const std::optional<double> value = ParseDouble(text);
  if (!value || !std::isfinite(*value)) {
    Fail(path.string(), ":", line, ": ", what, " '", text, "' is not a finite number");
  }
  return *value;
}

std::string FormatDouble(double value) {
  std::ostringstream out;
  out << std::setprecision(17) << value;
  return out.str();
}

}  // namespace

ColmapModel ReadColmapModelText(const fs::path& dir) {
  ColmapModel model;
  {
    TextLines file{dir / "cameras.txt", ReadLines(dir / "cameras.txt")};
    std::string line;
    int number = 0;
    while (file.Next(&line, &number, false)) {
      const std::vector<std::string> f = SplitWhitespace(line);
      if (f.size() < 4) Fail(file.path.string(), ":", number, ": expected CAMERA_ID MODEL W H ...");
      const int64_t id = ToInt(f[0], file.path, number, "CAMERA_ID");
      CameraModelId camera_model;
      try {
        camera_model = CameraModelFromName(f[1]);
      } catch (const Error& error) {
        Fail(file.path.string(), ":", number, ": ", error.what());
      }
      std::vector<double> params;
      for (size_t i = 4; i < f.size(); ++i)
        params.push_back(ToDouble(f[i], file.path, number, "PARAM"));
      try {
        model.cameras[id] =
            Camera::Create(camera_model, static_cast<int>(ToInt(f[2], file.path, number, "WIDTH")),
                           static_cast<int>(ToInt(f[3], file.path, number, "HEIGHT")), params);
      } catch (const Error& error) {
        Fail(file.path.string(), ":", number, ": ", error.what());
      }
    }
  }
  {
    TextLines file{dir / "images.txt", ReadLines(dir / "images.txt")};
    std::string line;
    int number = 0;
    while (file.Next(&line, &number, false)) {
      const std::vector<std::string> f = SplitWhitespace(line);
      if (f.size() != 10) {
        Fail(file.path.string(), ":", number,
             ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields), got ", f.size(),
             " (names with spaces are not supported)");
      }
      ColmapImage image;
      image.image_id = ToInt(f[0], file.path, number, "IMAGE_ID");
      double v[7];
      for (int i = 0; i < 7; ++i) v[i] = ToDouble(f[1 + i], file.path, number, "pose value");
      try {
        image.cam_from_world = Rigid3d::FromWxyz(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
      } catch (const Error& error) {
        Fail(file.path.string(), ":", number, ": ", error.what());
      }
      image.camera_id = ToInt(f[8], file.path, number, "CAMERA_ID");
      image.name = f[9];
      std::string points_line;
      int points_number = number + 1;
      if (!file.Next(&points_line, &points_number, true)) points_line.clear();
      const std::vector<std::string> p = SplitWhitespace(points_line);
      if (p.size() % 3 != 0) {
        Fail(file.path.string(), ":", points_number,
             ": POINTS2D must be triples (X Y POINT3D_ID), got ", p.size(), " values");
      }
      image.points2d.resize(p.size() / 3);
      for (size_t i = 0; i < image.points2d.size(); ++i) {
        image.points2d[i].xy =
            Eigen::Vector2d(ToDouble(p[3 * i], file.path, points_number, "X"),
                            ToDouble(p[3 * i + 1], file.path, points_number, "Y"));
        image.points2d[i].point3d_id = ToInt(p[3 * i + 2], file.path, points_number, "POINT3D_ID");
      }
      if (model.images.count(image.image_id) != 0) {
        Fail(file.path.string(), ":", number, ": duplicate IMAGE_ID ", image.image_id);
      }
      model.images[image.image_id] = std::move(image);
    }
  }
  {
    TextLines file{dir / "points3D.txt", ReadLines(dir / "points3D.txt")};
    std::string line;
    int number = 0;
    while (file.Next(&line, &number, false)) {
      const std::vector<std::string> f = SplitWhitespace(line);
      if (f.size() < 8 || (f.size() - 8) % 2 != 0) {
        Fail(file.path.string(), ":", number,
             ": expected POINT3D_ID X Y Z R G B ERROR then (IMAGE_ID POINT2D_IDX) pairs");
      }
      ColmapPoint3D point;
      point.point3d_id = ToInt(f[0], file.path, number, "POINT3D_ID");
      point.xyz = Eigen::Vector3d(ToDouble(f[1], file.path, number, "X"),
                                  ToDouble(f[2], file.path, number, "Y"),
                                  ToDouble(f[3], file.path, number, "Z"));
      for (int c = 0; c < 3; ++c) {
        const int64_t value = ToInt(f[4 + c], file.path, number, "colour");
        if (value < 0 || value > 255)
          Fail(file.path.string(), ":", number, ": colour out of 0..255");
        point.rgb[c] = static_cast<uint8_t>(value);
      }
      point.error = ToDouble(f[7], file.path, number, "ERROR");
      for (size_t i = 8; i + 1 < f.size(); i += 2) {
        point.track.push_back({ToInt(f[i], file.path, number, "IMAGE_ID"),
                               ToInt(f[i + 1], file.path, number, "POINT2D_IDX")});
      }
      if (model.points3d.count(point.point3d_id) != 0) {
        Fail(file.path.string(), ":", number, ": duplicate POINT3D_ID ", point.point3d_id);
      }
      model.points3d[point.point3d_id] = std::move(point);
    }
  }
  model.CheckConsistency(dir.string());
  return model;
}

void WriteColmapModelText(const ColmapModel& model, const fs::path& dir) {
  CreateDirectories(dir);
  {
    std::ostringstream out;
    out << "# Camera list with one line of data per camera:\n"
        << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
        << "# Number of cameras: " << model.cameras.size() << "\n";
    for (const auto& [id, camera] : model.cameras) {
      out << id << " " << CameraModelName(camera.model) << " " << camera.width << " "
          << camera.height;
      for (double p : camera.params) out << " " << FormatDouble(p);
      out << "\n";
    }
    WriteFileAtomic(dir / "cameras.txt", out.str());
  }
  {
    std::ostringstream out;
    out << "# Image list with two lines of data per image:\n"
        << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
        << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
        << "# Number of images: " << model.images.size() << "\n";
    for (const auto& [id, image] : model.images) {
      const Rigid3d& pose = image.cam_from_world;
      out << id << " " << FormatDouble(pose.rotation.w()) << " " << FormatDouble(pose.rotation.x())
          << " " << FormatDouble(pose.rotation.y()) << " " << FormatDouble(pose.rotation.z()) << " "
          << FormatDouble(pose.translation.x()) << " " << FormatDouble(pose.translation.y()) << " "
          << FormatDouble(pose.translation.z()) << " " << image.camera_id << " " << image.name
          << "\n";
      for (size_t i = 0; i < image.points2d.size(); ++i) {
        const ColmapPoint2D& p = image.points2d[i];
        out << (i == 0 ? "" : " ") << FormatDouble(p.xy.x()) << " " << FormatDouble(p.xy.y()) << " "
            << p.point3d_id;
      }
      out << "\n";
    }
    WriteFileAtomic(dir / "images.txt", out.str());
  }
  {
    std::ostringstream out;
    out << "# 3D point list with one line of data per point:\n"
        << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
        << "# Number of points: " << model.points3d.size() << "\n";
    for (const auto& [id, point] : model.points3d) {
      out << id << " " << FormatDouble(point.xyz.x()) << " " << FormatDouble(point.xyz.y()) << " "
          << FormatDouble(point.xyz.z()) << " " << int(point.rgb[0]) << " " << int(point.rgb[1])
          << " " << int(point.rgb[2]) << " " << FormatDouble(point.error);
      for (const ColmapTrackElement& e : point.track)
        out << " " << e.image_id << " " << e.point2d_idx;
      out << "\n";
    }
    WriteFileAtomic(dir / "points3D.txt", out.str());
  }
}

namespace {

// ---- binary ----

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path), bytes_(ReadFileToString(path)) {}

  template <typename T>
  T Read() {
    if (pos_ + sizeof(T) > bytes_.size()) {
      Fail(path_.string(), ": truncated at byte ", pos_, " (file has ", bytes_.size(), ")");
    }
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string ReadCString() {
    const size_t end = bytes_.find('\0', pos_);
    if (end == std::string::npos) Fail(path_.string(), ": unterminated name at byte ", pos_);
    std::string out = bytes_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  // Checks that `count` elements of at least `element_bytes` can follow.
  void CheckCount(uint64_t count, size_t element_bytes) const {
    if (count > (bytes_.size() - pos_) / std::max<size_t>(element_bytes, 1)) {
      Fail(path_.string(), ": count ", count, " at byte ", pos_, " exceeds the file size");
    }
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::string bytes_;
  size_t pos_ = 0;
};

class BinaryWriter {
 public:
  template <typename T>
  void Write(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void WriteCString(const std::string& text) {
    bytes_.append(text);
    bytes_.push_back('\0');
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

}  // namespace

ColmapModel ReadColmapModelBinary(const fs::path& dir) {
  ColmapModel model;
  {
    BinaryReader in(dir / "cameras.bin");
    const uint64_t count = in.Read<uint64_t>();
    in.CheckCount(count, 24);
    for (uint64_t i = 0; i < count; ++i) {
      const int32_t id = in.Read<int32_t>();
      const int32_t model_id = in.Read<int32_t>();
      const uint64_t width = in.Read<uint64_t>();
      const uint64_t height = in.Read<uint64_t>();
      CameraModelId camera_model;
      try {
        camera_model = CameraModelFromId(model_id);
      } catch (const Error& error) {
        Fail(in.path().string(), ": camera ", id, ": ", error.what());
      }
      std::vector<double> params(CameraModelNumParams(camera_model));
      for (double& p : params) p = in.Read<double>();
      if (width == 0 || height == 0 || width > 1000000 || height > 1000000) {
        Fail(in.path().string(), ": camera ", id, ": invalid size ", width, "x", height);
      }
      model.cameras[id] =
          Camera::Create(camera_model, static_cast<int>(width), static_cast<int>(height), params);
    }
  }
  {
    BinaryReader in(dir / "images.bin");
    const uint64_t count = in.Read<uint64_t>();
    in.CheckCount(count, 72);
    for (uint64_t i = 0; i < count; ++i) {
      ColmapImage image;
      image.image_id = in.Read<int32_t>();
      double v[7];
      for (double& x : v) x = in.Read<double>();
      try {
        image.cam_from_world = Rigid3d::FromWxyz(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
      } catch (const Error& error) {
        Fail(in.path().string(), ": image ", image.image_id, ": ", error.what());
      }
      image.camera_id = in.Read<int32_t>();
      image.name = in.ReadCString();
      const uint64_t num_points = in.Read<uint64_t>();
      in.CheckCount(num_points, 24);
      image.points2d.resize(num_points);
      for (ColmapPoint2D& p : image.points2d) {
        p.xy.x() = in.Read<double>();
        p.xy.y() = in.Read<double>();
        p.point3d_id = in.Read<int64_t>();
      }
      model.images[image.image_id] = std::move(image);
    }
  }
  {
    BinaryReader in(dir / "points3D.bin");
    const uint64_t count = in.Read<uint64_t>();
    in.CheckCount(count, 43);
    for (uint64_t i = 0; i < count; ++i) {
      ColmapPoint3D point;
      point.point3d_id = static_cast<int64_t>(in.Read<uint64_t>());
      for (int c = 0; c < 3; ++c) point.xyz[c] = in.Read<double>();
      for (int c = 0; c < 3; ++c) point.rgb[c] = in.Read<uint8_t>();
      point.error = in.Read<double>();
      const uint64_t length = in.Read<uint64_t>();
      in.CheckCount(length, 8);
      point.track.resize(length);
      for (ColmapTrackElement& e : point.track) {
        e.image_id = in.Read<int32_t>();
        e.point2d_idx = in.Read<int32_t>();
      }
      model.points3d[point.point3d_id] = std::move(point);
    }
  }
  model.CheckConsistency(dir.string());
  return model;
}

void WriteColmapModelBinary(const ColmapModel& model, const fs::path& dir) {
  CreateDirectories(dir);
  {
    BinaryWriter out;
    out.Write<uint64_t>(model.cameras.size());
    for (const auto& [id, camera] : model.cameras) {
      out.Write<int32_t>(static_cast<int32_t>(id));
      out.Write<int32_t>(static_cast<int32_t>(camera.model));
      out.Write<uint64_t>(static_cast<uint64_t>(camera.width));
      out.Write<uint64_t>(static_cast<uint64_t>(camera.height));
      for (double p : camera.params) out.Write<double>(p);
    }
    WriteFileAtomic(dir / "cameras.bin", out.bytes());
  }
  {
    BinaryWriter out;
    out.Write<uint64_t>(model.images.size());
    for (const auto& [id, image] : model.images) {
      out.Write<int32_t>(static_cast<int32_t>(id));
      const Rigid3d& pose = image.cam_from_world;
      for (double v : {pose.rotation.w(), pose.rotation.x(), pose.rotation.y(), pose.rotation.z(),
                       pose.translation.x(), pose.translation.y(), pose.translation.z()}) {
        out.Write<double>(v);
      }
      out.Write<int32_t>(static_cast<int32_t>(image.camera_id));
      out.WriteCString(image.name);
      out.Write<uint64_t>(image.points2d.size());
      for (const ColmapPoint2D& p : image.points2d) {
        out.Write<double>(p.xy.x());
        out.Write<double>(p.xy.y());
        out.Write<int64_t>(p.point3d_id);
      }
    }
    WriteFileAtomic(dir / "images.bin", out.bytes());
  }
  {
    BinaryWriter out;
    out.Write<uint64_t>(model.points3d.size());
    for (const auto& [id, point] : model.points3d) {
      out.Write<uint64_t>(static_cast<uint64_t>(id));
      for (int c = 0; c < 3; ++c) out.Write<double>(point.xyz[c]);
      for (int c = 0; c < 3; ++c) out.Write<uint8_t>(point.rgb[c]);
      out.Write<double>(point.error);
      out.Write<uint64_t>(point.track.size());
      for (const ColmapTrackElement& e : point.track) {
        out.Write<int32_t>(static_cast<int32_t>(e.image_id));
        out.Write<int32_t>(static_cast<int32_t>(e.point2d_idx));
      }
    }
    WriteFileAtomic(dir / "points3D.bin", out.bytes());
  }
}

ColmapModel ReadColmapModel(const fs::path& dir) {
  if (!fs::is_directory(dir)) Fail(dir.string(), ": COLMAP model folder does not exist");
  if (fs::exists(dir / "cameras.bin") && fs::exists(dir / "images.bin") &&
      fs::exists(dir / "points3D.bin")) {
    return ReadColmapModelBinary(dir);
  }
  if (fs::exists(dir / "cameras.txt") && fs::exists(dir / "images.txt") &&
      fs::exists(dir / "points3D.txt")) {
    return ReadColmapModelText(dir);
  }
  Fail(dir.string(), ": no COLMAP model (need cameras, images and points3D as .bin or .txt)");
}

ReprojectionStats ComputeReprojectionStats(const ColmapModel& model) {
  ReprojectionStats stats;
  double sum = 0, sum_column = 0, sum_per_point = 0;
  int64_t points_with_track = 0;
  for (const auto& [id, point] : model.points3d) {
    double point_sum = 0;
    for (const ColmapTrackElement& e : point.track) {
      const ColmapImage& image = model.images.at(e.image_id);
      const Camera& camera = model.cameras.at(image.camera_id);
      const Eigen::Vector3d p = image.cam_from_world * point.xyz;
      const Eigen::Vector2d projected = camera.ImgFromCam(p);
      const double error = (projected - image.points2d.at(e.point2d_idx).xy).norm();
      sum += error;
      point_sum += error;
      ++stats.num_observations;
    }
    if (!point.track.empty()) {
      sum_per_point += point_sum / point.track.size();
      sum_column += point.error;
      ++points_with_track;
    }
  }
  if (stats.num_observations > 0) stats.mean_per_observation_px = sum / stats.num_observations;
  if (points_with_track > 0) {
    stats.mean_error_column_px = sum_column / points_with_track;
    stats.mean_per_point_px = sum_per_point / points_with_track;
  }
  return stats;
}

double MaxTriangulationAngleDeg(const ColmapModel& model, const ColmapPoint3D& point) {
  std::vector<Eigen::Vector3d> rays;
  for (const ColmapTrackElement& e : point.track) {
    const auto image = model.images.find(e.image_id);
    if (image == model.images.end()) continue;
    const Eigen::Vector3d ray = ProjectionCenter(image->second.cam_from_world) - point.xyz;
    if (ray.norm() > 0) rays.push_back(ray.normalized());
  }
  double best_cos = 1.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    for (size_t j = i + 1; j < rays.size(); ++j)
      best_cos = std::min(best_cos, rays[i].dot(rays[j]));
  }
  return std::acos(std::clamp(best_cos, -1.0, 1.0)) * 180.0 / M_PI;
}

std::string ColmapModelHash(const fs::path& dir) {
  const bool binary = fs::exists(dir / "cameras.bin");
  Sha256 digest;
  for (const char* stem : {"cameras", "images", "points3D"}) {
    const fs::path path = dir / (std::string(stem) + (binary ? ".bin" : ".txt"));
    const std::string bytes = ReadFileToString(path);
    digest.Update(bytes.data(), bytes.size());
  }
  return digest.HexDigest();
}

}  // namespace dnd
