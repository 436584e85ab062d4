#include "benchmark/baselines/completion.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "benchmark/baselines/run_baseline.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(Baselines, NearestNeighbourTakesTheClosestPoint) {
  DepthMap sparse(20, 5, 1, 0.0f);
  sparse.at(2, 2) = 1.0f;
  sparse.at(17, 2) = 5.0f;
  const DepthMap dense = NearestNeighbourFill(sparse);
  EXPECT_EQ(dense.at(0, 0), 1.0f);
  EXPECT_EQ(dense.at(19, 4), 5.0f);
  EXPECT_EQ(dense.at(8, 2), 1.0f);   // 6 vs 9 pixels away
  EXPECT_EQ(dense.at(11, 2), 5.0f);  // 9 vs 6 pixels away
  EXPECT_EQ(dense.at(2, 2), 1.0f);   // measured pixels keep their value
  EXPECT_EQ(CountValidDepth(NearestNeighbourFill(DepthMap(4, 4, 1, 0.0f))), 0);
}

TEST(Baselines, DelaunayIsExactOnAPlane) {
  const int w = 40, h = 30;
  DepthMap sparse(w, h, 1, 0.0f);
  auto plane = [](int x, int y) { return 1.0f + 0.1f * (x + 0.5f) + 0.05f * (y + 0.5f); };
  for (int y = 0; y < h; y += 7) {
    for (int x = (y / 7) % 2 * 3; x < w; x += 6) sparse.at(x, y) = plane(x, y);
  }
  sparse.at(w - 1, h - 1) = plane(w - 1, h - 1);
  sparse.at(w - 1, 0) = plane(w - 1, 0);
  sparse.at(0, h - 1) = plane(0, h - 1);
  const DepthMap dense = DelaunayLinearFill(sparse);
  int checked = 0;
  for (int y = 8; y < 27; ++y) {
    for (int x = 4; x < 35; ++x) {
      EXPECT_NEAR(dense.at(x, y), plane(x, y), 1e-4) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_EQ(CountValidDepth(dense), w * h);
  // Too few points for a triangle: nearest fill.
  DepthMap two(8, 8, 1, 0.0f);
  two.at(1, 1) = 2.0f;
  two.at(6, 6) = 4.0f;
  EXPECT_EQ(DelaunayLinearFill(two).at(0, 0), 2.0f);
}

TEST(Baselines, IpBasicFillsDenseAndKeepsConstantDepth) {
  const int w = 96, h = 64;
  DepthMap sparse(w, h, 1, 0.0f);
  for (int y = 3; y < h; y += 9) {
    for (int x = 2; x < w; x += 11) sparse.at(x, y) = 3.0f;
  }
  const DepthMap dense = IpBasicFill(sparse);
  EXPECT_EQ(CountValidDepth(dense), w * h);
  for (float v : dense.data) EXPECT_NEAR(v, 3.0f, 1e-3);
  // A near object wins over the far background where both dilate (IP-Basic's inversion).
  sparse.at(50, 30) = 1.0f;
  sparse.at(51, 30) = 1.0f;
  const DepthMap mixed = IpBasicFill(sparse);
  EXPECT_LT(mixed.at(50, 31), 2.0f);
  IpBasicOptions bad;
  bad.blur = "box";
  EXPECT_THROW(IpBasicFill(sparse, bad), Error);
}

TEST(Baselines, JointBilateralFollowsColourEdges) {
  const int w = 16, h = 8;
  DepthMap sparse(w, h, 1, 0.0f);
  RgbImage rgb(w, h, 3, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t c = x < 8 ? 30 : 220;
      for (int k = 0; k < 3; ++k) rgb.at(x, y, k) = c;
    }
    sparse.at(3, y) = 2.0f;
    sparse.at(12, y) = 6.0f;
  }
  JointBilateralOptions options;
  options.radius_factor = 3.0;
  const DepthMap dense = JointBilateralFill(sparse, rgb, options);
  for (int y = 0; y < h; ++y) {
    EXPECT_NEAR(dense.at(7, y), 2.0f, 0.05f);  // 4 px from both points, colour decides
    EXPECT_NEAR(dense.at(8, y), 6.0f, 0.05f);
    EXPECT_EQ(dense.at(3, y), 2.0f);
  }
  EXPECT_THROW(JointBilateralFill(sparse, RgbImage(4, 4, 3, 0)), Error);
}

TEST(Baselines, RunOnSplitWritesPredictionsThatEvalReads) {
  Progress::SetQuiet(true);
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "benchmark_run_baseline";
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 3; ++i) {
    const SyntheticEvalImage image = MakeSyntheticEvalImage(64, 48, 2, 0.0, 300 + i);
    SyntheticSplitFrame frame;
    frame.id = "frame" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.rgb = image.rgb;
    frame.sparse = SampleSparse(image.gt, 300, i);
    frames.push_back(frame);
  }
  frames[2].partition = Partition::kTrain;
  SyntheticSplitFrame no_sparse = frames[0];
  no_sparse.id = "nosparse";
  no_sparse.sparse = DepthMap();
  frames.push_back(no_sparse);
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  for (const BaselineMethod& method : BaselineMethods()) {
    BaselineRunOptions options;
    options.method = method.name;
    options.split_dir = dir / "split";
    options.out_dir = dir / method.name;
    const BaselineRunSummary summary = RunBaselineOnSplit(options);
    EXPECT_EQ(summary.frames, 3) << method.name;  // test frames only
    EXPECT_EQ(summary.written, 2) << method.name;
    EXPECT_EQ(summary.no_sparse, 1) << method.name;
    EXPECT_TRUE(fs::exists(dir / method.name / "pred.json"));
    EXPECT_TRUE(fs::exists(dir / method.name / "provenance.json"));
    EvaluateOptions eval;
    eval.allow_missing = true;
    eval.bootstrap.samples = 50;
    const EvaluationResult result = Evaluate(dir / "split", dir / method.name, eval);
    EXPECT_EQ(result.method, method.name);
    EXPECT_EQ(result.prediction_kind, "metric_depth");
    EXPECT_EQ(result.counts.evaluated, 2);
    EXPECT_EQ(result.counts.missing_predictions, 1);
    EXPECT_LT(result.regions[kRegionFB].mean.abs_rel, 0.25) << method.name;
    EXPECT_GT(result.regions[kRegionFB].mean.delta1, 0.6) << method.name;
  }
  BaselineRunOptions bad;
  bad.method = "magic";
  bad.split_dir = dir / "split";
  bad.out_dir = dir / "magic";
  EXPECT_THROW(RunBaselineOnSplit(bad), Error);
}

}  // namespace
}  // namespace dnd
