#include "ingest/kapture/kapture_reader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "util/error.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

const fs::path kData = fs::path(DND_SHARED_DATA_DIR) / "kapture";

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / ("kapture_reader_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "sensors");
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string ErrorOf(const fs::path& root) {
  try {
    ReadKapture(root);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(KaptureReader, ReadsM1xLayout) {
  if (!fs::exists(kData / "m1x")) GTEST_SKIP() << "fixture missing: " << kData / "m1x";
  const KaptureCapture capture = ReadKapture(kData / "m1x");
  EXPECT_EQ(capture.version, "1.1");
  // 6 Basler + 4 phones + 2 lidars + wifi + bluetooth.
  EXPECT_EQ(capture.sensors.size(), 14u);
  const KaptureSensor& basler = capture.Sensor("22970285");
  ASSERT_TRUE(basler.camera.has_value());
  EXPECT_EQ(basler.camera->model, CameraModelId::kFullOpenCv);
  EXPECT_EQ(basler.camera->width, 2048);
  EXPECT_EQ(basler.camera->height, 1536);
  EXPECT_DOUBLE_EQ(basler.camera->params[0], 1725.842032333);
  const KaptureSensor& phone = capture.Sensor("AC01324954");
  ASSERT_TRUE(phone.camera.has_value());
  EXPECT_DOUBLE_EQ(phone.camera->params[4], 0.309526634993);
  EXPECT_EQ(capture.Sensor("AC01324954_bluetooth").type, "bluetooth");
  EXPECT_EQ(capture.Sensor("lidar0").type, "lidar");
  EXPECT_FALSE(capture.Sensor("lidar0").camera.has_value());
  ASSERT_EQ(capture.rigs.count("rig"), 1u);
  EXPECT_EQ(capture.rigs.at("rig").size(), 14u);
  const Rigid3d& lidar0_from_rig = capture.rigs.at("rig").at("lidar0");
  EXPECT_NEAR(lidar0_from_rig.translation.y(), -0.4, 1e-12);
  EXPECT_EQ(capture.records_camera.size(), 18u);
  EXPECT_EQ(capture.records_lidar.size(), 6u);
  // Microsecond timestamps beyond uint32 survive as int64.
  EXPECT_EQ(capture.records_lidar.front().timestamp, 1555399760777612LL);
  EXPECT_EQ(capture.records_lidar.front().path, "lidar0/1555399760777612.pcd");
  EXPECT_EQ(capture.trajectories.at("rig").size(), 9u);
  // keypoints.txt without a final newline, dtype "float".
  ASSERT_EQ(capture.keypoints_types.count("SIFT"), 1u);
  EXPECT_EQ(capture.keypoints_types.at("SIFT").dtype, "float");
  EXPECT_EQ(capture.keypoints_types.at("SIFT").dsize, 4);
  EXPECT_EQ(capture.points3d.size(), capture.points3d_rgb.size());
  EXPECT_GT(capture.points3d.size(), 10u);
}

TEST(KaptureReader, M1xPosesThroughTheRigWithSignFlippedQuaternions) {
  if (!fs::exists(kData / "m1x")) GTEST_SKIP() << "fixture missing: " << kData / "m1x";
  const KaptureCapture capture = ReadKapture(kData / "m1x");
  const KapturePoses poses(capture, TimestampUnit::kMicroseconds, 500'000'000);
  // Exact trajectory row: camera pose = cam_from_rig * rig_from_world.
  const int64_t t = 1555399760779869LL;
  const std::optional<Rigid3d> cam = poses.SensorFromWorld("22970285", t);
  ASSERT_TRUE(cam.has_value());
  const Rigid3d expected =
      capture.rigs.at("rig").at("22970285") * capture.trajectories.at("rig").at(t);
  EXPECT_LT((cam->translation - expected.translation).norm(), 1e-9);
  // Between rows 1555399760178000 (q) and 1555399760179869 (-q): interpolation must stay
  // between the two nearly equal poses rather than swing through a half turn.
  // A rig's own id gives rig_from_world.
  EXPECT_TRUE(poses.SensorFromWorld("rig", 1555399760179000LL).has_value());
  const std::optional<Rigid3d> lidar = poses.SensorFromWorld("lidar0", 1555399760179000LL);
  ASSERT_TRUE(lidar.has_value());
  const Rigid3d a =
      capture.rigs.at("rig").at("lidar0") * capture.trajectories.at("rig").at(1555399760178000LL);
  EXPECT_LT(RotationDifferenceDeg(*lidar, a), 0.1);
  // Outside the trajectory: no pose.
  EXPECT_FALSE(poses.SensorFromWorld("22970285", 1555399762779869LL).has_value());
  // Gap limit: 1555399760379869 -> 1555399760579869 is 200 ms; a 100 ms limit refuses it.
  const KapturePoses strict(capture, TimestampUnit::kMicroseconds, 100'000'000);
  EXPECT_FALSE(strict.SensorFromWorld("lidar0", 1555399760479869LL).has_value());
  EXPECT_TRUE(poses.SensorFromWorld("lidar0", 1555399760479869LL).has_value());
}

TEST(KaptureReader, ReadsMaupertuisWithLeadingSpacesAndMixedVersions) {
  const fs::path root = kData / "maupertuis" / "kapture";
  if (!fs::exists(root)) GTEST_SKIP() << "fixture missing: " << root;
  const KaptureCapture capture = ReadKapture(root);
  const KaptureSensor& cam = capture.Sensor("cam_00001");
  ASSERT_TRUE(cam.camera.has_value());
  EXPECT_EQ(cam.camera->model, CameraModelId::kSimplePinhole);
  EXPECT_DOUBLE_EQ(cam.camera->params[0], 1847.53);
  // gnss line without a final newline is kept.
  EXPECT_EQ(capture.Sensor("gps_00001").type, "gnss");
  EXPECT_EQ(capture.Sensor("gps_00001").params.at(0), "EPSG:4326");
  // trajectories.txt rows start with spaces ("       1, cam_00001, ...").
  ASSERT_EQ(capture.trajectories.at("cam_00001").size(), 4u);
  const Rigid3d& pose4 = capture.trajectories.at("cam_00001").at(4);
  EXPECT_NEAR(pose4.translation.x(), -7.96417, 1e-12);
  EXPECT_EQ(capture.records_camera.size(), 4u);
  EXPECT_EQ(capture.records_camera[2].path, "02.jpg");
  // points3d in e-notation (colours too): 1039 points; observations: 1039 lines.
  EXPECT_EQ(capture.points3d.size(), 1039u);
  EXPECT_NEAR(capture.points3d[0].x(), -2.39675, 1e-12);
  EXPECT_DOUBLE_EQ(capture.points3d_rgb[0].x(), 57.0);
  ASSERT_EQ(capture.observations.size(), 1039u);
  EXPECT_EQ(capture.observations[0].keypoints_type, "SIFT");
  ASSERT_EQ(capture.observations[0].features.size(), 4u);
  EXPECT_EQ(capture.observations[0].features[0].first, "01.jpg");
  EXPECT_EQ(capture.observations[0].features[0].second, 4561);
  size_t total = 0;
  for (const KaptureObservation& o : capture.observations) total += o.features.size();
  EXPECT_EQ(total, 3355u);
  // keypoints: float32 with dsize 6 taken from the file; 00.jpg.kpt is 154176 bytes.
  ASSERT_EQ(capture.keypoints_types.at("SIFT").dsize, 6);
  const auto keypoints = ReadKaptureKeypoints(capture, "SIFT", "00.jpg");
  EXPECT_EQ(keypoints.rows(), 154176 / 24);
  EXPECT_EQ(keypoints.cols(), 6);
  // Sequence-numbered poses: exact rows only.
  const KapturePoses poses(capture, TimestampUnit::kSequence, 1'000'000'000);
  EXPECT_TRUE(poses.SensorFromWorld("cam_00001", 3).has_value());
  // The kapture observation of point 0 in 00.jpg (feature 4975) reprojects within a pixel with
  // the kapture convention ([0, 0] = upper-left corner of the first pixel... as COLMAP's).
  const Eigen::Vector3d p = capture.trajectories.at("cam_00001").at(1) * capture.points3d[0];
  const Eigen::Vector2d projected = cam.camera->ImgFromCam(p);
  const Eigen::Vector2d observed(keypoints(4975, 0), keypoints(4975, 1));
  EXPECT_LT((projected - observed).norm(), 2.0);
}

TEST(KaptureReader, ToleratesSpacesCrlfAndMissingFinalNewline) {
  const fs::path root = TempDir("tolerant");
  WriteText(root / "sensors/sensors.txt",
            "\xEF\xBB\xBF# kapture format: 1.1\r\n# comment\r\n\r\n"
            "  cam0 ,  , CAMERA ,PINHOLE , 64 , 48 , 50 , 50.5 , 32 , 24\r\n"
            "ble, phone, bluetooth\r\nlid ,, lidar");
  WriteText(root / "sensors/trajectories.txt",
            "# kapture format: 1.0\n 10 , cam0, 1, 0, 0, 0, 1e-1, 2.5E+00, -3\n"
            "20, cam0, -1, 0, 0, 0, 0, 0, 0");
  WriteText(root / "sensors/records_camera.txt", "# kapture format: 1.1\n 10 ,cam0 , a/b.png ");
  const KaptureCapture capture = ReadKapture(root);
  EXPECT_EQ(capture.sensors.size(), 3u);
  ASSERT_TRUE(capture.Sensor("cam0").camera.has_value());
  EXPECT_DOUBLE_EQ(capture.Sensor("cam0").camera->params[1], 50.5);
  EXPECT_EQ(capture.Sensor("cam0").type, "camera");
  EXPECT_NEAR(capture.trajectories.at("cam0").at(10).translation.y(), 2.5, 1e-15);
  ASSERT_EQ(capture.records_camera.size(), 1u);
  EXPECT_EQ(capture.records_camera[0].path, "a/b.png");
  EXPECT_EQ(capture.records_camera[0].sensor_id, "cam0");
  // Seconds: the -q row at 20 s interpolates to the identity rotation, translation halfway.
  const KapturePoses poses(capture, TimestampUnit::kSeconds, 20'000'000'000LL);
  const std::optional<Rigid3d> mid = poses.SensorFromWorld("cam0", 15);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(std::abs(mid->rotation.w()), 1.0, 1e-12);
  EXPECT_NEAR(mid->translation.z(), -1.5, 1e-12);
}

TEST(KaptureReader, MalformedLinesNameFileAndLine) {
  {
    const fs::path root = TempDir("bad_camera");
    WriteText(root / "sensors/sensors.txt",
              "# kapture format: 1.1\ncam0, , camera, PINHOLE, 64, 48, 50, 50, 32\n");
    const std::string error = ErrorOf(root);
    EXPECT_NE(error.find("sensors.txt:2"), std::string::npos) << error;
    EXPECT_NE(error.find("PINHOLE"), std::string::npos) << error;
  }
  {
    const fs::path root = TempDir("bad_pose");
    WriteText(root / "sensors/sensors.txt",
              "# kapture format: 1.1\ncam0, , camera, PINHOLE, 64, 48, 50, 50, 32, 24\n");
    WriteText(root / "sensors/trajectories.txt",
              "# kapture format: 1.1\n\n1, cam0, 1, 0, 0, x, 0, 0, 0\n");
    const std::string error = ErrorOf(root);
    EXPECT_NE(error.find("trajectories.txt:3"), std::string::npos) << error;
    EXPECT_NE(error.find("'x'"), std::string::npos) << error;
  }
  {
    const fs::path root = TempDir("bad_timestamp");
    WriteText(root / "sensors/sensors.txt", "cam0, , camera, PINHOLE, 64, 48, 50, 50, 32, 24\n");
    WriteText(root / "sensors/records_camera.txt", "1.5, cam0, a.png\n");
    const std::string error = ErrorOf(root);
    EXPECT_NE(error.find("records_camera.txt:1"), std::string::npos) << error;
  }
  {
    const fs::path root = TempDir("unknown_sensor");
    WriteText(root / "sensors/sensors.txt", "cam0, , camera, PINHOLE, 64, 48, 50, 50, 32, 24\n");
    WriteText(root / "sensors/records_lidar.txt", "# kapture format: 1.1\n1, lidar9, a.pcd\n");
    const std::string error = ErrorOf(root);
    EXPECT_NE(error.find("records_lidar.txt:2"), std::string::npos) << error;
    EXPECT_NE(error.find("lidar9"), std::string::npos) << error;
  }
  {
    const fs::path root = TempDir("zero_quaternion");
    WriteText(root / "sensors/sensors.txt", "cam0, , camera, PINHOLE, 64, 48, 50, 50, 32, 24\n");
    WriteText(root / "sensors/rigs.txt", "rig, cam0, 0, 0, 0, 0, 0, 0, 0\n");
    const std::string error = ErrorOf(root);
    EXPECT_NE(error.find("rigs.txt:1"), std::string::npos) << error;
  }
  EXPECT_NE(ErrorOf(TempDir("empty") / "nothing").find("sensors.txt"), std::string::npos);
}

TEST(KaptureReader, TimestampUnits) {
  EXPECT_EQ(*TimestampToNanoseconds(1555399760777612LL, TimestampUnit::kMicroseconds),
            1555399760777612000LL);
  EXPECT_EQ(*TimestampToNanoseconds(3, TimestampUnit::kSeconds), 3'000'000'000LL);
  EXPECT_EQ(*TimestampToNanoseconds(7, TimestampUnit::kNanoseconds), 7);
  EXPECT_FALSE(TimestampToNanoseconds(7, TimestampUnit::kSequence).has_value());
  EXPECT_THROW(TimestampToNanoseconds(1555399760777612LL, TimestampUnit::kSeconds), Error);
  EXPECT_EQ(TimestampUnitFromName("seq"), TimestampUnit::kSequence);
  EXPECT_THROW(TimestampUnitFromName("ms"), Error);
}

}  // namespace
}  // namespace dnd
