#include "metrics/depth_bins.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(DepthBins, LabelsAndEdgeChecks) {
  const std::vector<double> edges = {0, 5, 10, 20};
  EXPECT_EQ(DepthBinLabel(edges, 0), "0-5 m");
  EXPECT_EQ(DepthBinLabel(edges, 3), "20+ m");
  EXPECT_NO_THROW(CheckDepthBinEdges({}));
  EXPECT_NO_THROW(CheckDepthBinEdges(edges));
  EXPECT_THROW(CheckDepthBinEdges({0, 5, 5}), Error);
  EXPECT_THROW(CheckDepthBinEdges({-1, 5}), Error);
  EXPECT_THROW(CheckDepthBinEdges({0, NAN}), Error);
  EvaluateOptions options;
  options.depth_bin_edges_m = {10, 5};
  EXPECT_THROW(options.Check(), Error);
}

// Known answers: one pixel per bin (edges included in the upper bin), one without ground truth.
TEST(DepthBins, EachPixelLandsInItsBinAndRegion) {
  DepthMap gt(6, 1, 1, 0.0f), pred(6, 1, 1, 1.0f);
  const float g[6] = {2.0f, 5.0f, 9.0f, 15.0f, 30.0f, 0.0f};
  const float d[6] = {2.2f, 5.0f, 9.9f, 15.0f, 24.0f, 3.0f};
  for (int x = 0; x < 6; ++x) {
    gt.at(x, 0) = g[x];
    pred.at(x, 0) = d[x];
  }
  const uint16_t mask[6] = {0, 1, 0, 0, 2, 0};
  KernelOptions kernel;  // valid range (0.1, 100), clip to it
  const auto bins =
      ComputeDepthBinMetrics(pred, gt, mask, kernel, {0, 5, 10, 20}, SqRelVariant::kOverGt);
  ASSERT_EQ(bins.size(), 4u);
  EXPECT_EQ(bins[0][kRegionFB].num_pixels, 1);
  EXPECT_NEAR(bins[0][kRegionFB].abs_rel, 0.1, 1e-6);
  EXPECT_EQ(bins[0][kRegionF].num_pixels, 0);
  EXPECT_TRUE(std::isnan(bins[0][kRegionF].abs_rel));
  // [5, 10): 5 m (a person, exact) and 9 m (background, +10 %).
  EXPECT_EQ(bins[1][kRegionFB].num_pixels, 2);
  EXPECT_EQ(bins[1][kRegionF].num_pixels, 1);
  EXPECT_NEAR(bins[1][kRegionF].abs_rel, 0.0, 1e-7);
  EXPECT_NEAR(bins[1][kRegionB].abs_rel, 0.1, 1e-6);
  EXPECT_NEAR(bins[1][kRegionFB].abs_rel, 0.05, 1e-6);
  EXPECT_EQ(bins[2][kRegionB].num_pixels, 1);
  EXPECT_NEAR(bins[2][kRegionB].rmse_m, 0.0, 1e-6);
  // 20+: the person at 30 m predicted at 24 m (-20 %).
  EXPECT_EQ(bins[3][kRegionF].num_pixels, 1);
  EXPECT_NEAR(bins[3][kRegionF].abs_rel, 0.2, 1e-6);
  EXPECT_NEAR(bins[3][kRegionF].rmse_m, 6.0, 1e-5);
  // Without a mask everything is background.
  const auto no_mask =
      ComputeDepthBinMetrics(pred, gt, nullptr, kernel, {0, 5, 10, 20}, SqRelVariant::kOverGt);
  EXPECT_EQ(no_mask[1][kRegionB].num_pixels, 2);
  EXPECT_EQ(no_mask[3][kRegionF].num_pixels, 0);
}

// Through Evaluate and RESULT.json: bins partition the image's pixels, the per-bin sums pool to
// the image's metrics, and the round trip keeps every value.
TEST(DepthBins, EvaluateWritesBinsThatAddUpAndRoundTrip) {
  Progress::SetQuiet(true);
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "metrics_depth_bins";
  fs::remove_all(dir);
  CreateDirectories(dir / "pred");
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 3; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(48, 36, 2, 0.1, 200 + i);
    SyntheticSplitFrame frame;
    frame.id = "img" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frames.push_back(frame);
    WriteDepth(dir / "pred" / (frame.id + ".tiff"), MakeNoisyPrediction(image.gt, 0.1, 3 + i),
               DefaultDepthEncoding());
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  WritePredictionInfo(dir / "pred", PredictionInfo());
  EvaluateOptions options;
  options.threads = 2;
  options.bootstrap.samples = 50;
  options.depth_bin_edges_m = {0, 2, 4, 6};
  const EvaluationResult r = Evaluate(dir / "split", dir / "pred", options);
  ASSERT_EQ(r.images.size(), 3u);
  for (const ImageResult& image : r.images) {
    ASSERT_EQ(image.depth_bins.size(), 4u);
    for (int region = 0; region < kNumRegions; ++region) {
      int64_t pixels = 0;
      double abs_rel_sum = 0;
      for (const auto& bin : image.depth_bins) {
        pixels += bin[region].num_pixels;
        if (bin[region].num_pixels > 0) abs_rel_sum += bin[region].abs_rel * bin[region].num_pixels;
      }
      EXPECT_EQ(pixels, image.metrics[region].num_pixels);
      if (pixels > 0) {
        EXPECT_NEAR(abs_rel_sum / pixels, image.metrics[region].abs_rel, 1e-5);
      }
    }
  }
  const auto summary = SummarizeDepthBins(r, kRegionF);
  ASSERT_EQ(summary.size(), 4u);
  EXPECT_GT(summary[0].num_images + summary[1].num_images, 0);
  WriteResult(dir / "RESULT.json", r);
  const EvaluationResult back = ReadResult(dir / "RESULT.json");
  EXPECT_EQ(back.depth_bin_edges_m, r.depth_bin_edges_m);
  ASSERT_EQ(back.images[1].depth_bins.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(back.images[1].depth_bins[k][kRegionB].num_pixels,
              r.images[1].depth_bins[k][kRegionB].num_pixels);
    const double a = r.images[1].depth_bins[k][kRegionB].rmse_m;
    const double b = back.images[1].depth_bins[k][kRegionB].rmse_m;
    EXPECT_TRUE(std::isnan(a) ? std::isnan(b) : a == b) << k;
  }
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir / "RESULT.json"));
  EXPECT_EQ(j.at("depth_bins").at("labels").at(3), "6+ m");
  EXPECT_EQ(j.at("depth_bins").at("summary").at("F").size(), 4u);
  // Without bins, RESULT.json has none and reads back without.
  options.depth_bin_edges_m.clear();
  const EvaluationResult plain = Evaluate(dir / "split", dir / "pred", options);
  EXPECT_FALSE(ResultToJson(plain).contains("depth_bins"));
  EXPECT_TRUE(ResultFromJson(ResultToJson(plain), "x").images[0].depth_bins.empty());
}

}  // namespace
}  // namespace dnd

namespace dnd {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

void ExpectSameSums(const MetricSums& a, const MetricSums& b, const std::string& where) {
  EXPECT_EQ(a.n, b.n) << where;
  EXPECT_EQ(a.delta1, b.delta1) << where;
  EXPECT_EQ(a.delta2, b.delta2) << where;
  EXPECT_EQ(a.delta3, b.delta3) << where;
  const double fa[] = {a.abs_rel, a.sq_rel_gt, a.sq_rel_gt2, a.sq_err,  a.log_sq,
                       a.log_sum, a.log_abs,   a.abs_err,    a.inv_abs, a.inv_sq};
  const double fb[] = {b.abs_rel, b.sq_rel_gt, b.sq_rel_gt2, b.sq_err,  b.log_sq,
                       b.log_sum, b.log_abs,   b.abs_err,    b.inv_abs, b.inv_sq};
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(SameBits(fa[k], fb[k])) << where << " term " << k;
}

// The fused pass gives each bin the sums of a separate pass on ground truth that is NaN outside
// the bin, bit for bit: on both kernels, with and without mask, crop, clipping and invalid
// predictions under both policies, on a width that leaves a row tail.
TEST(DepthBins, FusedPassEqualsOnePassPerBinBitForBit) {
  const int w = 203, h = 37;
  SyntheticEvalImage image = MakeSyntheticEvalImage(w, h, 3, 0.1, 7);
  DepthMap pred = MakeNoisyPrediction(image.gt, 0.2, 8);
  for (int i = 0; i < w * h; i += 97) pred.data[i] = std::nanf("");
  for (int i = 5; i < w * h; i += 89) pred.data[i] = -1.0f;
  for (int i = 9; i < w * h; i += 101) pred.data[i] = INFINITY;
  for (int i = 3; i < w * h; i += 53) image.gt.data[i] = 25.0f + static_cast<float>(i % 7);
  const std::vector<std::vector<double>> edge_sets = {
      {0, 5, 10, 20}, {2.5}, {0, 1, 2, 3, 4, 6, 8, 12}};
  for (bool baseline : {false, true}) {
    ForceBaselineKernel(baseline);
    for (bool with_mask : {true, false}) {
      for (bool exclude : {false, true}) {
        for (bool crop : {false, true}) {
          KernelOptions options;
          options.invalid =
              exclude ? InvalidPredictionPolicy::kExclude : InvalidPredictionPolicy::kClamp;
          if (crop) options.crop = PixelRect{3, 2, w - 5, h - 1};
          const uint16_t* mask = with_mask ? image.mask.data.data() : nullptr;
          for (const std::vector<double>& edges : edge_sets) {
            std::vector<ImageSums> fused;
            const ImageSums whole = AccumulateImageWithBins(pred.data.data(), image.gt.data.data(),
                                                            mask, w, h, options, edges, &fused);
            const ImageSums plain =
                AccumulateImage(pred.data.data(), image.gt.data.data(), mask, w, h, options);
            const std::string where =
                StrCat(baseline ? "baseline" : "simd", " mask ", with_mask, " exclude ", exclude,
                       " crop ", crop, " bins ", edges.size());
            ExpectSameSums(whole.f, plain.f, where + " whole F");
            ExpectSameSums(whole.b, plain.b, where + " whole B");
            EXPECT_EQ(whole.pred_nan, plain.pred_nan) << where;
            ASSERT_EQ(fused.size(), edges.size()) << where;
            int64_t n = 0;
            for (size_t k = 0; k < edges.size(); ++k) {
              std::vector<float> binned(image.gt.data.size());
              const float lo = static_cast<float>(edges[k]);
              const float hi = k + 1 < edges.size() ? static_cast<float>(edges[k + 1]) : INFINITY;
              for (size_t i = 0; i < binned.size(); ++i) {
                const float g = image.gt.data[i];
                binned[i] = g >= lo && g < hi ? g : std::nanf("");
              }
              const ImageSums one =
                  AccumulateImage(pred.data.data(), binned.data(), mask, w, h, options);
              ExpectSameSums(fused[k].f, one.f, where + StrCat(" bin ", k, " F"));
              ExpectSameSums(fused[k].b, one.b, where + StrCat(" bin ", k, " B"));
              n += fused[k].f.n + fused[k].b.n;
            }
            if (edges.front() == 0) {
              EXPECT_EQ(n, whole.f.n + whole.b.n) << where;
            }
          }
        }
      }
    }
  }
  ForceBaselineKernel(false);
  std::vector<ImageSums> fused;
  EXPECT_THROW(AccumulateImageWithBins(pred.data.data(), image.gt.data.data(), nullptr, w, h,
                                       KernelOptions(), std::vector<double>(9, 1.0), &fused),
               Error);
}

}  // namespace
}  // namespace dnd
