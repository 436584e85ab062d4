// End-to-end tests of the kapture ingest on a small analytic capture written here: a wall at
// world z = 4 m and a square occluder at z = 2 m, a rig moving at constant velocity and yaw
// rate (so that trajectory interpolation is exact), a pinhole and a distorted camera, and a
// LiDAR whose points are stored in its frame at their own firing time.
#include "ingest/kapture/kapture_ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "ingest/colmap/colmap_model.h"
#include "util/error.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

constexpr double kWallZ = 4.0;
constexpr double kOccluderZ = 2.0;
constexpr double kOccluderHalf = 0.3;
constexpr int64_t kT0Us = 1'000'000;  // capture start, microseconds

// world_from_rig at time s (seconds after kT0Us): centre moves along x at 0.5 m/s, yaw about
// the world y axis at 0.2 rad/s. Linear centre + constant-rate rotation = what interpolation does.
Rigid3d WorldFromRig(double s) {
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * s, Eigen::Vector3d::UnitY()));
  pose.translation = Eigen::Vector3d(0.5 * s, 0.0, 0.0);
  return pose;
}

// lidar_from_rig: 10 cm above the rig (y down), slightly tilted.
Rigid3d LidarFromRig() {
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  pose.translation = Eigen::Vector3d(0.0, 0.1, 0.05);
  return pose;
}

// Depth of the analytic scene along the camera ray through `pixel`.
double RayCastDepth(const Camera& camera, const Rigid3d& cam_from_world,
                    const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d n = camera.CamFromImg(pixel);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d origin = world_from_cam.translation;
  const Eigen::Vector3d direction = world_from_cam.rotation * Eigen::Vector3d(n.x(), n.y(), 1.0);
  double best = std::numeric_limits<double>::infinity();
  for (double plane : {kOccluderZ, kWallZ}) {
    const double s = (plane - origin.z()) / direction.z();
    if (s <= 0) continue;
    const Eigen::Vector3d hit = origin + s * direction;
    if (plane == kOccluderZ &&
        (std::abs(hit.x()) > kOccluderHalf || std::abs(hit.y()) > kOccluderHalf))
      continue;
    best = std::min(best, s);  // z-depth = s because direction has z = 1 in the camera frame
  }
  return best;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string PoseRow(const Rigid3d& p) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), "%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g",
                p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z(), p.translation.x(),
                p.translation.y(), p.translation.z());
  return buffer;
}

struct Fixture {
  fs::path root;
  Camera cam0 = Camera::Pinhole(64, 48, 50, 50, 32, 24);
  Camera cam1 = Camera::Create(CameraModelId::kOpenCv, 64, 48,
                               {52, 51, 31.5, 24.5, -0.05, 0.01, 0.001, -0.001});
};

// Writes the capture: 8 frames per camera at 10 Hz from t = 0.1 s, sweeps every 0.1 s.
Fixture WriteCapture(const std::string& name, bool with_broken_records) {
  Fixture f;
  f.root = fs::path(DND_BINARY_DIR) / "test_tmp" / ("kapture_ingest_" + name);
  fs::remove_all(f.root);
  const fs::path sensors = f.root / "kapture" / "sensors";
  WriteText(sensors / "sensors.txt",
            "# kapture format: 1.1\n"
            "cam0, , camera, PINHOLE, 64, 48, 50, 50, 32, 24\n"
            "cam1, , camera, OPENCV, 64, 48, 52, 51, 31.5, 24.5, -0.05, 0.01, 0.001, -0.001\n"
            "lidar0, , lidar\nphone_ble, , bluetooth\n");
  Rigid3d cam1_from_rig;
  cam1_from_rig.translation = Eigen::Vector3d(-0.1, 0, 0);
  WriteText(sensors / "rigs.txt",
            "# kapture format: 1.1\nrig, cam0, 1, 0, 0, 0, 0, 0, 0\nrig, cam1, " +
                PoseRow(cam1_from_rig) + "\nrig, lidar0, " + PoseRow(LidarFromRig()) + "\n");
  std::string trajectory = "# kapture format: 1.1\n";
  for (int k = 0; k <= 100; ++k) {  // 100 Hz for 1 s
    trajectory += std::to_string(kT0Us + k * 10000) + ", rig, " +
                  PoseRow(WorldFromRig(k * 0.01).Inverse()) + "\n";
  }
  WriteText(sensors / "trajectories.txt", trajectory);
  std::string records = "# kapture format: 1.1\n";
  std::mt19937 rng(7);
  for (int cam = 0; cam < 2; ++cam) {
    for (int i = 0; i < 8; ++i) {
      const int64_t t = kT0Us + 100000 + i * 100000;
      const std::string path = "cam" + std::to_string(cam) + "/" + std::to_string(t) + ".png";
      records += std::to_string(t) + ", cam" + std::to_string(cam) + ", " + path + "\n";
      RgbImage image(64, 48, 3);
      for (uint8_t& v : image.data) v = static_cast<uint8_t>(rng() % 256);
      fs::create_directories((sensors / "records_data" / path).parent_path());
      if (!(with_broken_records && cam == 1 && i == 3))
        WriteRgb(sensors / "records_data" / path, image);
      // Binary masks: a 10x8 block and a separate 4x4 block = 2 people.
      InstanceMask mask(64, 48, 1, 0);
      for (int y = 5; y < 13; ++y)
        for (int x = 3; x < 13; ++x) mask.at(x, y) = 255;
      for (int y = 30; y < 34; ++y)
        for (int x = 50; x < 54; ++x) mask.at(x, y) = 255;
      const fs::path mask_path = f.root / "masks" / path;
      fs::create_directories(mask_path.parent_path());
      if (with_broken_records && cam == 0 && i == 5) {
        WriteInstanceMask(mask_path, InstanceMask(32, 24, 1, 0));  // wrong size
      } else {
        WriteInstanceMask(mask_path, mask);
      }
    }
  }
  if (with_broken_records)
    records += std::to_string(kT0Us + 5'000'000) + ", cam0, cam0/late.png\n";  // no pose
  WriteText(sensors / "records_camera.txt", records);
  // LiDAR sweeps: 0.1 s each from t = 0, points on the occluder and the wall.
  std::string lidar_records = "# kapture format: 1.1\n";
  const Rigid3d lidar_from_rig = LidarFromRig();
  for (int s = 0; s < 10; ++s) {
    const int64_t start_us = kT0Us + s * 100000;
    const std::string path = "lidar0/" + std::to_string(start_us) + ".pcd";
    lidar_records += std::to_string(start_us) + ", lidar0, " + path + "\n";
    if (with_broken_records && s == 9) continue;  // record without file
    if (with_broken_records && s == 8) {          // unreadable file
      WriteText(sensors / "records_data" / path, "# .PCD v0.7\nVERSION 0.7\nFIELDS x y\ngarbage\n");
      continue;
    }
    std::string body;
    int count = 0;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int k = 0; k < 3000; ++k) {
      const float t = static_cast<float>(k * (0.1 / 3000));
      const int64_t tau_ns = start_us * 1000 + std::llround(static_cast<double>(t) * 1e9);
      const double tau_s = (tau_ns - kT0Us * 1000) * 1e-9;
      Eigen::Vector3d world;
      if (k % 3 == 0) {
        world = Eigen::Vector3d(-kOccluderHalf + 2 * kOccluderHalf * unit(rng),
                                -kOccluderHalf + 2 * kOccluderHalf * unit(rng), kOccluderZ);
      } else {
        world = Eigen::Vector3d(-2.0 + 4.0 * unit(rng), -1.5 + 3.0 * unit(rng), kWallZ);
      }
      const Rigid3d lidar_from_world = lidar_from_rig * WorldFromRig(tau_s).Inverse();
      const Eigen::Vector3d p = lidar_from_world * world;
      char line[160];
      std::snprintf(line, sizeof(line), "%.9g %.9g %.9g %.9g\n", static_cast<float>(p.x()),
                    static_cast<float>(p.y()), static_cast<float>(p.z()), t);
      body += line;
      ++count;
    }
    const std::string header =
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z t\nSIZE 4 4 4 4\nTYPE F F F F\n"
        "COUNT 1 1 1 1\nWIDTH " +
        std::to_string(count) +
        "\nHEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
        std::to_string(count) + "\nDATA ascii\n";
    WriteText(sensors / "records_data" / path, header + body);
  }
  WriteText(sensors / "records_lidar.txt", lidar_records);
  // A generator's scene file beside the capture is never read: world up comes from --world-up.
  WriteText(f.root / "oracle" / "scene.json", R"({"world_up": [0, -1, 0]})");
  return f;
}

TEST(KaptureIngest, LidarGroundTruthMatchesRayCastAndDropsOccludedPoints) {
  Progress::SetQuiet(true);
  const Fixture f = WriteCapture("gt", false);
  const KaptureCapture capture = ReadKapture(f.root / "kapture");
  const KapturePoses poses(capture, TimestampUnit::kMicroseconds, 50'000'000);
  GroundTruthSourceOptions options;
  GroundTruthSource source(capture, poses, TimestampUnit::kMicroseconds, options);
  for (const char* sensor : {"cam0", "cam1"}) {
    const int64_t t = kT0Us + 400000;
    const std::optional<Rigid3d> cam_from_world = poses.SensorFromWorld(sensor, t);
    ASSERT_TRUE(cam_from_world.has_value());
    const Camera camera = TargetPinholeCamera(*capture.Sensor(sensor).camera, 0);
    int num_records = 0;
    const GroundTruthImage gt = source.ForImage(t, *cam_from_world, camera, true, &num_records);
    // Window 0.3 s around 0.4 s: sweeps starting at 0.3, 0.4, 0.5 s (0.25..0.55).
    EXPECT_EQ(num_records, 3);
    EXPECT_GT(gt.num_occluded, 100);
    int64_t kept = 0, exact = 0, wall_behind_occluder = 0;
    double worst = 0;
    for (const ProjectedPoint& p : gt.points) {
      const double expected = RayCastDepth(camera, *cam_from_world, p.pixel);
      const double rel = std::abs(p.z - expected) / expected;
      if (p.kept) {
        ++kept;
        worst = std::max(worst, rel);
        exact += rel < 1e-5 ? 1 : 0;
      } else if (rel > 0.1) {
        ++wall_behind_occluder;
      }
    }
    EXPECT_GT(kept, 2000);
    // Every kept point equals the ray cast at its sub-pixel position.
    EXPECT_EQ(exact, kept) << sensor << ": worst relative error " << worst;
    EXPECT_GT(wall_behind_occluder, 100);
    // The depth map holds the nearest kept point; confidence counts agreeing points.
    int64_t valid = 0;
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const float z = gt.depth.at(x, y);
        if (z <= 0) {
          EXPECT_EQ(gt.confidence.at(x, y), 0.0f);
          continue;
        }
        ++valid;
        EXPECT_GE(gt.confidence.at(x, y), 1.0f);
        const double centre =
            RayCastDepth(camera, *cam_from_world, Eigen::Vector2d(x + 0.5, y + 0.5));
        // Within a pixel the wall and the occluder are planar: 3 % covers the slant.
        if (std::abs(centre - kOccluderZ) < 0.5) {
          EXPECT_NEAR(z, centre, 0.06 * centre);
        }
      }
    }
    EXPECT_EQ(valid, gt.num_written);
    EXPECT_GT(valid, 500);
  }
}

TEST(KaptureIngest, PoseTableReplaysKapturePosesBitForBit) {
  const Fixture f = WriteCapture("pose_table", false);
  const KaptureCapture capture = ReadKapture(f.root / "kapture");
  const KapturePoses poses(capture, TimestampUnit::kMicroseconds, 50'000'000);
  const std::unique_ptr<const WorldFromSensorTable> table =
      WorldFromSensorTable::Create(capture, poses, TimestampUnit::kMicroseconds, "lidar0");
  ASSERT_NE(table, nullptr);
  std::mt19937_64 rng(3);
  size_t cursor = 0;
  int64_t compared = 0, outside = 0;
  std::vector<int64_t> times;
  for (int k = 0; k < 20000; ++k) times.push_back(kT0Us * 1000 - 50'000'000 + k * 55'001);
  for (int k = 0; k <= 100; ++k) times.push_back((kT0Us + k * 10000) * 1000);  // exact rows
  for (int k = 0; k < 2000; ++k) times.push_back(static_cast<int64_t>(rng() % 1'200'000'000));
  for (int64_t t : times) {
    const std::optional<Rigid3d> expected = poses.SensorFromWorldAtNs("lidar0", t);
    const std::optional<Rigid3d> actual = table->At(t, &cursor);
    ASSERT_EQ(expected.has_value(), actual.has_value()) << t;
    if (!expected) {
      ++outside;
      continue;
    }
    const Rigid3d world_from_lidar = expected->Inverse();
    for (int i = 0; i < 4; ++i)
      ASSERT_EQ(world_from_lidar.rotation.coeffs()[i], actual->rotation.coeffs()[i]) << t;
    for (int i = 0; i < 3; ++i)
      ASSERT_EQ(world_from_lidar.translation[i], actual->translation[i]) << t;
    ++compared;
  }
  EXPECT_GT(compared, 10000);
  EXPECT_GT(outside, 100);
}

TEST(KaptureIngest, WritesAValidSplitAndCountsBrokenRecords) {
  Progress::SetQuiet(true);
  const Fixture f = WriteCapture("split", true);
  KaptureIngestOptions options;
  options.input = f.root / "kapture";
  options.out = f.root / "split";
  options.masks = f.root / "masks";
  options.sparse = "none";
  options.test_sequences = {"cam1"};
  options.world_up = Eigen::Vector3d(0, -2, 0);  // normalised into split.json
  const KaptureIngestSummary summary = IngestKapture(options, Provenance::ForCurrentProcess());
  EXPECT_EQ(summary.records, 17);
  EXPECT_EQ(summary.skipped_no_pose, 1);
  EXPECT_EQ(summary.skipped_missing_image, 1);
  EXPECT_EQ(summary.frames_written, 15);
  EXPECT_EQ(summary.masks_bad, 1);
  EXPECT_EQ(summary.masks_written, 14);
  EXPECT_EQ(summary.gt.records_missing_or_empty, 1);
  EXPECT_EQ(summary.gt.records_unreadable, 1);
  EXPECT_EQ(summary.frames_with_gt, 15);
  const Split split = ReadSplit(options.out);
  EXPECT_EQ(split.frames.size(), 15u);
  ASSERT_TRUE(split.info.world_up.has_value());
  EXPECT_NEAR(split.info.world_up->y(), -1.0, 1e-12);
  EXPECT_EQ(split.info.mask_source, "external");  // no guess from the path
  EXPECT_EQ(split.info.mask_kind, "binary_components");
  EXPECT_EQ(split.info.camera_model, "PINHOLE");
  EXPECT_EQ(split.info.max_neighbor_dt_ns.value_or(0), 150'000'000);
  const int64_t first = split.FindFrame("cam0_000000");
  ASSERT_GE(first, 0);
  const FrameRecord& frame = split.frames[first];
  EXPECT_EQ(frame.partition, Partition::kTrain);
  EXPECT_EQ(frame.stats.num_people, 2);
  EXPECT_NEAR(frame.stats.crowd_density, (80.0 + 16.0) / (64 * 48), 1e-12);
  EXPECT_EQ(*frame.timestamp_ns, (kT0Us + 100000) * 1000);
  const int64_t distorted = split.FindFrame("cam1_000004");
  ASSERT_GE(distorted, 0);
  EXPECT_EQ(split.frames[distorted].partition, Partition::kTest);
  EXPECT_EQ(split.frames[distorted].camera.model, CameraModelId::kPinhole);
  // Skipped frames keep their index gap: cam1_000003 is missing.
  EXPECT_LT(split.FindFrame("cam1_000003"), 0);
  // The undistorted mask keeps instance ids (nearest sampling): only 0, 1, 2.
  const InstanceMask mask = ReadInstanceMask(split.Resolve(split.frames[distorted].mask));
  for (uint16_t v : mask.data) EXPECT_LE(v, 2);
  const std::vector<ValidationProblem> problems = ValidateSplit(options.out, ValidationOptions());
  for (const ValidationProblem& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
  EXPECT_TRUE(fs::exists(options.out / "provenance.json"));
}

TEST(KaptureIngest, DepthSensorIsRegisteredThroughTheRig) {
  Progress::SetQuiet(true);
  Fixture f = WriteCapture("depth", false);
  const fs::path sensors = f.root / "kapture" / "sensors";
  // An RGB-D rig: depth0 sits 5 cm right of cam0 and sees only the wall (no occluder here).
  {
    std::ofstream(sensors / "sensors.txt", std::ios::app)
        << "depth0, , depth, PINHOLE, 40, 30, 30, 30, 20, 15\n";
    std::ofstream(sensors / "rigs.txt", std::ios::app) << "rig, depth0, 1, 0, 0, 0, -0.05, 0, 0\n";
  }
  const Camera depth_camera = Camera::Pinhole(40, 30, 30, 30, 20, 15);
  std::string records = "# kapture format: 1.1\n";
  for (int i = 0; i < 8; ++i) {
    const int64_t t = kT0Us + 100000 + i * 100000;
    Rigid3d depth_from_rig;
    depth_from_rig.translation = Eigen::Vector3d(-0.05, 0, 0);
    const Rigid3d depth_from_world = depth_from_rig * WorldFromRig((t - kT0Us) * 1e-6).Inverse();
    DepthMap depth(40, 30, 1, 0.0f);
    const Rigid3d world_from_depth = depth_from_world.Inverse();
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 40; ++x) {
        const Eigen::Vector2d n = depth_camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
        const Eigen::Vector3d d = world_from_depth.rotation * Eigen::Vector3d(n.x(), n.y(), 1);
        depth.at(x, y) = static_cast<float>((kWallZ - world_from_depth.translation.z()) / d.z());
      }
    }
    const std::string path = "depth0/" + std::to_string(t) + ".depth";
    records += std::to_string(t) + ", depth0, " + path + "\n";
    DepthEncoding encoding;
    encoding.format = "kapture_depth";
    fs::create_directories((sensors / "records_data" / path).parent_path());
    WriteDepth(sensors / "records_data" / path, depth, encoding);
  }
  WriteText(sensors / "records_depth.txt", records);
  const KaptureCapture capture = ReadKapture(f.root / "kapture");
  const KapturePoses poses(capture, TimestampUnit::kMicroseconds, 50'000'000);
  GroundTruthSourceOptions options;
  options.kind = GroundTruthKind::kDepth;
  options.window_s = 0.01;  // the depth map of the image's own time only
  GroundTruthSource source(capture, poses, TimestampUnit::kMicroseconds, options);
  const int64_t t = kT0Us + 300000;
  const Rigid3d cam_from_world = *poses.SensorFromWorld("cam0", t);
  int num_records = 0;
  const GroundTruthImage gt = source.ForImage(t, cam_from_world, f.cam0, true, &num_records);
  EXPECT_EQ(num_records, 1);
  EXPECT_EQ(gt.num_input, 40 * 30);
  int64_t checked = 0;
  for (const ProjectedPoint& p : gt.points) {
    // Wall only: the analytic wall depth along the ray (the occluder is not in the depth maps).
    const Eigen::Vector2d n = f.cam0.CamFromImg(p.pixel);
    const Rigid3d world_from_cam = cam_from_world.Inverse();
    const Eigen::Vector3d d = world_from_cam.rotation * Eigen::Vector3d(n.x(), n.y(), 1);
    const double expected = (kWallZ - world_from_cam.translation.z()) / d.z();
    EXPECT_NEAR(p.z, expected, 1e-5 * expected);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(gt.num_written, 600);
}

TEST(KaptureIngest, KaptureSparsePointsAndMissingSensorError) {
  Progress::SetQuiet(true);
  const fs::path root = fs::path(DND_SHARED_DATA_DIR) / "kapture/maupertuis/kapture";
  if (!fs::exists(root)) GTEST_SKIP() << "fixture missing: " << root;
  KaptureIngestOptions options;
  options.input = root;
  options.out = fs::path(DND_BINARY_DIR) / "test_tmp" / "kapture_ingest_maupertuis";
  options.timestamp_unit = TimestampUnit::kSequence;
  options.sparse = "kapture";
  options.scale = "relative";
  const KaptureIngestSummary summary = IngestKapture(options, Provenance::ForCurrentProcess());
  EXPECT_EQ(summary.frames_written, 4);
  EXPECT_EQ(summary.frames_over_100_sparse, 4);
  const Split split = ReadSplit(options.out);
  EXPECT_EQ(split.info.sparse_scale, "relative");
  EXPECT_FALSE(split.frames[0].timestamp_ns.has_value());
  // 00.jpg observes 791 points (some share a pixel).
  EXPECT_EQ(split.frames[0].extra.at("sparse_stats").at("input").get<int64_t>(), 791);
  const DepthMap sparse =
      ReadDepth(split.Resolve(split.frames[0].sparse), DepthEncoding{"auto", 0});
  EXPECT_EQ(CountValidDepth(sparse), split.frames[0].stats.num_sparse);
  options.sensors = {"cam_99"};
  try {
    IngestKapture(options, Provenance::ForCurrentProcess());
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("cam_99"), std::string::npos) << error.what();
  }
  options.sensors = {"gps_00001"};
  EXPECT_THROW(IngestKapture(options, Provenance::ForCurrentProcess()), Error);
}

// Adds points3d.txt (points on the wall) and observations.txt (every image observes every
// point) so that --sparse kapture gives sparse depth without COLMAP.
void WriteKaptureReconstruction(const Fixture& f) {
  std::string points = "# kapture format: 1.1\n", observations = "# kapture format: 1.1\n";
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 60; ++k) {
    char line[128];
    std::snprintf(line, sizeof(line), "%.9g, %.9g, %.9g\n", -1.5 + 3.0 * unit(rng),
                  -1.0 + 2.0 * unit(rng), kWallZ);
    points += line;
    observations += std::to_string(k) + ", SIFT";
    for (int cam = 0; cam < 2; ++cam) {
      for (int i = 0; i < 8; ++i) {
        const int64_t t = kT0Us + 100000 + i * 100000;
        observations +=
            ", cam" + std::to_string(cam) + "/" + std::to_string(t) + ".png, " + std::to_string(k);
      }
    }
    observations += "\n";
  }
  WriteText(f.root / "kapture" / "reconstruction" / "points3d.txt", points);
  WriteText(f.root / "kapture" / "reconstruction" / "observations.txt", observations);
}

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

KaptureIngestOptions ShardTestOptions(const Fixture& f, const std::string& out) {
  KaptureIngestOptions options;
  options.input = f.root / "kapture";
  options.out = f.root / out;
  options.masks = f.root / "masks";
  options.sparse = "kapture";
  options.test_sequences = {"cam1"};
  return options;
}

KaptureIngestSummary RunStage(KaptureIngestOptions options, const std::string& stage,
                              const std::string& shard = "") {
  options.stage = stage;
  options.shard = shard;
  return IngestKapture(options, Provenance::ForCurrentProcess());
}

TEST(KaptureIngestShards, ShardedRunAndMergeEqualStageAll) {
  Progress::SetQuiet(true);
  const Fixture f = WriteCapture("shards", true);
  WriteKaptureReconstruction(f);
  const KaptureIngestOptions all_options = ShardTestOptions(f, "split_all");
  const KaptureIngestSummary all = IngestKapture(all_options, Provenance::ForCurrentProcess());
  ASSERT_EQ(all.frames_written, 15);
  ASSERT_EQ(all.frames_with_sparse, 15);

  const KaptureIngestOptions options = ShardTestOptions(f, "split_sharded");
  RunStage(options, "model");
  EXPECT_TRUE(fs::exists(options.out / "shards" / "plan.json"));
  EXPECT_FALSE(fs::exists(options.out / "split.json"));
  int64_t frames_written = 0, records = 0;
  for (int i = 0; i < 3; ++i) {
    const KaptureIngestSummary shard = RunStage(options, "frames", std::to_string(i) + "/3");
    EXPECT_EQ(shard.frames_reused, 0);
    frames_written += shard.frames_written;
    records += shard.records;
    EXPECT_FALSE(fs::exists(options.out / "split.json"));
  }
  EXPECT_EQ(records, 17);  // 17 candidates, each in exactly one shard
  EXPECT_EQ(frames_written, 15);
  const KaptureIngestSummary merged = RunStage(options, "merge");
  EXPECT_EQ(merged.frames_written, all.frames_written);
  EXPECT_EQ(merged.skipped_no_pose, all.skipped_no_pose);
  EXPECT_EQ(merged.skipped_missing_image, all.skipped_missing_image);
  EXPECT_EQ(merged.masks_written, all.masks_written);
  EXPECT_EQ(merged.masks_bad, all.masks_bad);
  EXPECT_EQ(merged.frames_with_gt, all.frames_with_gt);
  EXPECT_EQ(merged.gt_points_projected, all.gt_points_projected);
  EXPECT_EQ(merged.frames_with_sparse, all.frames_with_sparse);
  EXPECT_EQ(merged.sparse_points_total, all.sparse_points_total);
  // Record counters are the union over records, not a per-shard sum.
  EXPECT_EQ(merged.gt.records_loaded, all.gt.records_loaded);
  EXPECT_EQ(merged.gt.records_missing_or_empty, 1);
  EXPECT_EQ(merged.gt.records_unreadable, 1);
  EXPECT_EQ(merged.gt.points_loaded, all.gt.points_loaded);

  // Same frames (ids, poses, stats, paths) and byte-identical files.
  EXPECT_EQ(FileBytes(options.out / "frames.jsonl"), FileBytes(all_options.out / "frames.jsonl"));
  const Split a = ReadSplit(all_options.out);
  const Split b = ReadSplit(options.out);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  int64_t compared = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].id, b.frames[i].id);
    for (const auto& [pa, pb] :
         {std::make_pair(a.frames[i].rgb, b.frames[i].rgb),
          std::make_pair(a.frames[i].gt, b.frames[i].gt),
          std::make_pair(a.frames[i].gt_confidence, b.frames[i].gt_confidence),
          std::make_pair(a.frames[i].mask, b.frames[i].mask),
          std::make_pair(a.frames[i].sparse, b.frames[i].sparse)}) {
      ASSERT_EQ(pa, pb);
      if (pa.empty()) continue;
      const std::string bytes = FileBytes(a.Resolve(pa));
      EXPECT_FALSE(bytes.empty()) << pa;
      EXPECT_EQ(bytes, FileBytes(b.Resolve(pb))) << pa;
      ++compared;
    }
  }
  EXPECT_GE(compared, 15 * 4);
  EXPECT_EQ(a.info.mask_kind, b.info.mask_kind);
  EXPECT_EQ(a.info.sparse_source, b.info.sparse_source);
  EXPECT_EQ(a.info.max_neighbor_dt_ns, b.info.max_neighbor_dt_ns);
  EXPECT_EQ(a.info.extra.at("ingest_summary"), b.info.extra.at("ingest_summary"));
  const std::vector<ValidationProblem> problems = ValidateSplit(options.out, ValidationOptions());
  for (const ValidationProblem& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
}

// A COLMAP model of the 16 fixture frames (images named <frame id>.png, poses from the rig):
// points 0-5 observed by every image, 0 and 1 of them inside a person block of cam0_000002
// (dynamic), points 6-8 by two images only (short track), points 9-11 by every image outside
// the blocks.
ColmapModel FixtureModel(const Fixture& f) {
  ColmapModel model;
  model.cameras[1] = f.cam0;
  model.cameras[2] = Camera::Pinhole(64, 48, 52, 51, 31.5, 24.5);
  Rigid3d cam1_from_rig;
  cam1_from_rig.translation = Eigen::Vector3d(-0.1, 0, 0);
  for (int cam = 0; cam < 2; ++cam) {
    for (int i = 0; i < 8; ++i) {
      ColmapImage image;
      image.image_id = cam * 8 + i + 1;
      image.camera_id = cam + 1;
      image.name = "cam" + std::to_string(cam) + "_00000" + std::to_string(i) + ".png";
      const Rigid3d rig_from_world = WorldFromRig(0.1 + 0.1 * i).Inverse();
      image.cam_from_world = cam == 0 ? rig_from_world : cam1_from_rig * rig_from_world;
      model.images[image.image_id] = image;
    }
  }
  for (int k = 0; k < 12; ++k) {
    ColmapPoint3D point;
    point.point3d_id = k + 100;
    point.xyz = Eigen::Vector3d(-1.0 + 0.2 * k, -0.5 + 0.1 * k, kWallZ);
    for (auto& [id, image] : model.images) {
      if (k >= 6 && k <= 8 && id > 2) continue;  // short track: images 1 and 2 only
      ColmapPoint2D p;
      // Inside the 10x8 person block of cam0_000002 (image 3) for points 0 and 1.
      p.xy = (id == 3 && k < 2) ? Eigen::Vector2d(8, 9) : Eigen::Vector2d(30 + k, 40);
      p.point3d_id = point.point3d_id;
      point.track.push_back({id, static_cast<int64_t>(image.points2d.size())});
      image.points2d.push_back(p);
    }
    model.points3d[point.point3d_id] = point;
  }
  return model;
}

TEST(KaptureIngestShards, ColmapModelStageAllEqualsShardedAndDropsDynamicAndWeakPoints) {
  Progress::SetQuiet(true);
  const Fixture f = WriteCapture("shards_colmap", false);
  const fs::path model_dir = f.root / "model";
  WriteColmapModelBinary(FixtureModel(f), model_dir);
  KaptureIngestOptions all_options = ShardTestOptions(f, "split_all");
  all_options.sparse = "colmap";
  all_options.colmap_model = model_dir;
  const KaptureIngestSummary all = IngestKapture(all_options, Provenance::ForCurrentProcess());
  EXPECT_EQ(all.frames_written, 16);
  EXPECT_EQ(all.model_points, 12);
  EXPECT_EQ(all.dynamic_points_dropped, 2);
  EXPECT_EQ(all.weak_points_dropped, 3);
  EXPECT_GT(all.frames_with_sparse, 0);

  KaptureIngestOptions options = all_options;
  options.out = f.root / "split_sharded";
  RunStage(options, "model");
  for (int i = 0; i < 2; ++i) RunStage(options, "frames", std::to_string(i) + "/2");
  const KaptureIngestSummary merged = RunStage(options, "merge");
  EXPECT_EQ(merged.dynamic_points_dropped, 2);
  EXPECT_EQ(merged.weak_points_dropped, 3);
  EXPECT_EQ(merged.sparse_points_total, all.sparse_points_total);
  EXPECT_EQ(FileBytes(options.out / "frames.jsonl"), FileBytes(all_options.out / "frames.jsonl"));
  const Split a = ReadSplit(all_options.out);
  const Split b = ReadSplit(options.out);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    ASSERT_FALSE(a.frames[i].sparse.empty());
    EXPECT_EQ(FileBytes(a.Resolve(a.frames[i].sparse)), FileBytes(b.Resolve(b.frames[i].sparse)))
        << a.frames[i].sparse;
  }
  EXPECT_EQ(a.info.extra.at("ingest_summary"), b.info.extra.at("ingest_summary"));
}

TEST(KaptureIngestShards, RerunSkipsFinishedFramesAndRedoesBrokenOnes) {
  Progress::SetQuiet(true);
  const Fixture f = WriteCapture("shard_rerun", false);
  KaptureIngestOptions options = ShardTestOptions(f, "split");
  options.sparse = "none";
  RunStage(options, "model");
  const KaptureIngestSummary first = RunStage(options, "frames", "1/2");
  ASSERT_EQ(first.frames_written, 8);
  EXPECT_EQ(first.frames_reused, 0);
  const KaptureIngestSummary again = RunStage(options, "frames", "1/2");
  EXPECT_EQ(again.frames_written, 8);
  EXPECT_EQ(again.frames_reused, 8);
  EXPECT_EQ(again.frames_with_gt, first.frames_with_gt);
  EXPECT_EQ(again.masks_written, first.masks_written);
  EXPECT_EQ(again.gt.records_loaded, first.gt.records_loaded);

  // Shard 1 of 2 holds the last 8 candidates in time order: cam0/cam1 frames 4..7.
  const fs::path gt = options.out / "gt" / "cam1_000006.tiff";
  ASSERT_TRUE(fs::exists(gt)) << gt;
  const std::string gt_bytes = FileBytes(gt);
  fs::remove(gt);  // a deleted output
  const fs::path marker = options.out / "shards" / "frames" / "cam0_000005.json";
  ASSERT_TRUE(fs::exists(marker));
  fs::remove(marker);  // a frame of a killed run: files written, no marker
  // A truncated file with its marker in place.
  const fs::path rgb = options.out / "rgb" / "cam0_000007.png";
  const std::string rgb_bytes = FileBytes(rgb);
  std::ofstream(rgb, std::ios::binary | std::ios::trunc) << "x";
  const KaptureIngestSummary redo = RunStage(options, "frames", "1/2");
  EXPECT_EQ(redo.frames_written, 8);
  EXPECT_EQ(redo.frames_reused, 5);
  EXPECT_EQ(FileBytes(gt), gt_bytes);
  EXPECT_EQ(FileBytes(rgb), rgb_bytes);
  EXPECT_TRUE(fs::exists(marker));

  // Merge without shard 0 fails naming it.
  try {
    RunStage(options, "merge");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("shard_0_of_2.json"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(options.out / "split.json"));
  RunStage(options, "frames", "0/2");
  const KaptureIngestSummary merged = RunStage(options, "merge");
  EXPECT_EQ(merged.frames_written, 16);
  EXPECT_EQ(ReadSplit(options.out).frames.size(), 16u);
  // A merge after an output was deleted fails naming the frame.
  fs::remove(gt);
  EXPECT_THROW(RunStage(options, "merge"), Error);
  // Other options than the model stage's are refused.
  KaptureIngestOptions changed = options;
  changed.gt.window_s = 0.2;
  try {
    RunStage(changed, "frames", "0/2");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("lidar_window_s"), std::string::npos) << error.what();
  }
}

TEST(KaptureIngestShards, OptionsCheckStagesAndShards) {
  KaptureIngestOptions options;
  options.input = "in";
  options.out = "out";
  options.Check();
  for (const char* bad : {"3/3", "x/2", "1/0", "-1/2", "1", "1/2/3", "", " /2"}) {
    options.stage = "frames";
    options.shard = bad;
    EXPECT_THROW(options.Check(), Error) << "'" << bad << "'";
  }
  options.shard = "2/3";
  options.Check();
  EXPECT_EQ(ParseShardSpec("2/3"), std::make_pair(int64_t{2}, int64_t{3}));
  options.stage = "all";
  EXPECT_THROW(options.Check(), Error);  // --shard without --stage frames
  options.shard.clear();
  options.stage = "bogus";
  EXPECT_THROW(options.Check(), Error);
  // Blocks cover every position exactly once.
  int64_t covered = 0, last_end = 0;
  for (int64_t i = 0; i < 7; ++i) {
    const auto [begin, end] = ShardRange(100, i, 7);
    EXPECT_EQ(begin, last_end);
    covered += end - begin;
    last_end = end;
  }
  EXPECT_EQ(covered, 100);
  // --stage frames without a model stage names what to run.
  const Fixture f = WriteCapture("shard_noplan", false);
  KaptureIngestOptions frames = ShardTestOptions(f, "split");
  frames.sparse = "none";
  try {
    RunStage(frames, "frames", "0/2");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("--stage model"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace dnd
