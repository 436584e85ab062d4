#include "ingest/kapture/kapture_reader.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "ingest/kapture/kapture_csv.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

TimestampUnit TimestampUnitFromName(const std::string& name) {
  if (name == "us") return TimestampUnit::kMicroseconds;
  if (name == "ns") return TimestampUnit::kNanoseconds;
  if (name == "s") return TimestampUnit::kSeconds;
  if (name == "seq") return TimestampUnit::kSequence;
  Fail("unknown timestamp unit '", name, "' (expected us, ns, s or seq)");
}

std::string TimestampUnitName(TimestampUnit unit) {
  switch (unit) {
    case TimestampUnit::kMicroseconds:
      return "us";
    case TimestampUnit::kNanoseconds:
      return "ns";
    case TimestampUnit::kSeconds:
      return "s";
    case TimestampUnit::kSequence:
      return "seq";
  }
  return "";
}

std::optional<int64_t> TimestampToNanoseconds(int64_t raw, TimestampUnit unit) {
  int64_t factor = 1;
  switch (unit) {
    case TimestampUnit::kSequence:
      return std::nullopt;
    case TimestampUnit::kNanoseconds:
      return raw;
    case TimestampUnit::kMicroseconds:
      factor = 1000;
      break;
    case TimestampUnit::kSeconds:
      factor = 1000000000;
      break;
  }
  const int64_t limit = std::numeric_limits<int64_t>::max() / factor;
  if (raw > limit || raw < -limit) {
    Fail("timestamp ", raw, " ", TimestampUnitName(unit), " does not fit in int64 nanoseconds");
  }
  return raw * factor;
}

fs::path KaptureCapture::RecordPath(const std::string& relative) const {
  return root / "sensors" / "records_data" / relative;
}

const KaptureSensor& KaptureCapture::Sensor(const std::string& id) const {
  const auto it = sensors.find(id);
  if (it == sensors.end()) Fail(root.string(), ": unknown sensor '", id, "' (not in sensors.txt)");
  return it->second;
}

namespace {

// Parses "MODEL, w, h, params..." of a camera or depth sensor.
void ParseSensorCamera(const KaptureTable& table, const KaptureRow& row, KaptureSensor* sensor) {
  if (sensor->params.empty()) {
    sensor->camera_problem = "no camera model";
    return;
  }
  const std::string& model_name = sensor->params[0];
  CameraModelId model;
  try {
    model = CameraModelFromName(model_name);
  } catch (const Error&) {
    sensor->camera_problem = StrCat("camera model '", model_name, "' is not supported");
    return;
  }
  const size_t expected = 3 + static_cast<size_t>(CameraModelNumParams(model));
  if (sensor->params.size() != expected) {
    Fail(table.Where(row), ": sensor '", sensor->id, "': ", model_name, " needs ", expected - 1,
         " values after the model (w, h, params), got ", sensor->params.size() - 1);
  }
  std::vector<double> values;
  for (size_t i = 1; i < sensor->params.size(); ++i) {
    values.push_back(KaptureDouble(table, row, 3 + i, "camera parameter"));
  }
  const double w = values[0], h = values[1];
  // Range first: casting a double beyond int's range is undefined (found by fuzzing).
  if (!(w > 0 && h > 0 && w <= 100000 && h <= 100000) || w != std::floor(w) ||
      h != std::floor(h)) {
    Fail(table.Where(row), ": sensor '", sensor->id, "': image size ", w, "x", h,
         " is not a positive integer size (at most 100000 a side)");
  }
  try {
    sensor->camera = Camera::Create(model, static_cast<int>(w), static_cast<int>(h),
                                    std::vector<double>(values.begin() + 2, values.end()));
  } catch (const Error& error) {
    Fail(table.Where(row), ": sensor '", sensor->id, "': ", error.what());
  }
  const std::string problem = sensor->camera->Validate();
  if (!problem.empty()) Fail(table.Where(row), ": sensor '", sensor->id, "': ", problem);
}

Rigid3d ParsePose(const KaptureTable& table, const KaptureRow& row, size_t first) {
  double v[7];
  for (int i = 0; i < 7; ++i) v[i] = KaptureDouble(table, row, first + i, "pose");
  if (row.fields.size() != first + 7) {
    Fail(table.Where(row), ": expected ", first + 7, " fields, got ", row.fields.size());
  }
  try {
    return Rigid3d::FromWxyz(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
  } catch (const Error& error) {
    Fail(table.Where(row), ": ", error.what());
  }
}

std::vector<KaptureRecord> ReadRecords(const fs::path& path, const KaptureCapture& capture) {
  std::vector<KaptureRecord> records;
  if (!fs::exists(path)) return records;
  const KaptureTable table = ReadKaptureTable(path);
  for (const KaptureRow& row : table.rows) {
    KaptureRequireFields(table, row, 3, "record");
    KaptureRecord record;
    record.timestamp = KaptureInt(table, row, 0, "timestamp");
    record.sensor_id = row.fields[1];
    record.path = row.fields[2];
    record.where = table.Where(row);
    if (row.fields.size() > 3) {
      Fail(record.where, ": expected 3 fields (timestamp, device_id, path), got ",
           row.fields.size(), " (paths must not contain commas)");
    }
    if (record.path.empty()) Fail(record.where, ": empty path");
    if (capture.sensors.count(record.sensor_id) == 0) {
      Fail(record.where, ": unknown sensor '", record.sensor_id, "' (not in sensors.txt)");
    }
    records.push_back(std::move(record));
  }
  return records;
}

}  // namespace

KaptureCapture ReadKapture(const fs::path& root) {
  KaptureCapture capture;
  capture.root = root;
  const fs::path sensors_dir = root / "sensors";
  const fs::path sensors_path = sensors_dir / "sensors.txt";
  if (!fs::exists(sensors_path)) {
    Fail(root.string(), ": not a kapture capture (missing sensors/sensors.txt)");
  }
  {
    const KaptureTable table = ReadKaptureTable(sensors_path);
    capture.version = table.version;
    for (const KaptureRow& row : table.rows) {
      KaptureRequireFields(table, row, 3, "sensor (sensor_id, name, sensor_type)");
      KaptureSensor sensor;
      sensor.id = row.fields[0];
      sensor.name = row.fields[1];
      sensor.type = ToLower(row.fields[2]);
      sensor.params.assign(row.fields.begin() + 3, row.fields.end());
      sensor.line = row.line;
      if (sensor.id.empty()) Fail(table.Where(row), ": empty sensor id");
      if (capture.sensors.count(sensor.id) != 0) {
        Fail(table.Where(row), ": duplicate sensor id '", sensor.id, "'");
      }
      if (sensor.type == "camera" || sensor.type == "depth") ParseSensorCamera(table, row, &sensor);
      capture.sensors[sensor.id] = std::move(sensor);
    }
  }
  if (fs::exists(sensors_dir / "rigs.txt")) {
    const KaptureTable table = ReadKaptureTable(sensors_dir / "rigs.txt");
    for (const KaptureRow& row : table.rows) {
      KaptureRequireFields(table, row, 9, "rig (rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz)");
      const std::string& rig_id = row.fields[0];
      const std::string& sensor_id = row.fields[1];
      if (sensor_id == rig_id) Fail(table.Where(row), ": rig '", rig_id, "' refers to itself");
      if (capture.sensors.count(sensor_id) == 0) {
        Fail(table.Where(row), ": unknown sensor '", sensor_id, "' (not in sensors.txt)");
      }
      if (capture.sensors.count(rig_id) != 0) {
        Fail(table.Where(row), ": rig id '", rig_id, "' is also a sensor id");
      }
      capture.rigs[rig_id][sensor_id] = ParsePose(table, row, 2);
    }
  }
  if (fs::exists(sensors_dir / "trajectories.txt")) {
    const KaptureTable table = ReadKaptureTable(sensors_dir / "trajectories.txt");
    for (const KaptureRow& row : table.rows) {
      KaptureRequireFields(table, row, 9,
                           "trajectory (timestamp, device_id, qw, qx, qy, qz, tx, ty, tz)");
      const int64_t timestamp = KaptureInt(table, row, 0, "timestamp");
      const std::string& device = row.fields[1];
      if (capture.sensors.count(device) == 0 && capture.rigs.count(device) == 0) {
        Fail(table.Where(row), ": unknown device '", device, "' (neither a sensor nor a rig)");
      }
      capture.trajectories[device][timestamp] = ParsePose(table, row, 2);
    }
  }
  capture.records_camera = ReadRecords(sensors_dir / "records_camera.txt", capture);
  capture.records_lidar = ReadRecords(sensors_dir / "records_lidar.txt", capture);
  capture.records_depth = ReadRecords(sensors_dir / "records_depth.txt", capture);

  const fs::path reconstruction = root / "reconstruction";
  if (fs::exists(reconstruction / "points3d.txt")) {
    const KaptureTable table = ReadKaptureTable(reconstruction / "points3d.txt");
    for (const KaptureRow& row : table.rows) {
      if (row.fields.size() != 3 && row.fields.size() != 6) {
        Fail(table.Where(row), ": point: expected 3 (X, Y, Z) or 6 (X, Y, Z, R, G, B) fields, got ",
             row.fields.size());
      }
      capture.points3d.emplace_back(KaptureDouble(table, row, 0, "X"),
                                    KaptureDouble(table, row, 1, "Y"),
                                    KaptureDouble(table, row, 2, "Z"));
      if (row.fields.size() == 6) {
        capture.points3d_rgb.emplace_back(KaptureDouble(table, row, 3, "R"),
                                          KaptureDouble(table, row, 4, "G"),
                                          KaptureDouble(table, row, 5, "B"));
      } else {
        capture.points3d_rgb.emplace_back(0, 0, 0);
      }
    }
  }
  if (fs::exists(reconstruction / "observations.txt")) {
    const KaptureTable table = ReadKaptureTable(reconstruction / "observations.txt");
    for (const KaptureRow& row : table.rows) {
      KaptureRequireFields(table, row, 2, "observation (point3d_id, keypoints_type, ...)");
      if (row.fields.size() % 2 != 0) {
        Fail(table.Where(row), ": observation: [image_path, feature_id] pairs are incomplete");
      }
      KaptureObservation observation;
      observation.point3d_id = KaptureInt(table, row, 0, "point3d_id");
      if (observation.point3d_id < 0 ||
          (!capture.points3d.empty() &&
           observation.point3d_id >= static_cast<int64_t>(capture.points3d.size()))) {
        Fail(table.Where(row), ": point3d_id ", observation.point3d_id,
             " is not a line of points3d.txt (", capture.points3d.size(), " points)");
      }
      observation.keypoints_type = row.fields[1];
      for (size_t i = 2; i + 1 < row.fields.size(); i += 2) {
        const int64_t feature = KaptureInt(table, row, i + 1, "feature_id");
        if (feature < 0) Fail(table.Where(row), ": negative feature_id");
        observation.features.emplace_back(row.fields[i], feature);
      }
      capture.observations.push_back(std::move(observation));
    }
  }
  const fs::path keypoints_dir = reconstruction / "keypoints";
  if (fs::is_directory(keypoints_dir)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(keypoints_dir)) {
      const fs::path description = entry.path() / "keypoints.txt";
      if (!entry.is_directory() || !fs::exists(description)) continue;
      const KaptureTable table = ReadKaptureTable(description);
      if (table.rows.empty()) Fail(description.string(), ": no 'name, dtype, dsize' line");
      const KaptureRow& row = table.rows.front();
      KaptureRequireFields(table, row, 3, "keypoints type (name, dtype, dsize)");
      KaptureKeypointsType type;
      type.name = row.fields[0];
      type.dtype = row.fields[1];
      const int64_t dsize = KaptureInt(table, row, 2, "dsize");
      if (dsize < 2 || dsize > 4096) {
        Fail(table.Where(row), ": dsize ", dsize, " must be in [2, 4096]");
      }
      type.dsize = static_cast<int>(dsize);
      if (type.dtype != "float32" && type.dtype != "float" && type.dtype != "float64") {
        Fail(table.Where(row), ": keypoint dtype '", type.dtype,
             "' is not supported (float32, float, float64)");
      }
      capture.keypoints_types[entry.path().filename().string()] = type;
    }
  }
  return capture;
}

Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> ReadKaptureKeypoints(
    const KaptureCapture& capture, const std::string& type, const std::string& image_path) {
  const auto it = capture.keypoints_types.find(type);
  if (it == capture.keypoints_types.end()) {
    Fail(capture.root.string(), ": unknown keypoints type '", type, "'");
  }
  const fs::path path =
      capture.root / "reconstruction" / "keypoints" / type / (image_path + ".kpt");
  const std::string bytes = ReadFileToString(path);
  // Python's "float" is a float64 in numpy terms.
  const size_t element = it->second.dtype == "float32" ? 4 : 8;
  const size_t row_bytes = element * static_cast<size_t>(it->second.dsize);
  if (bytes.size() % row_bytes != 0) {
    Fail(path.string(), ": ", bytes.size(), " bytes is not a multiple of ", row_bytes, " (dtype ",
         it->second.dtype, ", dsize ", it->second.dsize, ")");
  }
  const Eigen::Index rows = static_cast<Eigen::Index>(bytes.size() / row_bytes);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out(rows, it->second.dsize);
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    if (element == 4) {
      float v;
      std::memcpy(&v, bytes.data() + i * 4, 4);
      out.data()[i] = v;
    } else {
      double v;
      std::memcpy(&v, bytes.data() + i * 8, 8);
      out.data()[i] = static_cast<float>(v);
    }
  }
  return out;
}

KapturePoses::KapturePoses(const KaptureCapture& capture, TimestampUnit unit, int64_t max_gap_ns)
    : unit_(unit),
      max_gap_ns_(unit == TimestampUnit::kSequence ? 0 : max_gap_ns),
      rigs_(capture.rigs) {
  for (const auto& [device, rows] : capture.trajectories) {
    PoseTimeline& timeline = timelines_[device];
    for (const auto& [timestamp, pose] : rows) {
      const std::optional<int64_t> ns = TimestampToNanoseconds(timestamp, unit);
      timeline.Add(ns ? *ns : timestamp, pose);
    }
    if (!timeline.empty()) timeline.first_timestamp_ns();  // sorts once, before any thread reads
  }
}

std::optional<KapturePoses::Source> KapturePoses::FindSource(const std::string& sensor_id) const {
  const auto own = timelines_.find(sensor_id);
  if (own != timelines_.end()) return Source{&own->second, Rigid3d()};
  for (const auto& [rig_id, members] : rigs_) {
    const auto member = members.find(sensor_id);
    if (member == members.end()) continue;
    const auto rig_timeline = timelines_.find(rig_id);
    if (rig_timeline != timelines_.end()) return Source{&rig_timeline->second, member->second};
  }
  return std::nullopt;
}

bool KapturePoses::HasTrajectory(const std::string& sensor_id) const {
  return FindSource(sensor_id).has_value();
}

std::optional<Rigid3d> KapturePoses::SensorFromWorld(const std::string& sensor_id,
                                                     int64_t timestamp) const {
  const std::optional<int64_t> ns = TimestampToNanoseconds(timestamp, unit_);
  const std::optional<Source> source = FindSource(sensor_id);
  if (!source) return std::nullopt;
  const std::optional<Rigid3d> device_from_world =
      source->timeline->Interpolate(ns ? *ns : timestamp, max_gap_ns_);
  if (!device_from_world) return std::nullopt;
  return source->sensor_from_device * *device_from_world;
}

std::optional<Rigid3d> KapturePoses::SensorFromWorldAtNs(const std::string& sensor_id,
                                                         int64_t timestamp_ns) const {
  Check(unit_ != TimestampUnit::kSequence,
        "poses at a time need timestamps, but --timestamp-unit is seq");
  const std::optional<Source> source = FindSource(sensor_id);
  if (!source) return std::nullopt;
  const std::optional<Rigid3d> device_from_world =
      source->timeline->Interpolate(timestamp_ns, max_gap_ns_);
  if (!device_from_world) return std::nullopt;
  return source->sensor_from_device * *device_from_world;
}

}  // namespace dnd
