#include "metrics/evaluate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "core_io/depth_io.h"
#include "metrics/compare.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / ("metrics_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A frame whose ground truth is `value` everywhere, with a person block of `person_pixels`.
SyntheticSplitFrame ConstantFrame(const std::string& id, float value, int person_pixels,
                                  Partition partition = Partition::kTest) {
  SyntheticSplitFrame frame;
  frame.id = id;
  frame.partition = partition;
  frame.gt = DepthMap(10, 8, 1, value);
  frame.mask = InstanceMask(10, 8, 1, 0);
  for (int i = 0; i < person_pixels; ++i) frame.mask.data[i] = 1;
  return frame;
}

void WritePrediction(const fs::path& dir, const std::string& id, const DepthMap& depth) {
  WriteDepth(dir / (id + ".tiff"), depth, DefaultDepthEncoding());
}

EvaluateOptions QuietOptions() {
  Progress::SetQuiet(true);
  EvaluateOptions options;
  options.threads = 2;
  options.bootstrap.samples = 200;
  return options;
}

// Ids in split order are b, a, c while files sort as a, b, c: every image must get its own
// prediction (known evaluator mistake: pairing by sorted file order).
TEST(Evaluate, MatchesPredictionsByIdNotByOrder) {
  const fs::path dir = TempDir("by_id");
  WriteSyntheticSplit(
      dir / "split",
      {ConstantFrame("b", 2.0f, 30), ConstantFrame("a", 4.0f, 30), ConstantFrame("c", 8.0f, 30)},
      {0.1, 100.0});
  CreateDirectories(dir / "pred");
  WritePrediction(dir / "pred", "a", DepthMap(10, 8, 1, 4.0f));
  WritePrediction(dir / "pred", "b", DepthMap(10, 8, 1, 2.0f));
  WritePrediction(dir / "pred", "c", DepthMap(10, 8, 1, 8.0f));
  PredictionInfo info;
  WritePredictionInfo(dir / "pred", info);
  const EvaluationResult result = Evaluate(dir / "split", dir / "pred", QuietOptions());
  ASSERT_EQ(result.images.size(), 3u);
  EXPECT_EQ(result.images[0].frame_id, "b");  // split order kept
  for (const ImageResult& image : result.images) {
    EXPECT_NEAR(image.metrics[kRegionFB].abs_rel, 0.0, 1e-7) << image.frame_id;
  }
  EXPECT_NEAR(result.regions[kRegionFB].mean.rmse_m, 0.0, 1e-7);

  // The same predictions as a stack in another order, with its frame_ids.
  const std::vector<DepthMap> stack = {DepthMap(10, 8, 1, 8.0f), DepthMap(10, 8, 1, 2.0f),
                                       DepthMap(10, 8, 1, 4.0f)};
  WriteDepthStack(dir / "stack.npy", stack);
  info.frame_ids = {"c", "b", "a"};
  info.split_hash = SplitHash(dir / "split");
  WriteFileAtomic(dir / "stack.json", PredictionInfoToJson(info).dump());
  const EvaluationResult from_stack = Evaluate(dir / "split", dir / "stack.npy", QuietOptions());
  EXPECT_NEAR(from_stack.regions[kRegionFB].mean.abs_rel, 0.0, 1e-7);
  EXPECT_EQ(from_stack.method, "stack");

  // A folder whose pred.json names the stack in `file` (what `dnd predict --out` writes)
  // evaluates as that stack; loose files in it are ignored.
  CreateDirectories(dir / "predicted");
  WriteDepthStack(dir / "predicted" / "depth.npy", stack);
  WritePrediction(dir / "predicted", "a", DepthMap(10, 8, 1, 1.0f));
  info.file = "depth.npy";
  WritePredictionInfo(dir / "predicted", info);
  const EvaluationResult from_folder = Evaluate(dir / "split", dir / "predicted", QuietOptions());
  ASSERT_EQ(from_folder.images.size(), 3u);
  EXPECT_NEAR(from_folder.regions[kRegionFB].mean.abs_rel, 0.0, 1e-7);
  EXPECT_EQ(from_folder.method, "predicted");
  // The stack itself, with that pred.json beside it, evaluates too.
  EXPECT_NEAR(Evaluate(dir / "split", dir / "predicted" / "depth.npy", QuietOptions())
                  .regions[kRegionFB]
                  .mean.abs_rel,
              0.0, 1e-7);
  // A `file` that is missing, not a stack, or not the stack being opened is refused by name.
  const auto error_of = [&](const fs::path& pred) -> std::string {
    try {
      Evaluate(dir / "split", pred, QuietOptions());
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  info.file = "missing.npy";
  WritePredictionInfo(dir / "predicted", info);
  EXPECT_NE(error_of(dir / "predicted").find("missing.npy"), std::string::npos);
  info.file = "a.tiff";
  WritePredictionInfo(dir / "predicted", info);
  EXPECT_NE(error_of(dir / "predicted").find(".npy stack"), std::string::npos);
  info.file = "other.npy";
  WritePredictionInfo(dir / "predicted", info);
  EXPECT_NE(error_of(dir / "predicted" / "depth.npy").find("'other.npy', not depth.npy"),
            std::string::npos);
  info.file.clear();

  // A stack whose frame_ids disagree with its length is refused.
  info.frame_ids = {"c", "b"};
  WriteFileAtomic(dir / "stack.json", PredictionInfoToJson(info).dump());
  EXPECT_THROW(Evaluate(dir / "split", dir / "stack.npy", QuietOptions()), Error);
}

TEST(Evaluate, MissingPredictionsAreAnErrorOrCounted) {
  const fs::path dir = TempDir("missing");
  WriteSyntheticSplit(
      dir / "split",
      {ConstantFrame("f0", 2.0f, 30), ConstantFrame("f1", 2.0f, 30), ConstantFrame("f2", 2.0f, 30)},
      {0.1, 100.0});
  CreateDirectories(dir / "pred");
  WritePrediction(dir / "pred", "f1", DepthMap(10, 8, 1, 3.0f));
  WritePredictionInfo(dir / "pred", PredictionInfo());
  try {
    Evaluate(dir / "split", dir / "pred", QuietOptions());
    FAIL() << "missing predictions must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f0, f2"), std::string::npos) << e.what();
  }
  EvaluateOptions options = QuietOptions();
  options.allow_missing = true;
  const EvaluationResult result = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_EQ(result.counts.missing_predictions, 2);
  EXPECT_EQ(result.counts.evaluated, 1);
  EXPECT_EQ(result.missing_frame_ids, (std::vector<std::string>{"f0", "f2"}));
  EXPECT_NEAR(result.regions[kRegionFB].mean.abs_rel, 0.5, 1e-6);
}

TEST(Evaluate, OnlyTestFramesRegionsAndMinimumPersonPixels) {
  const fs::path dir = TempDir("regions");
  // t0: 30 person pixels (enters F), t1: 10 person pixels (not in F), train frame ignored.
  WriteSyntheticSplit(dir / "split",
                      {ConstantFrame("t0", 2.0f, 30), ConstantFrame("t1", 2.0f, 10),
                       ConstantFrame("tr", 2.0f, 30, Partition::kTrain)},
                      {0.1, 100.0});
  CreateDirectories(dir / "pred");
  // Person pixels (the first 30 / 10 in row-major order) predicted 3 m, background 2.5 m.
  DepthMap p0(10, 8, 1, 2.5f), p1(10, 8, 1, 2.5f);
  for (int i = 0; i < 30; ++i) p0.data[i] = 3.0f;
  for (int i = 0; i < 10; ++i) p1.data[i] = 3.0f;
  WritePrediction(dir / "pred", "t0", p0);
  WritePrediction(dir / "pred", "t1", p1);  // "tr" has no prediction: not needed
  WritePredictionInfo(dir / "pred", PredictionInfo());
  const EvaluationResult r = Evaluate(dir / "split", dir / "pred", QuietOptions());
  EXPECT_EQ(r.counts.test_frames, 2);
  EXPECT_EQ(r.regions[kRegionF].num_images, 1);
  EXPECT_EQ(r.regions[kRegionFB].num_images, 2);
  EXPECT_EQ(r.regions[kRegionB].num_images, 2);
  EXPECT_NEAR(r.regions[kRegionF].mean.abs_rel, 0.5, 1e-6);
  EXPECT_NEAR(r.regions[kRegionB].mean.abs_rel, 0.25, 1e-6);
  // F+B per image: t0 (30 * 0.5 + 50 * 0.25) / 80, t1 (10 * 0.5 + 70 * 0.25) / 80.
  const double t0 = (30 * 0.5 + 50 * 0.25) / 80, t1 = (10 * 0.5 + 70 * 0.25) / 80;
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, (t0 + t1) / 2, 1e-6);
  EXPECT_NEAR(r.regions[kRegionFB].pooled.abs_rel, (t0 + t1) / 2, 1e-6);  // equal pixel counts
  EXPECT_EQ(r.images[1].metrics[kRegionF].num_pixels, 10);
  EXPECT_FALSE(r.images[1].in_average[kRegionF]);
  EXPECT_LE(r.regions[kRegionFB].ci_low.abs_rel, r.regions[kRegionFB].mean.abs_rel);
  EXPECT_GE(r.regions[kRegionFB].ci_high.abs_rel, r.regions[kRegionFB].mean.abs_rel);

  // With a lower threshold t1 enters F.
  EvaluateOptions options = QuietOptions();
  options.protocol.min_person_pixels = 5;
  EXPECT_EQ(Evaluate(dir / "split", dir / "pred", options).regions[kRegionF].num_images, 2);
}

TEST(Evaluate, PerImageMeanAndPooledDiffer) {
  const fs::path dir = TempDir("pooled");
  SyntheticSplitFrame a = ConstantFrame("a", 2.0f, 0), b = ConstantFrame("b", 2.0f, 0);
  for (int i = 0; i < 70; ++i) b.gt.data[i] = 0.0f;  // b: only 10 valid pixels
  WriteSyntheticSplit(dir / "split", {a, b}, {0.1, 100.0});
  CreateDirectories(dir / "pred");
  WritePrediction(dir / "pred", "a", DepthMap(10, 8, 1, 2.2f));  // abs rel 0.1 on 80 px
  WritePrediction(dir / "pred", "b", DepthMap(10, 8, 1, 3.0f));  // abs rel 0.5 on 10 px
  WritePredictionInfo(dir / "pred", PredictionInfo());
  const EvaluationResult r = Evaluate(dir / "split", dir / "pred", QuietOptions());
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, 0.3, 1e-6);
  EXPECT_NEAR(r.regions[kRegionFB].pooled.abs_rel, (80 * 0.1 + 10 * 0.5) / 90, 1e-6);
  EXPECT_EQ(r.regions[kRegionFB].num_pixels, 90);
  EXPECT_EQ(r.regions[kRegionF].num_images, 0);
  // --rmse-log reaches per-image, mean and pooled values: log10 divides ln by ln 10.
  EvaluateOptions options = QuietOptions();
  options.protocol.rmse_log = "log10";
  const EvaluationResult r10 = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_EQ(r10.protocol.protocol.rmse_log, "log10");
  EXPECT_NEAR(r10.images[1].metrics[kRegionFB].rmse_log, std::log10(1.5), 1e-6);
  EXPECT_NEAR(r10.regions[kRegionFB].mean.rmse_log,
              r.regions[kRegionFB].mean.rmse_log / std::log(10.0), 1e-7);
  EXPECT_NEAR(r10.regions[kRegionFB].pooled.rmse_log,
              r.regions[kRegionFB].pooled.rmse_log / std::log(10.0), 1e-7);
}

TEST(Evaluate, InvalidPredictionsAreCountedAndHandled) {
  const fs::path dir = TempDir("invalid");
  WriteSyntheticSplit(dir / "split", {ConstantFrame("a", 2.0f, 0)}, {0.5, 10.0});
  CreateDirectories(dir / "pred");
  DepthMap p(10, 8, 1, 2.0f);
  p.data[0] = std::numeric_limits<float>::quiet_NaN();
  p.data[1] = std::numeric_limits<float>::infinity();
  p.data[2] = -3.0f;
  p.data[3] = 0.0f;
  WritePrediction(dir / "pred", "a", p);
  WritePredictionInfo(dir / "pred", PredictionInfo());
  EvaluateOptions options = QuietOptions();
  EvaluationResult r = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_EQ(r.counts.pred_nan, 1);
  EXPECT_EQ(r.counts.pred_inf, 1);
  EXPECT_EQ(r.counts.pred_nonpositive, 2);
  // clamp: three pixels at 0.5 m (abs rel 0.75), one at 10 m (abs rel 4) over 80 pixels.
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, (3 * 0.75 + 4.0) / 80, 1e-6);
  options.protocol.invalid_prediction = "exclude";
  r = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_EQ(r.regions[kRegionFB].num_pixels, 76);
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, 0.0, 1e-7);
  options.protocol.invalid_prediction = "error";
  EXPECT_THROW(Evaluate(dir / "split", dir / "pred", options), Error);
}

TEST(Evaluate, SizeMismatchNeedsResizeAndRelativeKindsAreAligned) {
  const fs::path dir = TempDir("resize");
  WriteSyntheticSplit(dir / "split", {ConstantFrame("a", 2.0f, 20)}, {0.1, 100.0});
  CreateDirectories(dir / "pred");
  WritePrediction(dir / "pred", "a", DepthMap(5, 4, 1, 0.5f));  // half size, relative scale
  PredictionInfo info;
  info.kind = PredictionKind::kRelativeDepth;
  WritePredictionInfo(dir / "pred", info);
  EvaluateOptions options = QuietOptions();
  EXPECT_THROW(Evaluate(dir / "split", dir / "pred", options), Error);
  options.protocol.resize = "nearest";
  const EvaluationResult r = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_EQ(r.counts.resized, 1);
  EXPECT_EQ(r.alignment, "median");
  EXPECT_NEAR(r.images[0].alignment.scale, 4.0, 1e-6);
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, 0.0, 1e-6);
  // Forcing no alignment gives the unaligned error.
  options.protocol.alignment = "none";
  options.protocol.clip = "none";
  EXPECT_NEAR(Evaluate(dir / "split", dir / "pred", options).regions[kRegionFB].mean.abs_rel, 0.75,
              1e-6);
}

TEST(Evaluate, Png16WithScaleAndInverseDepthOnASubset) {
  const fs::path dir = TempDir("png_inverse");
  WriteSyntheticSplit(dir / "split", {ConstantFrame("a", 2.0f, 0), ConstantFrame("b", 5.0f, 0)},
                      {0.1, 100.0});
  // Metric depth as millimetre PNG.
  CreateDirectories(dir / "png");
  DepthEncoding png;
  png.format = "png16";
  png.scale = 1000;
  WriteDepth(dir / "png" / "a.png", DepthMap(10, 8, 1, 2.5f), png);
  WriteDepth(dir / "png" / "b.png", DepthMap(10, 8, 1, 5.0f), png);
  PredictionInfo info;
  info.scale = 1000;
  WritePredictionInfo(dir / "png", info);
  EvaluationResult r = Evaluate(dir / "split", dir / "png", QuietOptions());
  EXPECT_NEAR(r.images[0].metrics[kRegionFB].abs_rel, 0.25, 1e-6);
  EXPECT_NEAR(r.images[1].metrics[kRegionFB].abs_rel, 0.0, 1e-6);
  // Inverse depth up to an affine map, as a stack with an extra frame and another split hash.
  DepthMap qa(10, 8, 1, 0.0f), qb(10, 8, 1, 0.0f);
  for (int i = 0; i < 80; ++i) {
    const float ga = 2.0f + 0.01f * i, gb = 5.0f + 0.02f * i;
    qa.data[i] = 3.0f / ga + 0.2f;
    qb.data[i] = 3.0f / gb + 0.2f;
  }
  SyntheticSplitFrame a = ConstantFrame("a", 2.0f, 0), b = ConstantFrame("b", 5.0f, 0);
  for (int i = 0; i < 80; ++i) {
    a.gt.data[i] = 2.0f + 0.01f * i;
    b.gt.data[i] = 5.0f + 0.02f * i;
  }
  WriteSyntheticSplit(dir / "split2", {a, b}, {0.1, 100.0});
  WriteDepthStack(dir / "inv.npy", {qb, DepthMap(10, 8, 1, 1.0f), qa});
  PredictionInfo inv;
  inv.kind = PredictionKind::kRelativeInverseDepth;
  inv.frame_ids = {"b", "other", "a"};
  inv.split_hash = "0123456789abcdef";
  WriteFileAtomic(dir / "inv.json", PredictionInfoToJson(inv).dump());
  r = Evaluate(dir / "split2", dir / "inv.npy", QuietOptions());
  EXPECT_EQ(r.alignment, "lsq_inverse");
  EXPECT_NEAR(r.regions[kRegionFB].mean.abs_rel, 0.0, 1e-4);
  EXPECT_NEAR(r.images[0].alignment.scale, 1.0 / 3.0, 1e-3);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(FormatCounts(r).find("matched by frame id"), std::string::npos);
}

TEST(Evaluate, ResultJsonRoundTripAndCsv) {
  const fs::path dir = TempDir("json");
  std::vector<SyntheticSplitFrame> frames;
  CreateDirectories(dir / "pred");
  for (int i = 0; i < 4; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(48, 36, 2, 0.1, 100 + i);
    SyntheticSplitFrame frame;
    frame.id = "img" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frames.push_back(frame);
    WritePrediction(dir / "pred", frame.id, MakeNoisyPrediction(image.gt, 0.1, 7 + i));
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  PredictionInfo info;
  info.method = "noisy";
  WritePredictionInfo(dir / "pred", info);
  const EvaluationResult r = Evaluate(dir / "split", dir / "pred", QuietOptions());
  EXPECT_EQ(r.method, "noisy");
  EXPECT_GT(r.regions[kRegionF].num_images, 0);
  WriteResult(dir / "RESULT.json", r);
  const EvaluationResult back = ReadResult(dir / "RESULT.json");
  EXPECT_EQ(back.images.size(), r.images.size());
  EXPECT_EQ(back.images[2].frame_id, "img2");
  for (int region = 0; region < kNumRegions; ++region) {
    EXPECT_DOUBLE_EQ(back.regions[region].mean.abs_rel, r.regions[region].mean.abs_rel);
    EXPECT_DOUBLE_EQ(back.regions[region].pooled.rmse_m, r.regions[region].pooled.rmse_m);
    EXPECT_DOUBLE_EQ(back.regions[region].ci_high.delta1, r.regions[region].ci_high.delta1);
  }
  EXPECT_DOUBLE_EQ(back.images[1].metrics[kRegionF].silog, r.images[1].metrics[kRegionF].silog);
  const std::string table = FormatTable({r, back});
  EXPECT_NE(table.find("Abs Rel"), std::string::npos);
  EXPECT_NE(table.find(" / "), std::string::npos);
  EXPECT_NE(table.find("protocol dnd"), std::string::npos);
  EXPECT_EQ(table.find("WARNING"), std::string::npos);
  WritePerImageCsv(dir / "per_image.csv", r);
  const std::vector<std::string> lines = ReadLines(dir / "per_image.csv");
  EXPECT_EQ(lines.size(), 1 + 4 * 3u);
  EXPECT_EQ(lines[1].rfind("img0,FB,1,", 0), 0u) << lines[1];

  // Compare with itself: zero differences; with a better method: B better.
  const Comparison same = CompareResults(r, back, r.bootstrap);
  EXPECT_NEAR(same.differences[kRegionFB][0].difference, 0.0, 1e-12);
  EXPECT_FALSE(same.differences[kRegionFB][0].significant);
}

TEST(Compare, PairedDifferencesAndRefusals) {
  const fs::path dir = TempDir("compare");
  std::vector<SyntheticSplitFrame> frames;
  CreateDirectories(dir / "good");
  CreateDirectories(dir / "bad");
  for (int i = 0; i < 12; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(40, 30, 2, 0.0, 200 + i);
    SyntheticSplitFrame frame;
    frame.id = "f" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frames.push_back(frame);
    WritePrediction(dir / "good", frame.id, MakeNoisyPrediction(image.gt, 0.05, i));
    WritePrediction(dir / "bad", frame.id, MakeNoisyPrediction(image.gt, 0.3, i));
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  WritePredictionInfo(dir / "good", PredictionInfo());
  WritePredictionInfo(dir / "bad", PredictionInfo());
  const EvaluationResult good = Evaluate(dir / "split", dir / "good", QuietOptions());
  const EvaluationResult bad = Evaluate(dir / "split", dir / "bad", QuietOptions());
  const Comparison c = CompareResults(bad, good, good.bootstrap);
  const MetricDifference& abs_rel = c.differences[kRegionFB][0];
  EXPECT_EQ(abs_rel.metric, "abs_rel");
  EXPECT_NEAR(abs_rel.difference,
              good.regions[kRegionFB].mean.abs_rel - bad.regions[kRegionFB].mean.abs_rel, 1e-12);
  EXPECT_TRUE(abs_rel.significant);
  EXPECT_TRUE(abs_rel.b_better);
  EXPECT_LT(abs_rel.ci_high, 0.0);
  const MetricDifference& delta1 = c.differences[kRegionFB][4];
  EXPECT_EQ(delta1.metric, "delta1");
  EXPECT_TRUE(delta1.b_better);
  EXPECT_NE(FormatComparison(c).find("B better"), std::string::npos);

  // Different protocol: refused.
  EvaluateOptions other = QuietOptions();
  other.protocol.sq_rel = "over_gt_squared";
  const EvaluationResult good_kitti_sq = Evaluate(dir / "split", dir / "good", other);
  EXPECT_THROW(CompareResults(bad, good_kitti_sq, good.bootstrap), Error);
  // Different image set: refused.
  fs::remove(dir / "good" / "f3.tiff");
  EvaluateOptions missing = QuietOptions();
  missing.allow_missing = true;
  const EvaluationResult subset = Evaluate(dir / "split", dir / "good", missing);
  EXPECT_THROW(CompareResults(bad, subset, good.bootstrap), Error);
}

}  // namespace
}  // namespace dnd
