#include "core/split.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

FrameRecord MakeFrame(const std::string& id, int64_t index) {
  FrameRecord frame;
  frame.id = id;
  frame.sensor_id = "cam0";
  frame.sequence = "cam0";
  frame.index = index;
  frame.timestamp_ns = 1555399760151000000LL + index * 100000000LL;
  frame.partition = Partition::kTest;
  frame.camera = Camera::Pinhole(64, 48, 50, 51, 32, 24.5);
  frame.cam_from_world = Rigid3d::FromWxyz(0.9, 0.1, -0.2, 0.3, 1, 2, 3);
  frame.rgb = "rgb/" + id + ".png";
  frame.sparse = "sparse/" + id + ".tiff";
  frame.gt = "gt/" + id + ".tiff";
  frame.gt_reason = "gt_reason/" + id + ".png";
  frame.mask = "mask/" + id + ".png";
  frame.sparse_variants["uniform_50_s0"] = "sparse/uniform_50_s0/" + id + ".tiff";
  frame.stats.crowd_density = 0.125;
  frame.stats.num_people = 3;
  frame.stats.num_sparse = 120;
  frame.stats.num_gt = 2000;
  return frame;
}

SplitInfo MakeInfo() {
  SplitInfo info;
  info.dataset = "synthetic_metro";
  info.gt_valid_range_m = {0.5, 50};
  info.world_up = Eigen::Vector3d(0, 0, 1);
  info.sparse_source = "sfm";
  info.pose_source = "known";
  info.mask_kind = "instance";
  info.mask_source = "oracle";
  info.max_neighbor_dt_ns = 150000000;
  info.encodings["gt"] = DepthEncoding{"tiff", 0};
  info.encodings["sparse"] = DepthEncoding{"png16", 5000};
  SparseVariant variant;
  variant.path_pattern = "sparse/uniform_50_s0/{id}.tiff";
  variant.source = "uniform";
  variant.num_points = 50;
  variant.seed = 0;
  variant.derived_from = "sparse";
  info.sparse_variants["uniform_50_s0"] = variant;
  info.model = ModelReference{"model/sparse", "abc", "sfm"};
  info.provenance = {{"command_line", "dnd ingest kapture"}};
  info.extra["future_field"] = 42;
  return info;
}

TEST(Split, WriteReadRoundTripKeepsEveryField) {
  const fs::path dir = fs::temp_directory_path() / "dnd_split_test";
  fs::remove_all(dir);
  std::vector<FrameRecord> frames = {MakeFrame("cam0_000000", 0), MakeFrame("cam0_000001", 1)};
  frames[1].partition = Partition::kContext;
  frames[1].context_of = Partition::kTest;
  frames[1].timestamp_ns.reset();
  frames[1].cam_from_world.reset();
  frames[1].neighbors = {"cam0_000000"};
  frames[1].extra["localization"] = {{"inliers", 12}};
  WriteSplit(dir, MakeInfo(), frames);
  const Split split = ReadSplit(dir);
  EXPECT_EQ(split.info.frame_count, 2);
  EXPECT_EQ(SplitInfoToJson(split.info).dump(), [&] {
    SplitInfo expected = MakeInfo();
    expected.frame_count = 2;
    return SplitInfoToJson(expected).dump();
  }());
  ASSERT_EQ(split.frames.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(FrameRecordToJson(split.frames[i]).dump(), FrameRecordToJson(frames[i]).dump());
  }
  EXPECT_EQ(split.frames[0].timestamp_ns, 1555399760151000000LL);
  EXPECT_FALSE(split.frames[1].timestamp_ns.has_value());
  EXPECT_EQ(split.frames[1].extra["localization"]["inliers"], 12);
  EXPECT_EQ(split.frames[0].gt_reason, "gt_reason/cam0_000000.png");
  EXPECT_FALSE(split.frames[0].extra.contains("gt_reason"));
  EXPECT_EQ(split.info.extra["future_field"], 42);
  EXPECT_EQ(SplitHash(dir).size(), 64u);
  fs::remove_all(dir);
}

TEST(Split, ErrorsNameFileAndLine) {
  const fs::path dir = fs::temp_directory_path() / "dnd_split_error_test";
  fs::remove_all(dir);
  WriteSplit(dir, MakeInfo(), {MakeFrame("a", 0)});
  std::string lines = ReadFileToString(dir / "frames.jsonl");
  WriteFileAtomic(dir / "frames.jsonl", lines + "{\"id\": \"b\"}\n");
  try {
    ReadSplit(dir);
    FAIL() << "accepted a frame without fields";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("frames.jsonl:2"), std::string::npos) << error.what();
  }
  nlohmann::json info = SplitInfoToJson(MakeInfo());
  info["schema_version"] = 99;
  WriteFileAtomic(dir / "split.json", info.dump());
  try {
    ReadSplit(dir);
    FAIL() << "accepted schema 99";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("unknown schema version 99"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(Split, NeighboursBySequenceIndexAndTime) {
  Split split;
  split.info.max_neighbor_dt_ns = 150000000;
  for (int64_t index : {0, 1, 2, 5})
    split.frames.push_back(MakeFrame("f" + std::to_string(index), index));
  split.frames.push_back(MakeFrame("other", 3));
  split.frames.back().sequence = "cam1";
  const auto middle = split.Neighbors(1);
  EXPECT_EQ(middle[0], 0);
  EXPECT_EQ(middle[1], 2);
  // Frame 2's next in sequence is index 5, 0.3 s later: beyond max_neighbor_dt_ns.
  EXPECT_EQ(split.Neighbors(2)[1], -1);
  EXPECT_EQ(split.Neighbors(0)[0], -1);
  EXPECT_EQ(split.Neighbors(4)[0], -1);
  EXPECT_EQ(ExpandIdPattern("sparse/v/{id}.tiff", "x"), "sparse/v/x.tiff");
}

}  // namespace
}  // namespace dnd
