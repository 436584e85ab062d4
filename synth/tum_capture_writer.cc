#include "synth/tum_capture_writer.h"

#include <Eigen/Geometry>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "synth/capture_text.h"
#include "synth/depth_sensor.h"
#include "synth/random.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

TumCaptureWriter::TumCaptureWriter(const fs::path& out_dir, const std::string& preset,
                                   const SynthCapturePlan& plan, uint64_t seed)
    : tum_dir_(out_dir / "tum"),
      oracle_dir_(out_dir / "oracle" / "tum"),
      preset_(preset),
      plan_(plan),
      seed_(seed),
      rgb_lines_(plan.rig.cameras.size()),
      depth_lines_(plan.rig.cameras.size()) {
  for (size_t k = 0; k < plan.rig.cameras.size(); ++k) {
    const std::string sequence = TumSequenceName(preset_, static_cast<int>(k));
    CreateDirectories(tum_dir_ / sequence / "rgb");
    CreateDirectories(tum_dir_ / sequence / "depth");
    CreateDirectories(oracle_dir_ / sequence / "masks" / "rgb");
    CreateDirectories(oracle_dir_ / sequence / "depth" / "rgb");
  }
}

std::string TumCaptureWriter::WriteFrame(size_t k, int64_t index, int64_t us,
                                         const SynthScene& scene, const RenderOutput& output,
                                         int render_threads) {
  const RigCamera& camera = plan_.rig.cameras[k];
  const int64_t timestamp_us = kSynthTimeOriginUs + us;
  const std::string sequence = TumSequenceName(preset_, static_cast<int>(k));
  const fs::path seq = tum_dir_ / sequence;
  const fs::path oracle_seq = oracle_dir_ / sequence;
  const std::string tum_image = "rgb/" + TumTimestamp(timestamp_us) + ".png";
  WriteRgb(seq / tum_image, output.rgb);
  WriteInstanceMask(oracle_seq / "masks" / tum_image, output.mask);
  WriteDepth(oracle_seq / "depth" / OracleDepthPath(tum_image), output.depth,
             DefaultDepthEncoding());
  rgb_lines_[k] += TumTimestamp(timestamp_us) + " " + tum_image + "\n";
  // The depth frame comes 5..20 ms after the colour frame.
  const uint64_t frame = static_cast<uint64_t>(index);
  const int64_t offset_us =
      5000 + static_cast<int64_t>(Hash3(seed_, 0x6b696eULL + k, frame) % 15001ULL);
  const double depth_t = SynthSeconds(us + offset_us);
  const Rigid3d depth_cam_from_world =
      camera.cam_from_rig * plan_.trajectory.WorldFromRig(depth_t).Inverse();
  const DepthMap measured =
      RenderKinectFrame(scene, camera.camera, depth_cam_from_world, depth_t, kinect_,
                        Hash3(seed_, 0x6465ULL + k, frame), render_threads)
          .measured;
  const std::string depth_name = "depth/" + TumTimestamp(timestamp_us + offset_us) + ".png";
  DepthEncoding png16;
  png16.format = "png16";
  png16.scale = kinect_.depth_factor;
  WriteDepth(seq / depth_name, measured, png16);
  depth_lines_[k] += TumTimestamp(timestamp_us + offset_us) + " " + depth_name + "\n";
  return tum_image;
}

void TumCaptureWriter::Finish(const Provenance& provenance) const {
  const auto num = ShortestDecimal;
  for (size_t k = 0; k < plan_.rig.cameras.size(); ++k) {
    const std::string sequence = TumSequenceName(preset_, static_cast<int>(k));
    const fs::path seq = tum_dir_ / sequence;
    const RigCamera& camera = plan_.rig.cameras[k];
    WriteFileAtomic(seq / "rgb.txt", StrCat("# color images\n# file: '", sequence,
                                            "'\n# timestamp filename\n", rgb_lines_[k]));
    WriteFileAtomic(seq / "depth.txt", StrCat("# depth maps\n# file: '", sequence,
                                              "'\n# timestamp filename\n", depth_lines_[k]));
    std::string groundtruth = StrCat("# ground truth trajectory\n# file: '", sequence,
                                     "'\n# timestamp tx ty tz qx qy qz qw\n");
    for (int64_t us = 0; us <= plan_.end_us; us += kSynthTrajectoryStepUs) {
      const Rigid3d world_from_cam =
          plan_.trajectory.WorldFromRig(SynthSeconds(us)) * camera.cam_from_rig.Inverse();
      const Eigen::Quaterniond& q = world_from_cam.rotation;
      const Eigen::Vector3d& t = world_from_cam.translation;
      groundtruth += StrCat(TumTimestamp(kSynthTimeOriginUs + us), " ", num(t.x()), " ", num(t.y()),
                            " ", num(t.z()), " ", num(q.x()), " ", num(q.y()), " ", num(q.z()), " ",
                            num(q.w()), "\n");
    }
    WriteFileAtomic(seq / "groundtruth.txt", groundtruth);
    nlohmann::json calibration = CameraToJson(camera.camera);
    calibration["depth_factor"] = kinect_.depth_factor;
    WriteFileAtomic(seq / "calibration.json", calibration.dump(2) + "\n");
    provenance.WriteToDirectory(seq);
  }
}

}  // namespace dnd
