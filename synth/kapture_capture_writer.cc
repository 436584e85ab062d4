#include "synth/kapture_capture_writer.h"

#include <algorithm>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "synth/capture_text.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

const char kKaptureHeader[] = "# kapture format: 1.1\n";

// Returns ", p0, p1, ..." of a camera's parameters.
std::string ParamFields(const Camera& camera) {
  std::string params;
  for (double p : camera.params) params += ", " + ShortestDecimal(p);
  return params;
}

}  // namespace

KaptureCaptureWriter::KaptureCaptureWriter(const fs::path& out_dir, const SynthCapturePlan& plan,
                                           bool lidar)
    : kapture_dir_(out_dir / "kapture"),
      records_dir_(out_dir / "kapture" / "sensors" / "records_data"),
      oracle_dir_(out_dir / "oracle"),
      plan_(plan),
      lidar_(lidar) {
  for (const RigCamera& camera : plan.rig.cameras) {
    CreateDirectories(records_dir_ / camera.id);
    CreateDirectories(oracle_dir_ / "kapture" / "masks" / camera.id);
    CreateDirectories(oracle_dir_ / "kapture" / "depth" / camera.id);
  }
  for (const RigLidar& rig_lidar : plan.rig.lidars) {
    if (lidar) CreateDirectories(records_dir_ / rig_lidar.id);
  }
  for (const RigDepthSensor& sensor : plan.depth_sensors) {
    CreateDirectories(records_dir_ / sensor.id);
    CreateDirectories(oracle_dir_ / "kapture" / "depth_sensor" / sensor.id);
  }
}

std::string KaptureCaptureWriter::WriteImage(const RigCamera& camera, int64_t timestamp_us,
                                             const RenderOutput& output) const {
  const std::string kapture_image = camera.id + "/" + StrCat(timestamp_us, ".png");
  WriteRgb(records_dir_ / kapture_image, output.rgb);
  WriteInstanceMask(oracle_dir_ / "kapture" / "masks" / kapture_image, output.mask);
  WriteDepth(oracle_dir_ / "kapture" / "depth" / OracleDepthPath(kapture_image), output.depth,
             DefaultDepthEncoding());
  return StrCat(timestamp_us, ", ", camera.id, ", ", kapture_image, "\n");
}

void KaptureCaptureWriter::AddImageRecords(int64_t us, const std::string& lines) {
  if (us % kSynthTrajectoryStepUs != 0) record_times_off_grid_.push_back(us);
  records_camera_ += lines;
}

int64_t KaptureCaptureWriter::WriteSweep(const RigLidar& lidar, int64_t us,
                                         const std::vector<LidarPoint>& points) {
  const int64_t timestamp_us = kSynthTimeOriginUs + us;
  const std::string name = StrCat(lidar.id, "/", timestamp_us, ".pcd");
  WritePcd(records_dir_ / name, points);
  records_lidar_ += StrCat(timestamp_us, ", ", lidar.id, ", ", name, "\n");
  return static_cast<int64_t>(points.size());
}

void KaptureCaptureWriter::WriteDepthFrame(const RigDepthSensor& sensor, int64_t us,
                                           const DepthSensorFrame& frame) {
  if (us % kSynthTrajectoryStepUs != 0) record_times_off_grid_.push_back(us);
  const int64_t timestamp_us = kSynthTimeOriginUs + us;
  const std::string name = StrCat(sensor.id, "/", timestamp_us, ".depth");
  DepthEncoding kapture_depth;
  kapture_depth.format = "kapture_depth";
  WriteDepth(records_dir_ / name, sensor.writes_exact ? frame.exact : frame.measured,
             kapture_depth);
  WriteDepth(oracle_dir_ / "kapture" / "depth_sensor" / OracleDepthPath(name), frame.exact,
             DefaultDepthEncoding());
  records_depth_ += StrCat(timestamp_us, ", ", sensor.id, ", ", name, "\n");
}

void KaptureCaptureWriter::Finish(const Provenance& provenance) const {
  const std::string header = kKaptureHeader;
  const SynthRig& rig = plan_.rig;
  std::string sensors = header + "# sensor_id, name, sensor_type, [sensor_params]+\n";
  for (const RigCamera& camera : rig.cameras) {
    sensors += StrCat(camera.id, ", ", camera.name, ", camera, ",
                      CameraModelName(camera.camera.model), ", ", camera.camera.width, ", ",
                      camera.camera.height, ParamFields(camera.camera), "\n");
  }
  std::string rigs = header + "# rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz\n";
  for (const RigCamera& camera : rig.cameras) {
    rigs += StrCat("rig, ", camera.id, ", ", KapturePoseFields(camera.cam_from_rig), "\n");
  }
  if (lidar_) {
    for (const RigLidar& lidar : rig.lidars) {
      sensors += StrCat(lidar.id, ", ", lidar.name, ", lidar\n");
      rigs += StrCat("rig, ", lidar.id, ", ", KapturePoseFields(lidar.lidar_from_rig), "\n");
    }
  }
  for (const RigDepthSensor& sensor : plan_.depth_sensors) {
    sensors += StrCat(sensor.id, ", ", sensor.name, ", depth, ",
                      CameraModelName(sensor.camera.model), ", ", sensor.camera.width, ", ",
                      sensor.camera.height, ParamFields(sensor.camera), "\n");
    rigs += StrCat("rig, ", sensor.id, ", ", KapturePoseFields(sensor.depth_from_rig), "\n");
  }
  std::string trajectories = header + "# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n";
  std::vector<int64_t> rows;
  for (int64_t us = 0; us <= plan_.end_us; us += kSynthTrajectoryStepUs) rows.push_back(us);
  rows.insert(rows.end(), record_times_off_grid_.begin(), record_times_off_grid_.end());
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  for (int64_t us : rows) {
    trajectories +=
        StrCat(kSynthTimeOriginUs + us, ", rig, ",
               KapturePoseFields(plan_.trajectory.WorldFromRig(SynthSeconds(us)).Inverse()), "\n");
  }
  const fs::path sensors_dir = kapture_dir_ / "sensors";
  WriteFileAtomic(sensors_dir / "rigs.txt", rigs);
  WriteFileAtomic(sensors_dir / "trajectories.txt", trajectories);
  WriteFileAtomic(sensors_dir / "records_camera.txt",
                  header + "# timestamp, device_id, image_path\n" + records_camera_);
  if (lidar_) {
    WriteFileAtomic(sensors_dir / "records_lidar.txt",
                    header + "# timestamp, device_id, point_cloud_path\n" + records_lidar_);
  }
  if (!plan_.depth_sensors.empty()) {
    WriteFileAtomic(sensors_dir / "records_depth.txt",
                    header + "# timestamp, device_id, depth_map_path\n" + records_depth_);
  }
  WriteFileAtomic(sensors_dir / "sensors.txt", sensors);
  provenance.WriteToDirectory(kapture_dir_);
}

}  // namespace dnd
