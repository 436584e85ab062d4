#include "ingest/localize/localize.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core_io/image_io.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/localize/colmap_localizer.h"
#include "ingest/localize/localized_poses.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TestDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Rigid3d CentreAt(double x) {
  Rigid3d pose;
  pose.translation = Eigen::Vector3d(-x, 0, 0);
  return pose;
}

// A split of train frames t0, t1 and test frames q0, q1 with a COLMAP model of `map_images`.
fs::path WriteSplitWithMap(const std::string& name, const std::vector<std::string>& map_images) {
  const fs::path dir = TestDir(name);
  const Camera camera = Camera::Pinhole(32, 24, 30, 30, 16, 12);
  std::vector<FrameRecord> frames;
  ColmapModel model;
  model.cameras[1] = camera;
  int index = 0;
  for (const std::string id : {"t0", "t1", "q0", "q1"}) {
    FrameRecord frame;
    frame.id = id;
    frame.sequence = "s";
    frame.index = index++;
    frame.partition = id[0] == 'q' ? Partition::kTest : Partition::kTrain;
    frame.camera = camera;
    frame.cam_from_world = CentreAt(0.1 * index);
    frame.rgb = "rgb/" + frame.id + ".png";
    WriteRgb(dir / frame.rgb, RgbImage(32, 24, 3, 90));
    frames.push_back(frame);
  }
  for (size_t i = 0; i < map_images.size(); ++i) {
    ColmapImage image;
    image.image_id = static_cast<int64_t>(i + 1);
    image.camera_id = 1;
    image.name = map_images[i] + ".png";
    model.images[image.image_id] = image;
  }
  WriteColmapModelText(model, dir / "colmap" / "sparse");
  SplitInfo info;
  info.dataset = "test";
  info.model = ModelReference{"colmap/sparse", "", "sfm"};
  WriteSplit(dir, info, frames);
  return dir;
}

TEST(Localize, RefusesAMapThatContainsAQuery) {
  Progress::SetQuiet(true);
  const fs::path split = WriteSplitWithMap("localize_refuse_test", {"t0", "t1", "q1"});
  LocalizeOptions options;
  options.split = split;
  options.out = split / "loc";
  try {
    Localize(options);
    FAIL() << "a map holding a query was accepted";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("q1.png"), std::string::npos) << message;
    EXPECT_NE(message.find("--map-images train"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(split / "loc" / "poses.jsonl"));
  // A map of the train frames only gets past the check (and then needs its database).
  const fs::path clean = WriteSplitWithMap("localize_clean_map_test", {"t0", "t1"});
  options.split = clean;
  options.out = clean / "loc";
  try {
    Localize(options);
    FAIL() << "a map without a database was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("database.db"), std::string::npos) << error.what();
  }
}

TEST(Localize, ScoresAgainstTheKnownPosesInBothBinSets) {
  const fs::path split_dir = WriteSplitWithMap("localize_score_test", {"t0", "t1"});
  const Split split = ReadSplit(split_dir);
  std::vector<LocalizedPose> poses(2);
  poses[0].id = "q0";  // known centre 0.3: 0.2 m off, 1.5 degrees turned
  poses[0].cam_from_world = CentreAt(0.5);
  poses[0].cam_from_world->rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitY()));
  poses[0].cam_from_world->translation =
      -(poses[0].cam_from_world->rotation * Eigen::Vector3d(0.5, 0, 0));
  poses[1].id = "q1";  // failed
  const LocalizationScore score = ScoreLocalization(split, poses);
  EXPECT_EQ(score.queries, 2);
  EXPECT_EQ(score.localized, 1);
  EXPECT_EQ(score.failed, 1);
  EXPECT_NEAR(score.median_position_error_m, 0.2, 1e-9);
  EXPECT_NEAR(score.median_rotation_error_deg, 1.5, 1e-9);
  ASSERT_EQ(score.recall_kapture.size(), 3u);
  ASSERT_EQ(score.recall_naver.size(), 3u);
  EXPECT_DOUBLE_EQ(score.recall_kapture[0].recall, 0.5);  // (0.25 m, 2 deg)
  EXPECT_DOUBLE_EQ(score.recall_naver[0].recall, 0.0);    // (0.1 m, 1 deg)
  EXPECT_DOUBLE_EQ(score.recall_naver[1].recall, 0.5);    // (0.25 m, 2 deg)
  EXPECT_DOUBLE_EQ(score.recall_naver[0].max_position_m, 0.1);
  EXPECT_DOUBLE_EQ(score.recall_kapture[2].max_rotation_deg, 10.0);
}

TEST(Localize, PosesFileRoundTripsAndRejectsBadLines) {
  const fs::path dir = TestDir("localize_poses_test");
  std::vector<LocalizedPose> poses(2);
  poses[0].id = "a";
  poses[0].cam_from_world = CentreAt(1.25);
  poses[0].inliers = 42;
  poses[0].retrieved = {"m1", "m2"};
  poses[1].id = "b";
  WriteLocalizedPoses(dir / "poses.jsonl", poses);
  const std::vector<LocalizedPose> read = ReadLocalizedPoses(dir / "poses.jsonl");
  ASSERT_EQ(read.size(), 2u);
  EXPECT_TRUE(read[0].ok());
  EXPECT_FALSE(read[1].ok());
  EXPECT_EQ(read[0].inliers, 42);
  EXPECT_EQ(read[0].retrieved, poses[0].retrieved);
  EXPECT_NEAR(read[0].cam_from_world->translation.x(), -1.25, 1e-12);
  WriteFileAtomic(dir / "bad.jsonl", "{\"id\": \"a\", \"status\": \"maybe\"}\n");
  try {
    ReadLocalizedPoses(dir / "bad.jsonl");
    FAIL() << "an unknown status was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("bad.jsonl:1"), std::string::npos) << error.what();
  }
}

TEST(Localize, ParsesTheRetrieverLog) {
  const fs::path dir = TestDir("localize_retrieval_test");
  WriteFileAtomic(dir / "log.txt",
                  "$ colmap vocab_tree_retriever ...\n"
                  "Querying for image q0.png [1/2] in 0.010s\n"
                  "  image_id=3, image_name=t1.png, score=0.5\n"
                  "  image_id=1, image_name=t0.png, score=0.25\n"
                  "Querying for image q1.png [2/2] in 0.009s\n");
  const RetrievalLists lists = ParseRetrievalLog(dir / "log.txt");
  ASSERT_EQ(lists.size(), 2u);
  EXPECT_EQ(lists.at("q0.png"), (std::vector<std::string>{"t1.png", "t0.png"}));
  EXPECT_TRUE(lists.at("q1.png").empty());
  WriteFileAtomic(dir / "bad.txt", "  image_id=3, image_name=t1.png, score=0.5\n");
  EXPECT_THROW(ParseRetrievalLog(dir / "bad.txt"), Error);
}

}  // namespace
}  // namespace dnd
