// Tests of the pack format: the manifest's JSON, the shard writer and the reader together.
#include "pack/pack_format.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "pack/pack_shard_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(PackFormat, ManifestRoundTrips) {
  PackManifest m;
  m.width = 64;
  m.height = 32;
  m.split_sha256 = "abc";
  m.world_up = std::array<double, 3>{0, -1, 0};
  m.frame_ids = {"a", "b\"c"};
  m.centre_count = 2;
  const PackManifest back = PackManifestFromJson(PackManifestToJson(m), "test");
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.frame_ids, m.frame_ids);
  ASSERT_TRUE(back.world_up.has_value());
  EXPECT_EQ((*back.world_up)[1], -1.0);
  EXPECT_THROW(PackManifestFromJson("{\"format\": \"dnd_pack\"", "broken"), Error);
  EXPECT_FALSE(back.depth_valid_range_m.has_value());  // older packs have no depth fields
  // Numpy's linear percentiles: rank p / 100 * (n - 1) between order statistics.
  m.sparse_depth_m = ComputeSparseDepthStats({5, 1, 4, 2, 3});
  m.depth_valid_range_m = std::array<double, 2>{0.5, 60};
  const PackManifest with = PackManifestFromJson(PackManifestToJson(m), "test");
  ASSERT_TRUE(with.sparse_depth_m.has_value());
  EXPECT_EQ(with.sparse_depth_m->count, 5);
  EXPECT_DOUBLE_EQ(with.sparse_depth_m->p0, 1.0);
  EXPECT_DOUBLE_EQ(with.sparse_depth_m->p5, 1.2);
  EXPECT_DOUBLE_EQ(with.sparse_depth_m->p50, 3.0);
  EXPECT_DOUBLE_EQ(with.sparse_depth_m->p99, 4.96);
  EXPECT_DOUBLE_EQ(with.sparse_depth_m->p100, 5.0);
  EXPECT_EQ((*with.depth_valid_range_m)[1], 60.0);
}

TEST(PackFormat, ManifestRefusesGroundTruthAndBadFields) {
  PackManifest m;
  m.width = 8;
  m.height = 4;
  m.frame_ids = {"a"};
  std::string text = PackManifestToJson(m);
  EXPECT_NO_THROW(PackManifestFromJson(text, "ok"));
  std::string with_gt = text;
  with_gt.insert(1, "\"gt_depth\":1,");
  EXPECT_THROW(PackManifestFromJson(with_gt, "gt"), Error);
  std::string bad_width = text;
  bad_width.replace(bad_width.find("\"width\":8"), 9, "\"width\":\"8\"");
  try {
    PackManifestFromJson(bad_width, "m.json");
    FAIL() << "a string width was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("m.json: field 'width' must be an integer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(PackNameMentionsGt("GT_00000.npy"));
  EXPECT_FALSE(PackNameMentionsGt("rgb_00000.npy"));
}

// Three 4 x 2 frames in shards of two, written by PackShardWriter and read back by ReadPack.
TEST(PackFormat, ShardWriterRoundTripsThroughReadPack) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "pack_format_test" / "pack";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int w = 4, h = 2, n = 3;
  PackManifest m;
  m.width = w;
  m.height = h;
  m.frames_per_shard = 2;
  m.centre_count = 2;
  m.frame_ids = {"a", "b", "c"};
  PackShardWriter writer(dir, w, h, n, m.frames_per_shard);
  for (int i = 0; i < n; ++i) {
    PackFrameInfo info;
    info.is_centre = i < 2;
    info.intrinsics = {1.0 + i, 2, 3, 4};
    info.source_size = {40, 20};
    info.neighbors = {i == 1 ? 0 : -1, i == 0 ? 1 : -1};
    info.cam_up = {0, -1, 0};
    writer.SetFrameInfo(i, info);
  }
  for (int i = 0; i < n; ++i) {
    std::vector<uint8_t> rgb(w * h * 3, static_cast<uint8_t>(10 * i));
    std::vector<uint8_t> mask(w * h, 0);
    mask[1] = static_cast<uint8_t>(i + 1);
    std::vector<float> points = {static_cast<float>(i), 1.0f, 2.5f + i};
    std::vector<float> flow(2 * h * w * 2, 0.5f * i);
    PackFrameArrays arrays;
    arrays.rgb = rgb.data();
    arrays.mask = i == 2 ? nullptr : mask.data();
    arrays.sparse_points = &points;
    arrays.flow = i == 2 ? nullptr : flow.data();
    writer.AddFrame(arrays);
  }
  const SparseDepthStats stats = writer.Finish();
  EXPECT_EQ(stats.count, 3);
  EXPECT_DOUBLE_EQ(stats.p50, 3.5);
  m.sparse_depth_m = stats;
  WriteFileAtomic(dir / kPackManifestFileName, PackManifestToJson(m));
  EXPECT_TRUE(fs::exists(dir / PackShardFileName("rgb", 1)));
  const PackData pack = ReadPack(dir);
  ASSERT_EQ(pack.NumFrames(), 3);
  EXPECT_EQ(pack.CentreIndices(), (std::vector<int64_t>{0, 1}));
  EXPECT_EQ(pack.intrinsics.As<double>()[4], 2.0);
  EXPECT_EQ(pack.neighbors.As<int32_t>()[2], 0);
  EXPECT_EQ(pack.rgb.As<uint8_t>()[2 * w * h * 3], 20);
  EXPECT_EQ(pack.mask.As<uint8_t>()[w * h + 1], 2);
  EXPECT_EQ(pack.mask.As<uint8_t>()[2 * w * h + 1], 0);  // no mask: all 0
  EXPECT_FLOAT_EQ(pack.sparse.As<float>()[(2 * h + 1) * w + 2], 4.5f);
  EXPECT_FLOAT_EQ(HalfToFloat(pack.flow.As<uint16_t>()[1 * 2 * h * w * 2]), 0.5f);
  EXPECT_FLOAT_EQ(HalfToFloat(pack.flow.As<uint16_t>()[2 * 2 * h * w * 2]), 0.0f);
}

TEST(PackFormat, ShardWriterRefusesBadPointsAndMissingFrames) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "pack_format_test" / "bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  PackShardWriter writer(dir, 4, 2, 2, 4);
  std::vector<uint8_t> rgb(4 * 2 * 3, 0);
  std::vector<float> outside = {4.0f, 0.0f, 1.0f};
  PackFrameArrays arrays;
  arrays.rgb = rgb.data();
  arrays.sparse_points = &outside;
  EXPECT_THROW(writer.AddFrame(arrays), Error);
  std::vector<float> fine = {3.0f, 1.0f, 1.0f};
  arrays.sparse_points = &fine;
  writer.AddFrame(arrays);
  EXPECT_THROW(writer.Finish(), Error);  // 1 of 2 frames
}

}  // namespace
}  // namespace dnd
