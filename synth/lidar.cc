#include "synth/lidar.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <optional>

#include "synth/random.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/string_util.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr size_t kPointBytes = 22;

}  // namespace

std::vector<LidarPoint> CastLidarSweep(const SynthScene& scene, const RigLidar& lidar,
                                       const RigTrajectory& trajectory, double start_s,
                                       uint64_t noise_seed, int num_threads, bool include_people) {
  const int columns = lidar.NumColumns();
  const int rings = lidar.num_rings;
  const double column_period = 1.0 / (lidar.rotation_hz * columns);
  const Rigid3d rig_from_lidar = lidar.lidar_from_rig.Inverse();
  std::vector<std::optional<LidarPoint>> slots(static_cast<size_t>(columns) * rings);
  ParallelFor(static_cast<size_t>(columns), num_threads, [&](size_t column_index) {
    const int64_t column = static_cast<int64_t>(column_index);
    thread_local std::vector<Eigen::Vector3d> origins, directions, directions_lidar;
    thread_local std::vector<double> times;
    thread_local std::vector<float> stored;
    thread_local std::vector<RayHit> hits;
    origins.resize(rings);
    directions.resize(rings);
    directions_lidar.resize(rings);
    times.resize(rings);
    stored.resize(rings);
    hits.resize(rings);
    for (int laser = 0; laser < rings; ++laser) {
      const double t_exact = column * column_period + laser * lidar.laser_interval_s;
      stored[laser] = static_cast<float>(t_exact);
      const double t = static_cast<double>(stored[laser]);
      const double azimuth = 2 * kPi * lidar.rotation_hz * t;
      const double elevation = lidar.RingElevationDeg(lidar.RingOfLaser(laser)) * kPi / 180.0;
      directions_lidar[laser] =
          Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                          std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      times[laser] = start_s + t;
      const Rigid3d world_from_lidar = trajectory.WorldFromRig(times[laser]) * rig_from_lidar;
      origins[laser] = world_from_lidar.translation;
      directions[laser] = world_from_lidar.rotation * directions_lidar[laser];
    }
    scene.CastRays(origins.data(), directions.data(), times.data(), rings, !include_people,
                   lidar.max_range_m * 1.5, hits.data());
    for (int laser = 0; laser < rings; ++laser) {
      const RayHit& hit = hits[laser];
      if (!hit.hit) continue;
      double range = hit.distance_m;
      if (lidar.range_noise_sigma_m > 0) {
        Rng rng(Hash3(noise_seed, static_cast<uint64_t>(column), static_cast<uint64_t>(laser)));
        range += lidar.range_noise_sigma_m * rng.Normal();
      }
      if (range < lidar.min_range_m || range > lidar.max_range_m) continue;
      Eigen::Vector3f albedo;
      scene.Shade(hit, directions[laser], times[laser], hit.distance_m * 0.0035, &albedo, nullptr);
      const double luma = 0.2126 * albedo.x() + 0.7152 * albedo.y() + 0.0722 * albedo.z();
      const double incidence = std::abs(hit.normal_world.dot(directions[laser]));
      LidarPoint point;
      const Eigen::Vector3d p = directions_lidar[laser] * range;
      point.x = static_cast<float>(p.x());
      point.y = static_cast<float>(p.y());
      point.z = static_cast<float>(p.z());
      point.intensity = static_cast<float>(std::round(255.0 * luma * (0.3 + 0.7 * incidence)));
      point.ring = static_cast<uint16_t>(lidar.RingOfLaser(laser));
      point.t = stored[laser];
      slots[static_cast<size_t>(column) * rings + laser] = point;
    }
  });
  std::vector<LidarPoint> points;
  points.reserve(slots.size());
  for (const auto& slot : slots) {
    if (slot) points.push_back(*slot);
  }
  return points;
}

std::string EncodePcd(const std::vector<LidarPoint>& points) {
  std::string out = StrCat(
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS x y z intensity ring t\n"
      "SIZE 4 4 4 4 2 4\n"
      "TYPE F F F F U F\n"
      "COUNT 1 1 1 1 1 1\n"
      "WIDTH ",
      points.size(),
      "\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS ",
      points.size(),
      "\n"
      "DATA binary\n");
  const size_t header = out.size();
  out.resize(header + points.size() * kPointBytes);
  char* data = out.data() + header;
  for (const LidarPoint& point : points) {
    std::memcpy(data + 0, &point.x, 4);
    std::memcpy(data + 4, &point.y, 4);
    std::memcpy(data + 8, &point.z, 4);
    std::memcpy(data + 12, &point.intensity, 4);
    std::memcpy(data + 16, &point.ring, 2);
    std::memcpy(data + 18, &point.t, 4);
    data += kPointBytes;
  }
  return out;
}

void WritePcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points) {
  WriteFileAtomic(path, EncodePcd(points));
}

std::vector<LidarPoint> ReadPcd(const std::filesystem::path& path) {
  const std::string bytes = ReadFileToString(path);
  size_t position = 0;
  int64_t num_points = -1;
  bool fields_ok = false, binary = false;
  int line_number = 0;
  while (position < bytes.size()) {
    const size_t end = bytes.find('\n', position);
    Check(end != std::string::npos, path.string(), ": PCD header ends without DATA");
    const std::string line(bytes.substr(position, end - position));
    position = end + 1;
    ++line_number;
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.empty() || fields[0][0] == '#') continue;
    if (fields[0] == "FIELDS") {
      fields_ok = Join(fields, " ") == "FIELDS x y z intensity ring t";
      Check(fields_ok, path.string(), ":", line_number, ": expected FIELDS x y z intensity ring t");
    } else if (fields[0] == "SIZE") {
      Check(Join(fields, " ") == "SIZE 4 4 4 4 2 4", path.string(), ":", line_number,
            ": expected SIZE 4 4 4 4 2 4");
    } else if (fields[0] == "POINTS" && fields.size() == 2) {
      const std::optional<int64_t> n = ParseInt64(fields[1]);
      Check(n.has_value() && *n >= 0, path.string(), ":", line_number, ": bad POINTS");
      num_points = *n;
    } else if (fields[0] == "DATA") {
      binary = fields.size() == 2 && fields[1] == "binary";
      Check(binary, path.string(), ":", line_number, ": expected DATA binary");
      break;
    }
  }
  Check(fields_ok && num_points >= 0, path.string(), ": PCD header lacks FIELDS or POINTS");
  Check(bytes.size() - position == static_cast<size_t>(num_points) * kPointBytes, path.string(),
        ": expected ", num_points * kPointBytes, " data bytes, found ", bytes.size() - position);
  std::vector<LidarPoint> points(static_cast<size_t>(num_points));
  const char* data = bytes.data() + position;
  for (LidarPoint& point : points) {
    std::memcpy(&point.x, data + 0, 4);
    std::memcpy(&point.y, data + 4, 4);
    std::memcpy(&point.z, data + 8, 4);
    std::memcpy(&point.intensity, data + 12, 4);
    std::memcpy(&point.ring, data + 16, 2);
    std::memcpy(&point.t, data + 18, 4);
    data += kPointBytes;
  }
  return points;
}

}  // namespace dnd
