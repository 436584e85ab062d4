// Cross-check of dnd eval's metrics against the independent NumPy implementation
// (benchmark/numpy_metrics.py) on images with holes, people and clipping, and on quantised
// TUM-like images (PNG / 5000) whose predictions copy neighbouring quantised values, where
// many ratios are exactly 5/4: delta must then agree exactly (NumPy's float64 ratio of the
// float32 values decides ties as exact arithmetic does).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "benchmark/numpy_side_by_side.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(NumpyCrossCheck, EvaluateAgreesWithNumpy) {
  const std::string python = "/usr/bin/python3";
  if (!HasNumpy(python)) GTEST_SKIP() << python << " with numpy is not installed";
  Progress::SetQuiet(true);
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "benchmark_numpy_crosscheck";
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  std::vector<DepthMap> gts, preds;
  std::vector<InstanceMask> masks;
  CreateDirectories(dir / "pred");
  constexpr int kImages = 6;
  for (int i = 0; i < kImages; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(53, 41, 3, 0.15, 40 + i);
    DepthMap pred = MakeNoisyPrediction(image.gt, 0.3, 50 + i);
    pred.data[5] = 200.0f;  // clipped to 100 m
    if (i >= 4) {
      // TUM-like: depth stored as PNG / 5000, decoded as core_io does; the prediction copies
      // the quantised value 1..3 pixels to the left, or a value exactly 5/4 or 4/5 of it.
      for (float& g : image.gt.data) {
        g = static_cast<float>(std::round(g * 5000.0) / 5000.0);
      }
      const int w = image.gt.width;
      for (size_t p = 0; p < pred.data.size(); ++p) {
        const double v = std::round(image.gt.data[p - p % w + (p % w) / 4 * 4] * 5000.0);
        const int pick = static_cast<int>(p % 3);
        const double stored = pick == 0   ? v
                              : pick == 1 ? std::round(v / 4) * 5
                                          : std::round(v / 5) * 4;
        pred.data[p] = stored > 0 ? static_cast<float>(stored / 5000.0) : 1.0f;
      }
    }
    SyntheticSplitFrame frame;
    frame.id = "n" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frames.push_back(frame);
    WriteDepth(dir / "pred" / (frame.id + ".tiff"), pred, DefaultDepthEncoding());
    gts.push_back(image.gt);
    preds.push_back(pred);
    masks.push_back(image.mask);
  }
  WriteSyntheticSplit(dir / "split", frames, {0.5, 100.0});
  WritePredictionInfo(dir / "pred", PredictionInfo());
  EvaluateOptions options;
  options.protocol.min_person_pixels = 1;
  options.bootstrap.samples = 0;
  const EvaluationResult result = Evaluate(dir / "split", dir / "pred", options);
  // The work folder's name would split, lose its quotes and run $() through a shell (issue 17:
  // subprocesses get an argument vector).
  const fs::path work = dir / "-n numpy 'q' \"dq\" $(touch pwned) ; touch pwned";
  const NumpyMetricsRun numpy =
      RunNumpyMetrics(python, DefaultNumpyScript(), work, gts, preds, masks, 0.5, 100.0, true, 1);
  EXPECT_FALSE(fs::exists(dir / "pwned"));
  EXPECT_FALSE(fs::exists(fs::current_path() / "pwned"));
  const std::vector<MetricField>& fields = MetricFields();
  int compared = 0;
  for (size_t i = 0; i < result.images.size(); ++i) {
    for (int r = 0; r < kNumRegions; ++r) {
      for (size_t f = 0; f < fields.size(); ++f) {
        const double ours = result.images[i].metrics[r].*fields[f].member;
        const double theirs = numpy.metrics[r][i][f];
        if (std::isnan(theirs)) {
          EXPECT_TRUE(std::isnan(ours));
          continue;
        }
        // Shares of pixel counts agree exactly; sums of float terms to float rounding.
        const double tolerance =
            fields[f].higher_is_better ? 1e-12 : 2e-5 * std::abs(theirs) + 1e-6;
        EXPECT_NEAR(ours, theirs, tolerance)
            << result.images[i].frame_id << " " << RegionName(r) << " " << fields[f].name;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, kImages * 3 * 12);
}

}  // namespace
}  // namespace dnd
