#include "ingest/nyu/nyu_raw.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <tuple>

#include <gtest/gtest.h>

#include "core/split.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "ingest/nyu/nyu_ingest.h"
#include "ingest/nyu/pnp_chain.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path Fixture() { return fs::path(DND_SHARED_DATA_DIR) / "nyuv2"; }

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "nyu_raw_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::pair<float, float> Range(const DepthMap& depth) {
  float lo = 1e9f, hi = 0;
  for (float d : depth.data) {
    if (d <= 0) continue;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return {lo, hi};
}

TEST(ParseNyuRawFileName, ParsesKindsTimestampsAndCounters) {
  const auto r = ParseNyuRawFileName("r-1294439283.377657-2381571548.ppm");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->kind, 'r');
  EXPECT_EQ(r->timestamp_ns, 1294439283377657000);
  EXPECT_EQ(r->counter, 2381571548);
  EXPECT_EQ(ParseNyuRawFileName("d-12942.665769-31455701.pgm")->kind, 'd');
  EXPECT_FALSE(ParseNyuRawFileName("d-12942.665769-31455701.ppm").has_value());
  EXPECT_FALSE(ParseNyuRawFileName("INDEX.txt").has_value());
  EXPECT_FALSE(ParseNyuRawFileName("r-abc-1.ppm").has_value());
}

TEST(NyuRawDepth, RealFrameDecodesLittleEndianDisparityToMetres) {
  const fs::path path = Fixture() / "NYU_depth.pgm";
  if (!fs::exists(path)) GTEST_SKIP() << "real NYU fixture absent: " << path;
  const Image<uint16_t> raw = ReadPgm16(path, /*little_endian=*/true);
  ASSERT_EQ(raw.width, 640);
  ASSERT_EQ(raw.height, 480);
  const auto [raw_lo, raw_hi] = std::minmax_element(raw.data.begin(), raw.data.end());
  EXPECT_EQ(*raw_lo, 839);
  EXPECT_EQ(*raw_hi, 2047);
  const DepthMap depth = ReadNyuRawDepth(path);
  const auto [lo, hi] = Range(depth);
  EXPECT_NEAR(lo, 351.3 / (1092.5 - 839), 1e-5);  // 1.386 m
  EXPECT_NEAR(lo, 1.39, 0.005);
  EXPECT_NEAR(hi, 6.69, 0.005);
  int64_t invalid = 0;
  for (uint16_t v : raw.data) invalid += v == 2047;
  EXPECT_EQ(CountValidDepth(depth), static_cast<int64_t>(raw.data.size()) - invalid);
  // Read big-endian (as the PGM specification says) the samples exceed 11 bits.
  const Image<uint16_t> swapped = ReadPgm16(path, /*little_endian=*/false);
  EXPECT_GT(*std::max_element(swapped.data.begin(), swapped.data.end()), 2047);
}

TEST(NyuRawDepth, RejectsBigEndianAndTruncatedFiles) {
  const fs::path dir = TempDir("bad_pgm");
  std::string big = "P5\n2 1\n65535\n";
  big += std::string("\x03\x40\x00\x10", 4);  // little-endian 0x4003 > 2047
  WriteFileAtomic(dir / "big.pgm", big);
  try {
    ReadNyuRawDepth(dir / "big.pgm");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("exceeds 2047"), std::string::npos) << error.what();
  }
  WriteFileAtomic(dir / "short.pgm", "P5\n4 4\n65535\n\x01\x02");
  EXPECT_THROW(ReadPgm16(dir / "short.pgm", true), Error);
  WriteFileAtomic(dir / "p2.pgm", "P2\n1 1\n255\n7\n");
  EXPECT_THROW(ReadPgm16(dir / "p2.pgm", true), Error);
  WriteFileAtomic(dir / "ok.pgm", std::string("P5\n1 1\n65535\n\x00\x03", 16));
  EXPECT_EQ(ReadPgm16(dir / "ok.pgm", true).at(0, 0), 0x0300);
}

TEST(NyuToolboxCalibration, MatchesTheToolboxFormulas) {
  const NyuCalibration c = NyuToolboxCalibration();
  EXPECT_DOUBLE_EQ(c.rgb_camera.PrincipalX(), 3.2558244941119034e+02 - 0.5);
  EXPECT_EQ(c.rgb_camera.model, CameraModelId::kPinhole);
  // The toolbox, literally: R = inv(R0') with R0 = -reshape(L, [3 3]); T = [t_x; t_z; t_y];
  // X = (xx - cx_d) * z / fx_d (1-based xx); P = R * [X; Y; Z] + T; x = P_x * fx_rgb / P_z +
  // cx_rgb.
  const double l[9] = {9.9997798940829263e-01,  5.0518419386157446e-03, 4.3011152014118693e-03,
                       -5.0359919480810989e-03, 9.9998051861143999e-01, -3.6879781309514218e-03,
                       -4.3196624923060242e-03, 3.6662365748484798e-03, 9.9998394948385538e-01};
  Eigen::Matrix3d r0;
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) r0(row, col) = -l[col * 3 + row];  // column-major reshape
  }
  const Eigen::Matrix3d r_toolbox = r0.transpose().inverse();
  const Eigen::Vector3d t_toolbox(2.5031875059141302e-02, -2.9342312935846411e-04,
                                  6.6238747008330102e-04);
  const double fx_d = 5.8262448167737955e+02, fy_d = 5.8269103270988637e+02;
  const double cx_d = 3.1304475870804731e+02, cy_d = 2.3844389626620386e+02;
  const double fx_rgb = 5.1885790117450188e+02, fy_rgb = 5.1946961112127485e+02;
  const double cx_rgb = 3.2558244941119034e+02, cy_rgb = 2.5373616633400465e+02;
  const Camera depth_pinhole = c.depth_camera.PinholePart();
  for (const auto& [u, v, z] : {std::tuple<double, double, double>{1, 1, 0.8},
                                {320, 240, 2.5},
                                {640, 480, 6.0},
                                {100, 400, 1.3}}) {
    const Eigen::Vector3d p_tb((u - cx_d) * z / fx_d, (v - cy_d) * z / fy_d, z);
    const Eigen::Vector3d w = r_toolbox * p_tb + t_toolbox;
    const double x_tb = w.x() * fx_rgb / w.z() + cx_rgb;
    const double y_tb = w.y() * fy_rgb / w.z() + cy_rgb;
    // Ours, in COLMAP's convention: the 1-based pixel u is at u - 0.5.
    const Eigen::Vector2d ray = depth_pinhole.CamFromImg(Eigen::Vector2d(u - 0.5, v - 0.5));
    const Eigen::Vector3d p = c.rgb_from_depth * Eigen::Vector3d(ray.x() * z, ray.y() * z, z);
    const Eigen::Vector2d pixel = c.rgb_camera.ImgFromCam(p);
    EXPECT_NEAR(pixel.x(), x_tb - 0.5, 1e-6);
    EXPECT_NEAR(pixel.y(), y_tb - 0.5, 1e-6);
    EXPECT_NEAR(p.z(), -w.z(), 1e-9) << "the toolbox's frame is ours negated";
  }
  // The depth camera sits about 2.5 cm to the side of the colour camera.
  EXPECT_NEAR(ProjectionCenter(c.rgb_from_depth.Inverse()).norm(), 0.02504, 1e-4);
}

class RealNyuFrame : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(Fixture() / "NYU_depth.pgm")) {
      GTEST_SKIP() << "real NYU fixture absent: " << Fixture();
    }
    registration_ = std::make_unique<NyuDepthRegistration>(NyuToolboxCalibration());
    rgb_ = registration_->UndistortRgb(ReadRgb(Fixture() / "NYU_color.ppm"));
    raw_ = ReadNyuRawDepth(Fixture() / "NYU_depth.pgm");
    depth_ = registration_->Register(raw_);
  }
  std::unique_ptr<NyuDepthRegistration> registration_;
  RgbImage rgb_;
  DepthMap raw_;
  DepthMap depth_;
};

TEST_F(RealNyuFrame, RegistrationKeepsTheDepthRangeAndMostPixels) {
  EXPECT_EQ(depth_.width, 640);
  const auto [lo, hi] = Range(depth_);
  EXPECT_GT(lo, 1.35);
  EXPECT_LT(hi, 6.75);
  const double kept = static_cast<double>(CountValidDepth(depth_)) / CountValidDepth(raw_);
  EXPECT_GT(kept, 0.8);
  EXPECT_LE(kept, 1.0);
}

TEST_F(RealNyuFrame, PnpRecoversAKnownMotion) {
  // Render the frame from a second camera with a known tp_from_t (forward splat, z-buffer).
  const Camera& camera = registration_->calibration().rgb_camera;
  Rigid3d tp_from_t;
  tp_from_t.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.035, Eigen::Vector3d(0.2, 1, 0.1).normalized()));
  tp_from_t.translation = Eigen::Vector3d(0.06, -0.02, 0.04);
  RgbImage rendered(640, 480, 3, 0);
  DepthMap zbuffer(640, 480, 1, 0.0f);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const float z = depth_.at(x, y);
      if (z <= 0) continue;
      const Eigen::Vector2d ray = camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d q = tp_from_t * Eigen::Vector3d(ray.x() * z, ray.y() * z, z);
      const Eigen::Vector2d pixel = camera.ImgFromCam(q);
      const int px = static_cast<int>(std::floor(pixel.x())),
                py = static_cast<int>(std::floor(pixel.y()));
      for (int dy = 0; dy <= 1; ++dy) {
        for (int dx = 0; dx <= 1; ++dx) {
          const int u = px + dx, v = py + dy;
          if (u < 0 || v < 0 || u >= 640 || v >= 480) continue;
          if (zbuffer.at(u, v) > 0 && zbuffer.at(u, v) <= q.z()) continue;
          zbuffer.at(u, v) = static_cast<float>(q.z());
          for (int c = 0; c < 3; ++c) rendered.at(u, v, c) = rgb_.at(x, y, c);
        }
      }
    }
  }
  PnpChainOptions options;
  const PnpFeatures previous = ExtractPnpFeatures(rgb_, options);
  const PnpFeatures current = ExtractPnpFeatures(rendered, options);
  const PnpResult result = EstimatePoseFromPrevious(previous, depth_, current, camera, options);
  ASSERT_TRUE(result.ok) << result.failure;
  std::printf(
      "PnP on a rendered view: %d matches with depth, %d inliers, translation error %.4f m, "
      "rotation error %.4f deg\n",
      result.num_with_depth, result.num_inliers,
      (result.tp_from_t.translation - tp_from_t.translation).norm(),
      RotationDifferenceDeg(result.tp_from_t, tp_from_t));
  EXPECT_GT(result.num_inliers, 100);
  EXPECT_LT((result.tp_from_t.translation - tp_from_t.translation).norm(), 0.01);
  EXPECT_LT(RotationDifferenceDeg(result.tp_from_t, tp_from_t), 0.3);
  // An unrelated image fails instead of giving a pose.
  RgbImage noise(640, 480, 3, 0);
  for (size_t i = 0; i < noise.data.size(); ++i)
    noise.data[i] = static_cast<uint8_t>((i * 2654435761u) >> 24);
  const PnpResult bad = EstimatePoseFromPrevious(
      previous, depth_, ExtractPnpFeatures(noise, options), camera, options);
  EXPECT_FALSE(bad.ok);
}

TEST_F(RealNyuFrame, RawIngestChainsPosesAndCountsFrames) {
  Progress::SetQuiet(true);
  const fs::path root = TempDir("ingest");
  const fs::path scene = root / "dumps" / "bedroom_0001";
  fs::create_directories(scene);
  // 12 synchronised pairs 1/30 s apart (depth 3 ms after colour); with step 10 frames 0 and 10
  // are kept. Plus files the reader ignores.
  for (int k = 0; k < 12; ++k) {
    const std::string t_rgb = "1000." + std::to_string(100000 + k * 33333).substr(0, 6);
    const std::string t_depth = "1000." + std::to_string(103000 + k * 33333).substr(0, 6);
    fs::create_symlink(fs::absolute(Fixture() / "NYU_color.ppm"),
                       scene / ("r-" + t_rgb + "-" + std::to_string(k) + ".ppm"));
    fs::create_symlink(fs::absolute(Fixture() / "NYU_depth.pgm"),
                       scene / ("d-" + t_depth + "-" + std::to_string(k) + ".pgm"));
  }
  WriteFileAtomic(scene / "a-1000.100000-1.dump", "x");
  WriteFileAtomic(scene / "INDEX.txt", "x");
  // A second scene whose first kept depth dump is truncated.
  const fs::path scene2 = root / "dumps" / "kitchen_0002";
  fs::create_directories(scene2);
  fs::create_symlink(fs::absolute(Fixture() / "NYU_color.ppm"), scene2 / "r-5.000000-1.ppm");
  WriteFileAtomic(scene2 / "d-5.001000-1.pgm", "P5\n640 480\n65535\n\x01");

  NyuRawIngestOptions options;
  options.input_dir = root / "dumps";
  options.out_dir = root / "split";
  const NyuRawIngestSummary summary = IngestNyuRaw(options);
  EXPECT_EQ(summary.scenes, 2);
  EXPECT_EQ(summary.depth_files, 13);
  EXPECT_EQ(summary.rgb_files, 13);
  EXPECT_EQ(summary.other_files, 2);
  EXPECT_EQ(summary.synced, 13);
  EXPECT_EQ(summary.kept_after_step, 3);
  EXPECT_EQ(summary.skipped_unreadable, 1);
  EXPECT_EQ(summary.frames_written, 2);
  EXPECT_EQ(summary.pnp_ok, 1);
  EXPECT_EQ(summary.pnp_failed, 0);
  EXPECT_GT(summary.inliers_min, 100);
  const Split split = ReadSplit(options.out_dir);
  EXPECT_EQ(split.info.pose_source, "pnp_chain");
  EXPECT_FALSE(split.info.world_up.has_value());
  ASSERT_EQ(split.frames.size(), 2u);
  EXPECT_EQ(split.frames[0].id, "bedroom_0001_000000");
  EXPECT_EQ(split.frames[1].id, "bedroom_0001_000010");
  EXPECT_EQ(split.frames[1].sequence, "bedroom_0001");
  EXPECT_EQ(split.frames[1].extra.at("raw_rgb"), "r-1000.433330-10.ppm");
  // Identical images: the chained pose is the identity.
  ASSERT_TRUE(split.frames[1].cam_from_world.has_value());
  EXPECT_LT(split.frames[1].cam_from_world->translation.norm(), 0.005);
  EXPECT_LT(RotationDifferenceDeg(*split.frames[1].cam_from_world, Rigid3d()), 0.1);
  EXPECT_EQ(split.Neighbors(1)[0], 0);
  const auto problems =
      ValidateSplit(options.out_dir, ValidationOptions::FromRequireList("gt,sparse,pose"));
  for (const auto& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
}

}  // namespace
}  // namespace dnd
