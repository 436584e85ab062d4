#include "synth/synth.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "core/pose_interpolation.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "synth/depth_sensor.h"
#include "synth/kinect.h"
#include "synth/lidar.h"
#include "synth/presets.h"
#include "synth/scene.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("dnd_synth_test_" + name);
  fs::remove_all(dir);
  return dir;
}

SynthOptions SmallOptions() {
  SynthOptions options;
  options.frames = 3;
  options.width = 96;
  options.height = 72;
  options.format = "both";
  options.seed = 11;
  options.scene_ply = true;
  return options;
}

// Relative path -> bytes of every file under `dir` except provenance records.
std::map<std::string, std::string> DataFiles(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().filename() == "provenance.json") continue;
    files[fs::relative(entry.path(), dir).string()] = ReadFileToString(entry.path());
  }
  return files;
}

// Data lines of a kapture file split at commas.
std::vector<std::vector<std::string>> KaptureRows(const fs::path& path) {
  const std::vector<std::string> lines = ReadLines(path);
  EXPECT_FALSE(lines.empty());
  if (!lines.empty()) {
    EXPECT_EQ(lines[0], "# kapture format: 1.1");
  }
  std::vector<std::vector<std::string>> rows;
  for (const std::string& line : lines) {
    if (line.empty() || line[0] == '#') continue;
    rows.push_back(SplitAndTrim(line, ','));
  }
  return rows;
}

class SynthCaptureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Progress::SetQuiet(true);
    dir_one_ = TempDir("one");
    dir_two_ = TempDir("two");
    SynthOptions options = SmallOptions();
    options.threads = 1;
    summary_ = GenerateCapture(options, dir_one_);
    options.threads = 2;
    GenerateCapture(options, dir_two_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_one_);
    fs::remove_all(dir_two_);
  }
  static fs::path dir_one_, dir_two_;
  static SynthSummary summary_;
};
fs::path SynthCaptureTest::dir_one_;
fs::path SynthCaptureTest::dir_two_;
SynthSummary SynthCaptureTest::summary_;

TEST_F(SynthCaptureTest, SameSeedGivesIdenticalFilesAtOneAndTwoThreads) {
  const auto one = DataFiles(dir_one_);
  const auto two = DataFiles(dir_two_);
  ASSERT_GT(one.size(), 30u);
  ASSERT_EQ(one.size(), two.size());
  for (const auto& [name, bytes] : one) {
    ASSERT_TRUE(two.count(name)) << name;
    EXPECT_TRUE(bytes == two.at(name)) << name << " differs";
  }
  EXPECT_TRUE(fs::exists(dir_one_ / "provenance.json"));
  EXPECT_TRUE(fs::exists(dir_one_ / "kapture" / "provenance.json"));
}

TEST_F(SynthCaptureTest, KaptureFilesFollowTheSpec) {
  const fs::path sensors = dir_one_ / "kapture" / "sensors";
  // No depth camera unless asked (--depth-sensor).
  EXPECT_FALSE(fs::exists(sensors / "records_depth.txt"));
  EXPECT_FALSE(fs::exists(dir_one_ / "oracle" / "kapture" / "depth_sensor"));
  EXPECT_EQ(summary_.num_depth_frames, 0);
  std::map<std::string, Camera> cameras;
  std::set<std::string> lidars;
  for (const auto& row : KaptureRows(sensors / "sensors.txt")) {
    ASSERT_GE(row.size(), 3u);
    if (row[2] == "camera") {
      const CameraModelId model = CameraModelFromName(row[3]);
      ASSERT_EQ(row.size(), 6u + CameraModelNumParams(model));
      std::vector<double> params;
      for (size_t i = 6; i < row.size(); ++i) params.push_back(*ParseDouble(row[i]));
      cameras[row[0]] = Camera::Create(model, static_cast<int>(*ParseInt64(row[4])),
                                       static_cast<int>(*ParseInt64(row[5])), params);
    } else {
      EXPECT_EQ(row[2], "lidar");
      lidars.insert(row[0]);
    }
  }
  EXPECT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras["cam0"].model, CameraModelId::kPinhole);
  EXPECT_EQ(cameras["cam1"].model, CameraModelId::kOpenCv);
  EXPECT_EQ(lidars, (std::set<std::string>{"lidar0", "lidar1"}));
  std::map<std::string, Rigid3d> sensor_from_rig;
  for (const auto& row : KaptureRows(sensors / "rigs.txt")) {
    ASSERT_EQ(row.size(), 9u);
    EXPECT_EQ(row[0], "rig");
    sensor_from_rig[row[1]] = Rigid3d::FromWxyz(
        *ParseDouble(row[2]), *ParseDouble(row[3]), *ParseDouble(row[4]), *ParseDouble(row[5]),
        *ParseDouble(row[6]), *ParseDouble(row[7]), *ParseDouble(row[8]));
  }
  EXPECT_EQ(sensor_from_rig.size(), 4u);
  // Cameras are 1.5 m above the rig origin and look 10 degrees above the horizon.
  const Rigid3d rig_from_cam0 = sensor_from_rig["cam0"].Inverse();
  EXPECT_NEAR(rig_from_cam0.translation.z(), 1.5, 1e-12);
  const Eigen::Vector3d axis = rig_from_cam0.rotation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::asin(axis.z()) * 180 / 3.14159265358979, 10.0, 1e-9);
  // LiDAR z axes: vertical for lidar0, forward for lidar1.
  EXPECT_NEAR((sensor_from_rig["lidar0"].Inverse().rotation * Eigen::Vector3d::UnitZ()).z(), 1.0,
              1e-12);
  EXPECT_NEAR((sensor_from_rig["lidar1"].Inverse().rotation * Eigen::Vector3d::UnitZ()).x(), 1.0,
              1e-12);

  PoseTimeline timeline;
  int64_t previous = -1;
  for (const auto& row : KaptureRows(sensors / "trajectories.txt")) {
    ASSERT_EQ(row.size(), 9u);
    const int64_t timestamp = *ParseInt64(row[0]);
    EXPECT_GT(timestamp, previous);
    previous = timestamp;
    EXPECT_EQ(row[1], "rig");
    timeline.Add(timestamp * 1000,
                 Rigid3d::FromWxyz(*ParseDouble(row[2]), *ParseDouble(row[3]), *ParseDouble(row[4]),
                                   *ParseDouble(row[5]), *ParseDouble(row[6]), *ParseDouble(row[7]),
                                   *ParseDouble(row[8])));
  }
  // 100 Hz rows over the 0.2 s capture plus the last sweep.
  EXPECT_GE(timeline.size(), 30u);
  const auto images = KaptureRows(sensors / "records_camera.txt");
  ASSERT_EQ(images.size(), 6u);
  for (const auto& row : images) {
    ASSERT_EQ(row.size(), 3u);
    const int64_t timestamp = *ParseInt64(row[0]);
    EXPECT_TRUE(timeline.Interpolate(timestamp * 1000, 0).has_value()) << "no row at image time";
    const fs::path image = sensors / "records_data" / row[2];
    EXPECT_EQ(ReadImageSize(image), std::make_pair(96, 72));
    EXPECT_EQ(row[2], StrCat(row[1], "/", row[0], ".png"));
    // The oracle lives outside the kapture tree at the same relative path.
    const InstanceMask mask = ReadInstanceMask(dir_one_ / "oracle" / "kapture" / "masks" / row[2]);
    const DepthMap depth =
        ReadDepth(dir_one_ / "oracle" / "kapture" / "depth" / OracleDepthPath(row[2]),
                  DepthEncoding{"auto", 0});
    EXPECT_EQ(mask.width, 96);
    EXPECT_EQ(CountValidDepth(depth), 96 * 72);
  }
  const auto sweeps = KaptureRows(sensors / "records_lidar.txt");
  ASSERT_EQ(sweeps.size(), 6u);  // 3 sweeps x 2 LiDARs
  for (const auto& row : sweeps) {
    const std::vector<LidarPoint> points = ReadPcd(sensors / "records_data" / row[2]);
    EXPECT_GT(points.size(), 20000u);
    for (const LidarPoint& p : points) {
      ASSERT_GE(p.t, 0.f);
      ASSERT_LT(p.t, 0.1f);
      ASSERT_LT(p.ring, 16);
    }
  }
}

TEST_F(SynthCaptureTest, DeskewedLidarPointsLieOnTheScene) {
  // De-skewed with the written trajectory and rigs, every point lies within the 1 cm range
  // noise of the scene rebuilt by PlanCapture, people included, at the point's firing time.
  const fs::path sensors = dir_one_ / "kapture" / "sensors";
  const SynthCapturePlan plan = PlanCapture(SmallOptions());
  const SynthScene scene(plan.layout);
  const SynthScene static_scene(MakePresetStaticLayout("metro", 11));
  PoseTimeline timeline;
  for (const auto& row : KaptureRows(sensors / "trajectories.txt")) {
    timeline.Add(*ParseInt64(row[0]) * 1000,
                 Rigid3d::FromWxyz(*ParseDouble(row[2]), *ParseDouble(row[3]), *ParseDouble(row[4]),
                                   *ParseDouble(row[5]), *ParseDouble(row[6]), *ParseDouble(row[7]),
                                   *ParseDouble(row[8])));
  }
  Rigid3d lidar1_from_rig;
  for (const auto& row : KaptureRows(sensors / "rigs.txt")) {
    if (row[1] == "lidar1") {
      lidar1_from_rig = Rigid3d::FromWxyz(
          *ParseDouble(row[2]), *ParseDouble(row[3]), *ParseDouble(row[4]), *ParseDouble(row[5]),
          *ParseDouble(row[6]), *ParseDouble(row[7]), *ParseDouble(row[8]));
    }
  }
  const int64_t record_us = kSynthTimeOriginUs + 100000;
  const std::vector<LidarPoint> points =
      ReadPcd(sensors / "records_data" / "lidar1" / StrCat(record_us, ".pcd"));
  int near = 0, near_static = 0, total = 0;
  for (size_t i = 0; i < points.size(); i += 37) {
    const LidarPoint& p = points[i];
    const int64_t t_ns =
        record_us * 1000 + static_cast<int64_t>(std::llround(static_cast<double>(p.t) * 1e9));
    const std::optional<Rigid3d> rig_from_world = timeline.Interpolate(t_ns, 20000000);
    ASSERT_TRUE(rig_from_world.has_value());
    const Rigid3d world_from_lidar = (lidar1_from_rig * *rig_from_world).Inverse();
    const Eigen::Vector3d world = world_from_lidar * Eigen::Vector3d(p.x, p.y, p.z);
    const Eigen::Vector3d origin = world_from_lidar.translation;
    const double time_s = static_cast<double>(t_ns - kSynthTimeOriginUs * 1000) / 1e9;
    const RayHit hit = scene.CastRay(origin, world - origin, time_s, false);
    const RayHit wall = static_scene.CastRay(origin, world - origin, 0.0, true);
    ++total;
    if (hit.hit && std::abs(hit.distance_m - (world - origin).norm()) < 0.05) ++near;
    if (wall.hit && std::abs(wall.distance_m - (world - origin).norm()) < 0.05) ++near_static;
  }
  EXPECT_GT(near, 0.995 * total) << near << " of " << total;
  EXPECT_LE(near_static, near);
}

TEST_F(SynthCaptureTest, OracleMatchesTheRebuiltScene) {
  const SynthCapturePlan plan = PlanCapture(SmallOptions());
  const SynthScene scene(plan.layout);
  const RigCamera& camera = plan.rig.cameras[1];
  const int64_t us = plan.frame_us[2];
  const std::string image = StrCat("cam1/", kSynthTimeOriginUs + us, ".png");
  const DepthMap depth = ReadDepth(
      dir_one_ / "oracle" / "kapture" / "depth" / OracleDepthPath(image), DepthEncoding{"auto", 0});
  const InstanceMask mask = ReadInstanceMask(dir_one_ / "oracle" / "kapture" / "masks" / image);
  const double t = static_cast<double>(us) / 1e6;
  const Rigid3d cam_from_world = camera.cam_from_rig * plan.trajectory.WorldFromRig(t).Inverse();
  int person_pixels = 0;
  for (int y = 0; y < 72; y += 7) {
    for (int x = 0; x < 96; x += 5) {
      const double z = scene.DepthAtPixel(camera.camera, cam_from_world,
                                          Eigen::Vector2d(x + 0.5, y + 0.5), t, false);
      EXPECT_NEAR(depth.at(x, y), z, 1e-4 * z) << x << "," << y;
      person_pixels += mask.at(x, y) > 0;
    }
  }
  std::printf("%d of the sampled pixels are on people\n", person_pixels);
}

TEST_F(SynthCaptureTest, TumSequencesFollowTheBenchmarkFormat) {
  const fs::path seq = dir_one_ / "tum" / "metro_cam1";
  const std::vector<std::string> rgb = ReadLines(seq / "rgb.txt");
  const std::vector<std::string> depth = ReadLines(seq / "depth.txt");
  std::vector<std::vector<std::string>> rgb_rows, depth_rows;
  for (const auto& line : rgb) {
    if (line[0] != '#') rgb_rows.push_back(SplitWhitespace(line));
  }
  for (const auto& line : depth) {
    if (line[0] != '#') depth_rows.push_back(SplitWhitespace(line));
  }
  ASSERT_EQ(rgb_rows.size(), 3u);
  ASSERT_EQ(depth_rows.size(), 3u);
  const KinectOptions kinect;
  for (size_t i = 0; i < 3; ++i) {
    const int64_t rgb_ns = *ParseDecimalToNanoseconds(rgb_rows[i][0], 1000000000);
    const int64_t depth_ns = *ParseDecimalToNanoseconds(depth_rows[i][0], 1000000000);
    EXPECT_GE(depth_ns - rgb_ns, 5000000);
    EXPECT_LE(depth_ns - rgb_ns, 20000000);
    EXPECT_EQ(rgb_rows[i][1], "rgb/" + rgb_rows[i][0] + ".png");
    const DepthMap d = ReadDepth(seq / depth_rows[i][1], DepthEncoding{"png16", 5000});
    EXPECT_EQ(d.width, 96);
    int64_t valid = 0;
    for (float z : d.data) {
      if (z <= 0) continue;
      ++valid;
      ASSERT_GE(z, 0.5f);
      ASSERT_LE(z, 8.0f);
    }
    // Kinect holes: some pixels are missing, most are there.
    EXPECT_GT(valid, 96 * 72 / 3);
    EXPECT_LT(valid, 96 * 72);
    EXPECT_TRUE(fs::exists(dir_one_ / "oracle" / "tum" / "metro_cam1" / "masks" / rgb_rows[i][1]));
    EXPECT_TRUE(fs::exists(dir_one_ / "oracle" / "tum" / "metro_cam1" / "depth" /
                           OracleDepthPath(rgb_rows[i][1])));
  }
  int gt_rows = 0;
  for (const auto& line : ReadLines(seq / "groundtruth.txt")) {
    if (line[0] == '#') continue;
    const auto fields = SplitWhitespace(line);
    ASSERT_EQ(fields.size(), 8u);
    const double qx = *ParseDouble(fields[4]), qy = *ParseDouble(fields[5]),
                 qz = *ParseDouble(fields[6]), qw = *ParseDouble(fields[7]);
    EXPECT_NEAR(QuaternionNormError(qw, qx, qy, qz), 0.0, 1e-12);
    // world_from_cam: the camera centre is 1.5 m above the floor (the rig sways slightly).
    EXPECT_NEAR(*ParseDouble(fields[3]), 1.5, 0.02);
    ++gt_rows;
  }
  EXPECT_GE(gt_rows, 20);
  const nlohmann::json calibration =
      nlohmann::json::parse(ReadFileToString(seq / "calibration.json"));
  EXPECT_EQ(calibration["depth_factor"], 5000);
  const Camera camera = CameraFromJson(calibration, "calibration.json");
  EXPECT_EQ(camera.model, CameraModelId::kOpenCv);
  EXPECT_EQ(camera.width, 96);
}

TEST_F(SynthCaptureTest, OracleDescribesSceneAndPeople) {
  const nlohmann::json scene =
      nlohmann::json::parse(ReadFileToString(dir_one_ / "oracle" / "scene.json"));
  EXPECT_EQ(scene["world_up"], nlohmann::json::array({0.0, 0.0, 1.0}));
  EXPECT_GT(scene["boxes"].size(), 50u);
  const std::vector<std::string> lines = ReadLines(dir_one_ / "oracle" / "people.jsonl");
  ASSERT_EQ(lines.size(), 6u);
  for (const std::string& line : lines) {
    const nlohmann::json frame = nlohmann::json::parse(line);
    const InstanceMask mask = ReadInstanceMask(dir_one_ / "oracle" / "kapture" / "masks" /
                                               frame["kapture_image"].get<std::string>());
    std::map<int, int64_t> pixels;
    for (uint16_t id : mask.data) {
      if (id) ++pixels[id];
    }
    ASSERT_EQ(frame["people"].size(), pixels.size());
    for (const auto& person : frame["people"])
      EXPECT_EQ(person["pixels"], pixels[person["id"].get<int>()]);
  }
  EXPECT_GT(fs::file_size(dir_one_ / "scene.ply"), 10000u);
  EXPECT_GT(summary_.num_people, 0);
}

TEST(Synth, RefusesToMixWithAnEarlierOutputAndChecksOptions) {
  const fs::path dir = TempDir("refuse");
  Progress::SetQuiet(true);
  SynthOptions options = SmallOptions();
  options.frames = 1;
  options.format = "kapture";
  options.lidar = false;
  GenerateCapture(options, dir);
  EXPECT_THROW(GenerateCapture(options, dir), Error);
  options.overwrite = true;
  EXPECT_NO_THROW(GenerateCapture(options, dir));
  fs::remove_all(dir);
  SynthOptions bad;
  bad.preset = "airport";
  EXPECT_THROW(bad.Check(), Error);
  bad = SynthOptions();
  bad.format = "colmap";
  EXPECT_THROW(bad.Check(), Error);
  bad = SynthOptions();
  bad.crowd = 0.9;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(Synth, CrowdOptionSetsThePersonPixelShare) {
  Progress::SetQuiet(true);
  for (double crowd : {0.05, 0.2}) {
    const fs::path dir = TempDir("crowd");
    SynthOptions options;
    options.frames = 8;
    options.fps = 2;
    options.width = 160;
    options.height = 120;
    options.lidar = false;
    options.scene_ply = false;
    options.crowd = crowd;
    const SynthSummary summary = GenerateCapture(options, dir);
    EXPECT_NEAR(summary.person_pixel_share, crowd, 0.35 * crowd + 0.01) << "crowd " << crowd;
    fs::remove_all(dir);
  }
}

// Returns the rotation angle of `pose`, degrees.
double AngleDeg(const Rigid3d& pose) {
  return Eigen::AngleAxisd(pose.rotation).angle() * 180.0 / 3.14159265358979323846;
}

TEST(SynthDepthSensor, WritesKinectDepthBesideCam0AndItsExactDepthIntoTheOracle) {
  Progress::SetQuiet(true);
  const fs::path dir = TempDir("depth_sensor");
  SynthOptions options = SmallOptions();
  options.format = "kapture";
  options.lidar = false;
  options.scene_ply = false;
  options.depth_sensor = true;
  const SynthSummary summary = GenerateCapture(options, dir);
  const fs::path sensors = dir / "kapture" / "sensors";

  // sensors.txt: depth0 is a kapture depth sensor with a PINHOLE camera of the image size.
  std::vector<std::string> depth_row;
  for (const auto& row : KaptureRows(sensors / "sensors.txt")) {
    if (row[0] == "depth0") depth_row = row;
  }
  ASSERT_EQ(depth_row.size(), 10u);
  EXPECT_EQ(depth_row[2], "depth");
  EXPECT_EQ(depth_row[3], "PINHOLE");
  const int width = static_cast<int>(*ParseInt64(depth_row[4]));
  const int height = static_cast<int>(*ParseInt64(depth_row[5]));
  EXPECT_EQ(width, options.width);
  EXPECT_EQ(height, options.height);
  const double focal_px = *ParseDouble(depth_row[6]);
  EXPECT_NEAR(focal_px, 580.0 * options.width / 640.0, 1e-9);

  // rigs.txt: depth0 sits 2.5 cm from cam0, slightly rotated.
  std::map<std::string, Rigid3d> sensor_from_rig;
  for (const auto& row : KaptureRows(sensors / "rigs.txt")) {
    ASSERT_EQ(row.size(), 9u);
    Rigid3d pose;
    pose.rotation = Eigen::Quaterniond(*ParseDouble(row[2]), *ParseDouble(row[3]),
                                       *ParseDouble(row[4]), *ParseDouble(row[5]));
    pose.translation =
        Eigen::Vector3d(*ParseDouble(row[6]), *ParseDouble(row[7]), *ParseDouble(row[8]));
    sensor_from_rig[row[1]] = pose;
  }
  ASSERT_TRUE(sensor_from_rig.count("depth0"));
  ASSERT_TRUE(sensor_from_rig.count("cam0"));
  const SynthCapturePlan plan = PlanCapture(options);
  ASSERT_EQ(plan.depth_sensors.size(), 1u);
  const RigDepthSensor& sensor = plan.depth_sensors[0];
  EXPECT_LT((sensor.depth_from_rig.translation - sensor_from_rig.at("depth0").translation).norm(),
            1e-12);
  EXPECT_LT(sensor.depth_from_rig.rotation.angularDistance(sensor_from_rig.at("depth0").rotation),
            1e-9);
  const Rigid3d cam_from_depth =
      sensor_from_rig.at("cam0") * sensor_from_rig.at("depth0").Inverse();
  EXPECT_NEAR(cam_from_depth.translation.norm(), 0.0251, 0.0005);
  EXPECT_NEAR(cam_from_depth.translation.x(), -0.025, 1e-3);  // to cam0's left
  EXPECT_GT(AngleDeg(cam_from_depth), 0.5);
  EXPECT_LT(AngleDeg(cam_from_depth), 2.0);

  // records_depth.txt: 30 Hz from 5 ms until 30 ms after the last image (at 200 ms).
  const auto records = KaptureRows(sensors / "records_depth.txt");
  ASSERT_EQ(records.size(), 7u);
  EXPECT_EQ(summary.num_depth_frames, 7);
  std::set<int64_t> trajectory_times;
  for (const auto& row : KaptureRows(sensors / "trajectories.txt")) {
    trajectory_times.insert(*ParseInt64(row[0]));
  }
  const SynthScene scene(plan.layout);
  const KinectOptions& kinect = sensor.kinect;
  const double bf = focal_px * kinect.baseline_m;
  int64_t previous = 0;
  int64_t measured_pixels = 0, in_range_pixels = 0;
  for (size_t j = 0; j < records.size(); ++j) {
    const auto& row = records[j];
    ASSERT_EQ(row.size(), 3u);
    const int64_t timestamp = *ParseInt64(row[0]);
    EXPECT_EQ(timestamp,
              kSynthTimeOriginUs + 5000 + static_cast<int64_t>(std::llround(j * 1e6 / 30)));
    if (j > 0) {
      EXPECT_NEAR(timestamp - previous, 33333, 1);
    }
    previous = timestamp;
    EXPECT_EQ(row[1], "depth0");
    EXPECT_EQ(row[2], StrCat("depth0/", timestamp, ".depth"));
    EXPECT_TRUE(trajectory_times.count(timestamp)) << timestamp << " has no trajectory row";
    const fs::path path = sensors / "records_data" / row[2];
    ASSERT_EQ(fs::file_size(path), static_cast<uintmax_t>(width) * height * 4) << path;
    const DepthMap measured = ReadDepth(path, DepthEncoding{"kapture_depth", 0}, width, height);
    const DepthMap exact =
        ReadDepth(dir / "oracle" / "kapture" / "depth_sensor" / OracleDepthPath(row[2]),
                  DepthEncoding{"auto", 0}, width, height);
    for (size_t i = 0; i < exact.data.size(); ++i) {
      const double z = exact.data[i], m = measured.data[i];
      in_range_pixels += z >= kinect.min_depth_m && z <= kinect.max_depth_m;
      if (m == 0) continue;
      ++measured_pixels;
      ASSERT_GE(z, kinect.min_depth_m) << path << " pixel " << i;
      ASSERT_LE(m, kinect.max_depth_m) << path << " pixel " << i;
      // On the disparity lattice (1/subpixel px), within rounding plus 6 sigma of the noise.
      const double steps = bf / m * kinect.subpixel;
      ASSERT_NEAR(steps, std::round(steps), 2e-3) << path << " pixel " << i;
      const double slack = 0.5 / kinect.subpixel + 6 * kinect.disparity_noise_px;
      ASSERT_LE(std::abs(bf / m - bf / z), slack) << path << " pixel " << i << ": " << m
                                                  << " m measured, " << z << " m exact";
    }
    // The oracle is the scene at the depth frame's own time, people included.
    if (j == 3) {
      const double t = static_cast<double>(timestamp - kSynthTimeOriginUs) / 1e6;
      const DepthSensorFrame rebuilt =
          RenderDepthSensorFrame(scene, sensor, plan.trajectory, t, 0, 1);
      EXPECT_TRUE(rebuilt.exact.data == exact.data) << path;
      const Rigid3d depth_from_world =
          sensor.depth_from_rig * plan.trajectory.WorldFromRig(t).Inverse();
      const DepthMap with_people = scene.RenderDepth(sensor.camera, depth_from_world, t, true);
      const DepthMap without_people = scene.RenderDepth(sensor.camera, depth_from_world, t, false);
      int64_t person_pixels = 0;
      for (size_t i = 0; i < exact.data.size(); ++i) {
        ASSERT_EQ(exact.data[i], with_people.data[i]) << path << " pixel " << i;
        person_pixels += without_people.data[i] != exact.data[i];
      }
      EXPECT_GT(person_pixels, 0) << path << " shows no people";
    }
  }
  // Holes and range limits remove some pixels, but most in-range pixels are measured.
  EXPECT_GT(measured_pixels, in_range_pixels / 3);
  EXPECT_LT(measured_pixels, in_range_pixels);
  fs::remove_all(dir);

  SynthOptions bad = options;
  bad.format = "tum";
  EXPECT_THROW(bad.Check(), Error);
  bad = options;
  bad.depth_fps = 0;
  EXPECT_THROW(bad.Check(), Error);
  bad = options;
  bad.depth_model = "noisy";
  EXPECT_THROW(bad.Check(), Error);
}

TEST(Kinect, QuantisationStepGrowsWithDepthSquared) {
  const KinectOptions options;
  auto step = [&](double z) {
    // Distance between neighbouring representable depths around z.
    const double bf = options.focal_px * options.baseline_m;
    const double d = bf / z;
    return bf / (d - 1.0 / 16) - bf / (d + 1.0 / 16);
  };
  EXPECT_NEAR(step(2.0), 0.0115, 0.001);
  EXPECT_NEAR(step(5.0), 0.072, 0.005);
  EXPECT_NEAR(KinectQuantize(2.0, options), 2.0, 0.0115 / 2 + 1e-9);
  EXPECT_NE(KinectQuantize(2.003, options), 2.003);
}

}  // namespace
}  // namespace dnd
