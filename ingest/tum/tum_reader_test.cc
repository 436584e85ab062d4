#include "ingest/tum/tum_reader.h"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "tum_reader_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(TumRealFixture, DepthPngDecodesToTheDocumentedValues) {
  const fs::path path = fs::path(DND_SHARED_DATA_DIR) / "tum" / "TUM_depth.png";
  if (!fs::exists(path)) GTEST_SKIP() << "real TUM fixture absent: " << path;
  const DepthMap depth = ReadTumDepth(path);
  EXPECT_EQ(depth.width, 640);
  EXPECT_EQ(depth.height, 480);
  EXPECT_EQ(CountValidDepth(depth), 248250);
  float lo = 1e9f, hi = 0;
  for (float d : depth.data) {
    if (d <= 0) continue;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  EXPECT_FLOAT_EQ(lo, 7320.0f / 5000.0f);   // 1.464 m
  EXPECT_FLOAT_EQ(hi, 46655.0f / 5000.0f);  // 9.331 m
}

TEST(TumRealFixture, GroundtruthCameraHeightStaysInRange) {
  const fs::path path =
      fs::path(DND_SHARED_DATA_DIR) / "tum" / "freiburg2_desk_with_person-groundtruth.txt";
  if (!fs::exists(path)) GTEST_SKIP() << "real TUM fixture absent: " << path;
  int64_t duplicates = -1;
  const std::vector<TumPoseEntry> poses = ReadTumGroundtruth(path, &duplicates);
  // 36175 lines, 3 comments, 2 rows repeating the previous timestamp (e.g. 1311870487.8650).
  EXPECT_EQ(poses.size(), 36170u);
  EXPECT_EQ(duplicates, 2);
  // First data line: 1311870426.7955 -0.1402 -0.3611 1.5182 -0.4875 0.6734 -0.4454 0.3325
  EXPECT_EQ(poses[0].timestamp_ns, 1311870426795500000);
  EXPECT_EQ(poses[0].line, 4);
  EXPECT_NEAR(poses[0].world_from_cam.translation.z(), 1.5182, 1e-12);
  EXPECT_NEAR(
      poses[0].world_from_cam.rotation.w(),
      0.3325 / std::sqrt(0.4875 * 0.4875 + 0.6734 * 0.6734 + 0.4454 * 0.4454 + 0.3325 * 0.3325),
      1e-9);
  double lo = 1e9, hi = -1e9;
  for (const TumPoseEntry& pose : poses) {
    // world_from_cam: the translation is the camera centre in the z-up mocap world.
    const double height = pose.world_from_cam.translation.z();
    lo = std::min(lo, height);
    hi = std::max(hi, height);
  }
  EXPECT_GT(lo, 1.37);
  EXPECT_LT(lo, 1.40);
  EXPECT_GT(hi, 1.87);
  EXPECT_LT(hi, 1.90);
  // Read the wrong way round (as cam_from_world) the centre height leaves that band.
  double wrong_lo = 1e9, wrong_hi = -1e9;
  for (const TumPoseEntry& pose : poses) {
    const double z = pose.world_from_cam.Inverse().translation.z();
    wrong_lo = std::min(wrong_lo, z);
    wrong_hi = std::max(wrong_hi, z);
  }
  EXPECT_TRUE(wrong_lo < 1.3 || wrong_hi > 2.0);
}

TEST(TumFileList, ParsesExactTimestampsAndComments) {
  const fs::path dir = TempDir("list");
  WriteFileAtomic(
      dir / "rgb.txt",
      "# color images\n# timestamp filename\n1305031102.175304 rgb/1305031102.175304.png\n"
      "\n1305031102.2113 rgb/1305031102.2113.png\n");
  const std::vector<TumListEntry> list = ReadTumFileList(dir / "rgb.txt");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].timestamp_ns, 1305031102175304000);
  EXPECT_EQ(list[0].path, "rgb/1305031102.175304.png");
  EXPECT_EQ(list[0].line, 3);
  EXPECT_EQ(list[1].timestamp_ns, 1305031102211300000);
}

TEST(TumFileList, RejectsUnsortedDuplicateAndMalformedLines) {
  const fs::path dir = TempDir("bad_list");
  WriteFileAtomic(dir / "dup.txt", "1.000000 a.png\n1.000000 b.png\n");
  WriteFileAtomic(dir / "unsorted.txt", "2.0 a.png\n1.5 b.png\n");
  WriteFileAtomic(dir / "fields.txt", "2.0 a.png extra\n");
  WriteFileAtomic(dir / "stamp.txt", "2.0x a.png\n");
  try {
    ReadTumFileList(dir / "dup.txt");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("dup.txt:2: duplicate timestamp"), std::string::npos)
        << error.what();
  }
  try {
    ReadTumFileList(dir / "unsorted.txt");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("unsorted.txt:2: timestamps are not sorted"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ReadTumFileList(dir / "fields.txt"), Error);
  EXPECT_THROW(ReadTumFileList(dir / "stamp.txt"), Error);
  EXPECT_THROW(ReadTumFileList(dir / "missing.txt"), Error);
}

TEST(TumGroundtruth, QuaternionIsScalarLastAndMustBeUnit) {
  const fs::path dir = TempDir("gt");
  // 90 degrees about z: (qx qy qz qw) = (0 0 0.70710678 0.70710678).
  WriteFileAtomic(dir / "groundtruth.txt",
                  "# ts tx ty tz qx qy qz qw\n10.0 1 2 3 0 0 0.70710678 0.70710678\n");
  const std::vector<TumPoseEntry> poses = ReadTumGroundtruth(dir / "groundtruth.txt");
  ASSERT_EQ(poses.size(), 1u);
  const Eigen::Vector3d x = poses[0].world_from_cam.rotation * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x.y(), 1.0, 1e-6);
  EXPECT_NEAR(poses[0].world_from_cam.translation.x(), 1.0, 1e-12);
  WriteFileAtomic(dir / "bad.txt", "10.0 1 2 3 0 0 0.5 0.5\n");
  EXPECT_THROW(ReadTumGroundtruth(dir / "bad.txt"), Error);
  WriteFileAtomic(dir / "dup.txt", "10.0 1 2 3 0 0 0 1\n10.0 5 2 3 0 0 0 1\n11.0 1 2 3 0 0 0 1\n");
  int64_t duplicates = 0;
  const std::vector<TumPoseEntry> kept = ReadTumGroundtruth(dir / "dup.txt", &duplicates);
  EXPECT_EQ(duplicates, 1);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].world_from_cam.translation.x(), 1.0) << "the first row of a timestamp is kept";
  WriteFileAtomic(dir / "unsorted.txt", "11.0 1 2 3 0 0 0 1\n10.0 1 2 3 0 0 0 1\n");
  EXPECT_THROW(ReadTumGroundtruth(dir / "unsorted.txt"), Error);
}

TEST(AssociateTimestamps, OneToOneNearestWithinMaxDifference) {
  const int64_t ms = 1'000'000;
  const std::vector<int64_t> rgb = {0, 33 * ms, 66 * ms, 100 * ms, 200 * ms};
  const std::vector<int64_t> depth = {5 * ms, 30 * ms, 31 * ms, 90 * ms, 250 * ms};
  TumAssociationOptions options;
  const auto matches = AssociateTimestamps(rgb, depth, options);
  // 33<->31 (2 ms) first, 0<->5, 100<->90 (10 ms); 66 has 90 taken and nothing else within 20.
  ASSERT_EQ(matches.size(), 3u);
  EXPECT_EQ(matches[0], std::make_pair(size_t{0}, size_t{0}));
  EXPECT_EQ(matches[1], std::make_pair(size_t{1}, size_t{2}));
  EXPECT_EQ(matches[2], std::make_pair(size_t{3}, size_t{3}));
  // The difference must be strictly below the maximum (associate.py uses <).
  EXPECT_TRUE(AssociateTimestamps({0}, {20 * ms}, options).empty());
  EXPECT_EQ(AssociateTimestamps({0}, {19 * ms}, options).size(), 1u);
  // The offset is added to the second list.
  options.offset_ns = -50 * ms;
  const auto shifted = AssociateTimestamps({0}, {45 * ms, 52 * ms}, options);
  ASSERT_EQ(shifted.size(), 1u);
  EXPECT_EQ(shifted[0].second, 1u);
}

TEST(TumPublishedCalibration, ChoosesByNameAndConvertsThePrincipalPoint) {
  const TumCalibration fr3 = TumPublishedCalibration("rgbd_dataset_freiburg3_walking_xyz");
  EXPECT_EQ(fr3.name, "fr3");
  EXPECT_DOUBLE_EQ(fr3.camera.FocalX(), 535.4);
  EXPECT_DOUBLE_EQ(fr3.camera.PrincipalX(), 320.6);
  EXPECT_DOUBLE_EQ(fr3.camera.PrincipalY(), 248.1);
  EXPECT_FALSE(fr3.HasDistortion());
  const TumCalibration fr1 = TumPublishedCalibration("fr1_desk");
  EXPECT_EQ(fr1.name, "fr1");
  EXPECT_DOUBLE_EQ(fr1.camera.PrincipalX(), 319.1);
  EXPECT_TRUE(fr1.HasDistortion());
  EXPECT_EQ(TumPublishedCalibration("freiburg2_desk_with_person").name, "fr2");
  EXPECT_THROW(TumPublishedCalibration("my_sequence"), Error);
}

TEST(ReadTumDepth, RejectsEightBitPngs) {
  const fs::path dir = TempDir("bitdepth");
  cv::imwrite((dir / "d8.png").string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(7)));
  try {
    ReadTumDepth(dir / "d8.png");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("d8.png"), std::string::npos) << error.what();
  }
  cv::imwrite((dir / "d16.png").string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(5000)));
  EXPECT_FLOAT_EQ(ReadTumDepth(dir / "d16.png").at(1, 1), 1.0f);
}

}  // namespace
}  // namespace dnd
