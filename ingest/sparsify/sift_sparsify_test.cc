#include "ingest/sparsify/sift_sparsify.h"

#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "core_io/image_io.h"
#include "ingest/sparsify/uniform_subsample.h"
#include "ingest/tum/tum_reader.h"
#include "util/error.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(SampleDepthAtKeypoints, WritesTheValidPixelAtItsOwnLocation) {
  DepthMap depth(10, 10, 1, 0.0f);
  depth.at(6, 5) = 2.0f;  // one pixel right of the keypoint's pixel (5, 5)
  depth.at(5, 8) = 3.0f;  // three pixels below: farther
  SiftSparsifyOptions options;
  options.search_radius_px = 2.0;
  SiftSparsifyStats stats;
  const DepthMap out = SampleDepthAtKeypoints({{5.5, 5.5, 1.0}}, depth, nullptr, options, &stats);
  EXPECT_EQ(out.at(5, 5), 0.0f) << "a neighbour's depth must never be copied onto the keypoint";
  EXPECT_EQ(out.at(6, 5), 2.0f);
  EXPECT_EQ(out.at(5, 8), 0.0f);
  EXPECT_EQ(stats.num_written, 1);
  EXPECT_EQ(CountValidDepth(out), 1);
}

TEST(SampleDepthAtKeypoints, CountsKeypointsWithoutDepthAndDuplicates) {
  DepthMap depth(20, 20, 1, 0.0f);
  depth.at(10, 10) = 1.5f;
  SiftSparsifyOptions options;
  options.search_radius_px = 1.5;
  SiftSparsifyStats stats;
  const DepthMap out = SampleDepthAtKeypoints(
      {{10.5, 10.5, 3.0}, {11.5, 10.5, 2.0}, {2.5, 2.5, 1.0}}, depth, nullptr, options, &stats);
  EXPECT_EQ(stats.num_keypoints, 3);
  EXPECT_EQ(stats.num_written, 1);
  EXPECT_EQ(stats.num_duplicate, 1);
  EXPECT_EQ(stats.num_no_depth, 1);
  EXPECT_EQ(out.at(10, 10), 1.5f);
}

TEST(SampleDepthAtKeypoints, DropsSamplesOnPeopleWhenAsked) {
  DepthMap depth(8, 8, 1, 1.0f);
  InstanceMask mask(8, 8, 1, 0);
  mask.at(3, 3) = 1;
  SiftSparsifyOptions options;
  options.drop_on_person = true;
  SiftSparsifyStats stats;
  const DepthMap out =
      SampleDepthAtKeypoints({{3.5, 3.5, 1.0}, {6.5, 6.5, 1.0}}, depth, &mask, options, &stats);
  EXPECT_EQ(stats.num_on_person, 1);
  EXPECT_EQ(out.at(3, 3), 0.0f);
  EXPECT_EQ(out.at(6, 6), 1.0f);
}

TEST(SiftSparsifyOptions, RejectsBadValues) {
  SiftSparsifyOptions options;
  options.search_radius_px = -1;
  EXPECT_THROW(options.Check(), Error);
  options = SiftSparsifyOptions();
  options.max_keypoints = -5;
  EXPECT_THROW(options.Check(), Error);
}

class RealTumFrame : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path dir = fs::path(DND_SHARED_DATA_DIR) / "tum";
    if (!fs::exists(dir / "TUM_color.png")) GTEST_SKIP() << "real TUM fixture absent: " << dir;
    rgb_ = ReadRgb(dir / "TUM_color.png");
    depth_ = ReadTumDepth(dir / "TUM_depth.png");
  }
  RgbImage rgb_;
  DepthMap depth_;
};

TEST_F(RealTumFrame, AtMost200SamplesThatEqualTheDepthAtTheirPixels) {
  SiftSparsifyOptions options;
  SiftSparsifyStats stats;
  const DepthMap sparse = SparsifyAtSiftKeypoints(rgb_, depth_, nullptr, options, &stats);
  const int64_t n = CountValidDepth(sparse);
  EXPECT_LE(n, 200);
  EXPECT_GT(n, 120) << "a textured indoor frame should keep most of its 200 keypoints";
  EXPECT_GT(stats.num_detected, 200);
  EXPECT_EQ(stats.num_keypoints, 200);
  EXPECT_EQ(stats.num_written, n);
  EXPECT_EQ(stats.num_written + stats.num_no_depth + stats.num_duplicate, 200);
  for (size_t i = 0; i < sparse.data.size(); ++i) {
    if (sparse.data[i] > 0) {
      ASSERT_EQ(sparse.data[i], depth_.data[i]) << "pixel " << i;
    }
  }
}

TEST_F(RealTumFrame, IsDeterministic) {
  SiftSparsifyOptions options;
  const DepthMap a = SparsifyAtSiftKeypoints(rgb_, depth_, nullptr, options);
  const DepthMap b = SparsifyAtSiftKeypoints(rgb_, depth_, nullptr, options);
  EXPECT_EQ(a.data, b.data);
  const std::vector<KeypointPosition> k1 = DetectSiftKeypoints(rgb_, options);
  const std::vector<KeypointPosition> k2 = DetectSiftKeypoints(rgb_, options);
  ASSERT_EQ(k1.size(), 200u);
  ASSERT_EQ(k2.size(), 200u);
  std::set<std::pair<int, int>> pixels;
  for (size_t i = 0; i < k1.size(); ++i) {
    EXPECT_EQ(k1[i].x, k2[i].x);
    EXPECT_EQ(k1[i].y, k2[i].y);
    if (i > 0) {
      EXPECT_GE(k1[i - 1].response, k1[i].response);
    }
    pixels.insert({static_cast<int>(k1[i].x), static_cast<int>(k1[i].y)});
  }
  EXPECT_EQ(pixels.size(), 200u) << "one keypoint per pixel";
}

TEST_F(RealTumFrame, LimitIsConfigurable) {
  SiftSparsifyOptions options;
  options.max_keypoints = 50;
  const DepthMap sparse = SparsifyAtSiftKeypoints(rgb_, depth_, nullptr, options);
  EXPECT_LE(CountValidDepth(sparse), 50);
  EXPECT_GT(CountValidDepth(sparse), 20);
}

TEST(SparsifyAtSiftKeypoints, RejectsSizeMismatch) {
  RgbImage rgb(32, 32, 3, 0);
  DepthMap depth(16, 16, 1, 1.0f);
  EXPECT_THROW(SparsifyAtSiftKeypoints(rgb, depth, nullptr, SiftSparsifyOptions()), Error);
}

TEST(SubsampleUniform, KeepsExactlyNValidPixelsWithTheirValues) {
  DepthMap source(50, 40, 1, 0.0f);
  for (size_t i = 0; i < source.data.size(); i += 3) source.data[i] = 1.0f + i * 0.001f;
  int64_t available = 0;
  const DepthMap out = SubsampleUniform(source, 100, 7, "frame_a", &available);
  EXPECT_EQ(available, 667);
  EXPECT_EQ(CountValidDepth(out), 100);
  for (size_t i = 0; i < out.data.size(); ++i) {
    if (out.data[i] > 0) {
      ASSERT_EQ(out.data[i], source.data[i]);
    }
  }
  EXPECT_EQ(SubsampleUniform(source, 100, 7, "frame_a").data, out.data) << "same seed, same key";
  EXPECT_NE(SubsampleUniform(source, 100, 8, "frame_a").data, out.data) << "other seed";
  EXPECT_NE(SubsampleUniform(source, 100, 7, "frame_b").data, out.data) << "other frame";
}

TEST(SubsampleUniform, KeepsAllWhenFewerAndIsRoughlyUniform) {
  DepthMap source(10, 10, 1, 0.0f);
  source.at(1, 1) = 1.0f;
  source.at(2, 2) = 2.0f;
  EXPECT_EQ(SubsampleUniform(source, 5, 0, "x").data, source.data);
  // Each of 100 valid pixels is picked with probability 10/100: over 400 keys the counts of
  // the first and second halves of the image must be close.
  DepthMap full(10, 10, 1, 1.0f);
  int64_t top = 0, bottom = 0;
  for (int k = 0; k < 400; ++k) {
    const DepthMap out = SubsampleUniform(full, 10, 3, "key" + std::to_string(k));
    for (size_t i = 0; i < out.data.size(); ++i) (i < 50 ? top : bottom) += out.data[i] > 0;
  }
  EXPECT_EQ(top + bottom, 4000);
  EXPECT_NEAR(static_cast<double>(top) / 4000.0, 0.5, 0.04);
}

TEST(Fnv1a64, MatchesReferenceValues) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cull);
}

}  // namespace
}  // namespace dnd
