#include "ingest/sparsify/sparse_variant.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "util/error.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

class SparseVariantTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::SetQuiet(true);
    dir_ = fs::path(DND_BINARY_DIR) / "test_tmp" / "sparse_variant_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::vector<FrameRecord> frames;
    for (int f = 0; f < 3; ++f) {
      FrameRecord frame;
      frame.id = "f" + std::to_string(f);
      frame.sequence = "s";
      frame.index = f;
      frame.partition = f == 2 ? Partition::kTest : Partition::kTrain;
      frame.camera = Camera::Pinhole(16, 12, 10, 10, 8, 6);
      frame.rgb = "rgb/" + frame.id + ".png";
      WriteRgb(dir_ / frame.rgb, RgbImage(16, 12, 3, 100));
      DepthMap gt(16, 12, 1, 0.0f);
      for (size_t i = 0; i < gt.data.size(); i += 2) gt.data[i] = 1.0f + 0.01f * i + f;
      frame.gt = "gt/" + frame.id + ".tiff";
      WriteDepth(dir_ / frame.gt, gt, DepthEncoding());
      if (f != 1) {  // frame 1 has no sparse file
        DepthMap sparse(16, 12, 1, 0.0f);
        sparse.at(3, 3) = 2.0f;
        sparse.at(4, 5) = 3.0f;
        frame.sparse = "sparse/" + frame.id + ".tiff";
        WriteDepth(dir_ / frame.sparse, sparse, DepthEncoding());
      }
      frames.push_back(frame);
    }
    SplitInfo info;
    info.dataset = "test";
    info.sparse_source = "kinect_sift";
    info.encodings["gt"] = DepthEncoding();
    info.encodings["sparse"] = DepthEncoding();
    WriteSplit(dir_, info, frames);
  }
  fs::path dir_;
};

TEST_F(SparseVariantTest, WritesANamedVariantFromGt) {
  UniformVariantOptions options;
  options.from = "gt";
  options.num_points = 20;
  options.seed = 3;
  options.variant = "uniform_20_s3";
  const UniformVariantSummary summary = AddUniformSparseVariant(dir_, options);
  EXPECT_EQ(summary.frames_written, 3);
  EXPECT_EQ(summary.points_written, 60);
  EXPECT_EQ(summary.frames_without_source, 0);
  const Split split = ReadSplit(dir_);
  ASSERT_EQ(split.info.sparse_variants.count("uniform_20_s3"), 1u);
  const SparseVariant& variant = split.info.sparse_variants.at("uniform_20_s3");
  EXPECT_EQ(variant.path_pattern, "sparse/uniform_20_s3/{id}.tiff");
  EXPECT_EQ(variant.source, "uniform");
  EXPECT_EQ(variant.num_points, 20);
  EXPECT_EQ(variant.seed, 3);
  EXPECT_EQ(variant.derived_from, "gt");
  EXPECT_EQ(variant.scale, "metric");
  for (const FrameRecord& frame : split.frames) {
    ASSERT_EQ(frame.sparse_variants.count("uniform_20_s3"), 1u) << frame.id;
    const DepthMap out =
        ReadDepth(split.Resolve(frame.sparse_variants.at("uniform_20_s3")), DepthEncoding());
    const DepthMap gt = ReadDepth(split.Resolve(frame.gt), DepthEncoding());
    EXPECT_EQ(CountValidDepth(out), 20);
    for (size_t i = 0; i < out.data.size(); ++i) {
      if (out.data[i] > 0) {
        ASSERT_EQ(out.data[i], gt.data[i]);
      }
    }
  }
  EXPECT_TRUE(fs::exists(dir_ / "sparse/uniform_20_s3/provenance.json"));
  EXPECT_TRUE(ValidateSplit(dir_, ValidationOptions()).empty());
  // Same seed again (with --overwrite) gives the same files.
  const DepthMap first = ReadDepth(dir_ / "sparse/uniform_20_s3/f0.tiff", DepthEncoding());
  EXPECT_THROW(AddUniformSparseVariant(dir_, options), Error) << "exists already";
  options.overwrite = true;
  AddUniformSparseVariant(dir_, options);
  EXPECT_EQ(ReadDepth(dir_ / "sparse/uniform_20_s3/f0.tiff", DepthEncoding()).data, first.data);
}

TEST_F(SparseVariantTest, FromSparseSkipsFramesWithoutItAndCountsShortFrames) {
  UniformVariantOptions options;
  options.from = "sparse";
  options.num_points = 5;
  options.variant = "u5";
  const UniformVariantSummary summary = AddUniformSparseVariant(dir_, options);
  EXPECT_EQ(summary.frames_written, 2);
  EXPECT_EQ(summary.frames_without_source, 1);
  EXPECT_EQ(summary.frames_with_fewer_points, 2);
  EXPECT_EQ(summary.points_written, 4);
  const Split split = ReadSplit(dir_);
  EXPECT_EQ(split.frames[1].sparse_variants.count("u5"), 0u);
  EXPECT_EQ(split.info.sparse_variants.at("u5").derived_from, "sparse");
  // A variant of a variant.
  options.from = "u5";
  options.variant = "u1";
  options.num_points = 1;
  EXPECT_EQ(AddUniformSparseVariant(dir_, options).points_written, 2);
  EXPECT_TRUE(ValidateSplit(dir_, ValidationOptions()).empty());
}

TEST_F(SparseVariantTest, RejectsBadOptions) {
  UniformVariantOptions options;
  options.variant = "../evil";
  EXPECT_THROW(AddUniformSparseVariant(dir_, options), Error);
  options.variant = "gt";
  EXPECT_THROW(AddUniformSparseVariant(dir_, options), Error);
  options.variant = "ok";
  options.num_points = 0;
  EXPECT_THROW(AddUniformSparseVariant(dir_, options), Error);
  options.num_points = 5;
  options.from = "no_such_variant";
  EXPECT_THROW(AddUniformSparseVariant(dir_, options), Error);
  EXPECT_THROW(AddUniformSparseVariant(dir_ / "missing", UniformVariantOptions()), Error);
}

}  // namespace
}  // namespace dnd
