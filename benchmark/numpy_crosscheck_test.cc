// Cross-check of dnd eval's metrics against the independent NumPy implementation
// (benchmark/numpy_metrics.py) on images with holes, people and clipping.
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
  for (int i = 0; i < 4; ++i) {
    const SyntheticEvalImage image = MakeSyntheticEvalImage(53, 41, 3, 0.15, 40 + i);
    DepthMap pred = MakeNoisyPrediction(image.gt, 0.3, 50 + i);
    pred.data[5] = 200.0f;  // clipped to 100 m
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
  const NumpyMetricsRun numpy = RunNumpyMetrics(python, DefaultNumpyScript(), dir / "numpy", gts,
                                                preds, masks, 0.5, 100.0, true, 1);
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
        EXPECT_NEAR(ours, theirs, 2e-5 * std::abs(theirs) + 1e-6)
            << result.images[i].frame_id << " " << RegionName(r) << " " << fields[f].name;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 4 * 3 * 12);
}

}  // namespace
}  // namespace dnd
