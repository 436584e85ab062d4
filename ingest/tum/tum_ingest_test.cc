#include "ingest/tum/tum_ingest.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "ingest/tum/tum_reader.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// A sequence folder made of the real TUM frame repeated at several timestamps.
class TumIngestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::SetQuiet(true);
    fixture_ = fs::path(DND_SHARED_DATA_DIR) / "tum";
    if (!fs::exists(fixture_ / "TUM_color.png")) {
      GTEST_SKIP() << "real TUM fixture absent: " << fixture_;
    }
    root_ = fs::path(DND_BINARY_DIR) / "test_tmp" / "tum_ingest_test" /
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(root_);
  }

  // Writes a sequence with rgb at 10.000, 10.033, 10.066, 10.100, 10.133 (the last is listed but
  // missing), depth 5 ms later (10.100's depth is 30 ms away: no match), groundtruth every
  // 10 ms from 9.99 to 10.09 moving 1 m/s along x.
  fs::path MakeSequence(const std::string& name) {
    const fs::path dir = root_ / name;
    fs::create_directories(dir / "rgb");
    fs::create_directories(dir / "depth");
    std::string rgb_txt = "# color images\n# timestamp filename\n";
    std::string depth_txt = "# depth maps\n";
    const char* stamps[] = {"10.000000", "10.033000", "10.066000", "10.100000", "10.133000"};
    const char* depth_stamps[] = {"10.005000", "10.038000", "10.071000", "10.130000", "10.138000"};
    for (int i = 0; i < 5; ++i) {
      rgb_txt += StrCat(stamps[i], " rgb/", stamps[i], ".png\n");
      depth_txt += StrCat(depth_stamps[i], " depth/", depth_stamps[i], ".png\n");
      if (i < 4) fs::copy_file(fixture_ / "TUM_color.png", dir / "rgb" / StrCat(stamps[i], ".png"));
      fs::copy_file(fixture_ / "TUM_depth.png", dir / "depth" / StrCat(depth_stamps[i], ".png"));
    }
    WriteFileAtomic(dir / "rgb.txt", rgb_txt);
    WriteFileAtomic(dir / "depth.txt", depth_txt);
    std::string gt;
    // Rows at 9.99 .. 10.09 s every 10 ms (written explicitly to keep the text obvious).
    gt = "# timestamp tx ty tz qx qy qz qw\n";
    for (int k = 0; k <= 10; ++k) {
      const int64_t t_ms = 9990 + 10 * k;
      gt += StrCat(t_ms / 1000, ".", (t_ms % 1000) < 100 ? "0" : "", (t_ms % 1000) < 10 ? "0" : "",
                   t_ms % 1000, " ", 0.001 * (t_ms - 10000), " 0 1.5 0 0 0 1\n");
    }
    WriteFileAtomic(dir / "groundtruth.txt", gt);
    return dir;
  }

  fs::path fixture_;
  fs::path root_;
};

TEST_F(TumIngestTest, IngestsAndCountsSkips) {
  TumIngestOptions options;
  options.input_dir = MakeSequence("rgbd_dataset_freiburg3_walking_xyz");
  options.out_dir = root_ / "split";
  const TumIngestSummary summary = IngestTum(options);
  EXPECT_EQ(summary.rgb_entries, 5);
  EXPECT_EQ(summary.associated, 4);  // 10.100 has no depth within 0.02 s (10.130 goes to 10.133)
  EXPECT_EQ(summary.skipped_no_depth_match, 1);
  EXPECT_EQ(summary.skipped_missing_rgb, 1);  // 10.133 is listed but missing
  EXPECT_EQ(summary.skipped_no_pose, 0);
  EXPECT_EQ(summary.frames_written, 3);
  EXPECT_EQ(summary.partition, "test");  // walking_xyz is a test sequence in the list
  EXPECT_EQ(summary.camera_source, "published_fr3");

  const Split split = ReadSplit(options.out_dir);
  ASSERT_EQ(split.frames.size(), 3u);
  EXPECT_EQ(split.info.dataset, "tum_rgbd");
  ASSERT_TRUE(split.info.world_up.has_value());
  EXPECT_EQ(*split.info.world_up, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(split.info.pose_source, "known");
  EXPECT_EQ(split.info.sparse_source, "kinect_sift");
  EXPECT_EQ(split.info.extra.at("camera_source"), "published_fr3");
  const FrameRecord& f1 = split.frames[1];
  EXPECT_EQ(f1.id, "freiburg3_walking_xyz_10.033000");
  EXPECT_EQ(f1.sequence, "freiburg3_walking_xyz");
  EXPECT_EQ(f1.index, 1);
  EXPECT_EQ(*f1.timestamp_ns, 10033000000);
  EXPECT_DOUBLE_EQ(f1.camera.PrincipalX(), 320.6);
  // Camera centre at 10.033 s: x = 0.033 m (linear between 10.03 and 10.04), z = 1.5.
  ASSERT_TRUE(f1.cam_from_world.has_value());
  const Eigen::Vector3d centre = ProjectionCenter(*f1.cam_from_world);
  EXPECT_NEAR(centre.x(), 0.033, 1e-9);
  EXPECT_NEAR(centre.z(), 1.5, 1e-9);
  // Ground truth equals the Kinect PNG; sparse equals gt at its pixels.
  const DepthMap gt = ReadDepth(split.Resolve(f1.gt), split.info.encodings.at("gt"));
  const DepthMap original = ReadTumDepth(fixture_ / "TUM_depth.png");
  EXPECT_EQ(gt.data, original.data);
  EXPECT_EQ(f1.stats.num_gt, 248250);
  const DepthMap sparse = ReadDepth(split.Resolve(f1.sparse), split.info.encodings.at("sparse"));
  EXPECT_GT(CountValidDepth(sparse), 100);
  EXPECT_LE(CountValidDepth(sparse), 200);
  for (size_t i = 0; i < sparse.data.size(); ++i) {
    if (sparse.data[i] > 0) {
      ASSERT_EQ(sparse.data[i], gt.data[i]);
    }
  }
  // The colour PNG is copied byte for byte.
  EXPECT_EQ(ReadFileToString(split.Resolve(f1.rgb)), ReadFileToString(fixture_ / "TUM_color.png"));
  // Neighbours by sequence and index within 0.1 s.
  EXPECT_EQ(split.Neighbors(1)[0], 0);
  EXPECT_EQ(split.Neighbors(1)[1], 2);
  EXPECT_TRUE(fs::exists(options.out_dir / "provenance.json"));
  const auto problems =
      ValidateSplit(options.out_dir, ValidationOptions::FromRequireList("gt,sparse,pose"));
  for (const auto& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
  // A second run into the same folder needs --overwrite.
  EXPECT_THROW(IngestTum(options), Error);
}

TEST_F(TumIngestTest, Fr2IsUndistortedAndMasksAreRead) {
  TumIngestOptions options;
  options.input_dir = MakeSequence("rgbd_dataset_freiburg2_desk_with_person");
  options.out_dir = root_ / "split";
  // Masks for two of the frames: a block of person 3.
  options.masks_dir = root_ / "masks";
  cv::Mat mask(480, 640, CV_16UC1, cv::Scalar(0));
  mask(cv::Rect(100, 100, 50, 80)).setTo(3);
  fs::create_directories(options.masks_dir / "rgb");
  cv::imwrite((options.masks_dir / "rgb" / "10.000000.png").string(), mask);
  cv::imwrite((options.masks_dir / "rgb" / "10.033000.png").string(), mask);
  const TumIngestSummary summary = IngestTum(options);
  EXPECT_EQ(summary.camera_source, "published_fr2");
  EXPECT_EQ(summary.partition, "train");
  EXPECT_EQ(summary.frames_written, 3);
  EXPECT_EQ(summary.frames_without_mask, 1);
  const Split split = ReadSplit(options.out_dir);
  EXPECT_EQ(split.info.mask_kind, "instance");
  EXPECT_EQ(split.info.mask_source, "external");
  EXPECT_EQ(split.frames[0].camera.model, CameraModelId::kPinhole);
  EXPECT_FALSE(split.frames[0].mask.empty());
  EXPECT_TRUE(split.frames[2].mask.empty());
  EXPECT_EQ(split.frames[0].stats.num_people, 1);
  EXPECT_GT(split.frames[0].stats.crowd_density, 0.0);
  // Undistortion moved pixels: the gt differs from the raw PNG but keeps its values.
  const DepthMap gt = ReadDepth(split.Resolve(split.frames[0].gt), split.info.encodings.at("gt"));
  const DepthMap original = ReadTumDepth(fixture_ / "TUM_depth.png");
  EXPECT_NE(gt.data, original.data);
  EXPECT_NEAR(static_cast<double>(CountValidDepth(gt)), 248250.0, 248250.0 * 0.1);
  const auto problems =
      ValidateSplit(options.out_dir, ValidationOptions::FromRequireList("gt,sparse,pose"));
  for (const auto& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
}

TEST_F(TumIngestTest, MasksFromCocoJson) {
  TumIngestOptions options;
  options.input_dir = MakeSequence("rgbd_dataset_freiburg2_desk_with_person");
  options.out_dir = root_ / "split";
  // One polygon person on the first frame only (the file names as rgb.txt writes them).
  options.masks_dir = root_ / "masks.json";
  WriteFileAtomic(options.masks_dir, R"({
    "images": [{"id": 1, "file_name": "rgb/10.000000.png", "width": 640, "height": 480}],
    "categories": [{"id": 1, "name": "person"}],
    "annotations": [{"image_id": 1, "category_id": 1,
                     "segmentation": [[100, 100, 149, 100, 149, 179, 100, 179]]}]})");
  const TumIngestSummary summary = IngestTum(options);
  EXPECT_EQ(summary.frames_written, 3);
  EXPECT_EQ(summary.frames_without_mask, 2);
  const Split split = ReadSplit(options.out_dir);
  EXPECT_EQ(split.info.mask_source, "coco_json");
  ASSERT_FALSE(split.frames[0].mask.empty());
  EXPECT_EQ(split.frames[0].stats.num_people, 1);
  EXPECT_TRUE(split.frames[1].mask.empty());
}

TEST_F(TumIngestTest, BadInputGivesClearErrors) {
  const fs::path dir = MakeSequence("rgbd_dataset_freiburg3_walking_rpy");
  TumIngestOptions options;
  options.input_dir = dir;
  options.out_dir = root_ / "split";
  // A depth PNG of the wrong bit depth: error naming the file.
  cv::imwrite((dir / "depth" / "10.005000.png").string(),
              cv::Mat(480, 640, CV_8UC1, cv::Scalar(9)));
  try {
    IngestTum(options);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("10.005000.png"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(fs::exists(options.out_dir / "split.json"));
  // Unsorted rgb.txt: error naming the line.
  WriteFileAtomic(dir / "rgb.txt", "10.033000 rgb/10.033000.png\n10.000000 rgb/10.000000.png\n");
  try {
    IngestTum(options);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("rgb.txt:2"), std::string::npos) << error.what();
  }
  // A sequence the list does not know needs --partition.
  options.input_dir = MakeSequence("rgbd_dataset_freiburg3_long_office_household");
  EXPECT_THROW(IngestTum(options), Error);
  options.partition = "test";
  EXPECT_EQ(IngestTum(options).frames_written, 3);
  options.overwrite = true;
  options.max_pose_gap_ns = 1'000'000;  // 1 ms: only 10.000 lies on a groundtruth row
  const TumIngestSummary summary = IngestTum(options);
  EXPECT_EQ(summary.frames_written, 1);
  EXPECT_EQ(summary.skipped_no_pose, 2);
}

TEST(TumPartitionList, RepositoryListIsReadable) {
  const fs::path list = DefaultTumPartitionList();
  ASSERT_TRUE(fs::exists(list)) << list;
  EXPECT_EQ(TumPartitionFromList(list, "rgbd_dataset_freiburg3_walking_xyz"), Partition::kTest);
  EXPECT_EQ(TumPartitionFromList(list, "freiburg3_walking_static"), Partition::kTrain);
  EXPECT_THROW(TumPartitionFromList(list, "freiburg1_desk"), Error);
}

TEST(ReadTumCameraFile, ReadsCameraObjectsAndConventions) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "tum_ingest_test" / "camera";
  fs::create_directories(dir);
  WriteFileAtomic(
      dir / "a.json",
      R"({"camera": {"model": "PINHOLE", "width": 64, "height": 48, "params": [50, 50, 32, 24]}})");
  EXPECT_DOUBLE_EQ(ReadTumCameraFile(dir / "a.json").camera.PrincipalX(), 32.0);
  WriteFileAtomic(
      dir / "b.json",
      R"({"model": "PINHOLE", "width": 64, "height": 48, "params": [50, 50, 31.5, 23.5], "pixel_convention": "opencv"})");
  EXPECT_DOUBLE_EQ(ReadTumCameraFile(dir / "b.json").camera.PrincipalX(), 32.0);
  EXPECT_DOUBLE_EQ(ReadTumCameraFile(dir / "a.json").depth_factor, 5000.0);
  WriteFileAtomic(
      dir / "d.json",
      R"({"model": "OPENCV", "width": 64, "height": 48, "params": [50, 50, 32, 24, 0.1, 0, 0, 0], "depth_factor": 1000})");
  EXPECT_EQ(ReadTumCameraFile(dir / "d.json").camera.model, CameraModelId::kOpenCv);
  EXPECT_DOUBLE_EQ(ReadTumCameraFile(dir / "d.json").depth_factor, 1000.0);
  WriteFileAtomic(dir / "c.json", "{not json");
  EXPECT_THROW(ReadTumCameraFile(dir / "c.json"), Error);
}

}  // namespace
}  // namespace dnd
