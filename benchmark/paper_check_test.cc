// Tests of check-paper: its bounds hold on data whose every definition is known (soundness), and
// they reject what the paper's own rows rule out.
#include "benchmark/paper_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "metrics/depth_metrics.h"
#include "util/error.h"

namespace dnd {
namespace {

std::string Print(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

const DefinitionTest& Find(const std::vector<DefinitionTest>& tests, const std::string& metric,
                           const std::string& definition) {
  for (const DefinitionTest& t : tests) {
    if (t.metric == metric && t.definition == definition) return t;
  }
  throw Error("no test " + metric + " " + definition);
}

// A row printed as the paper prints (3 decimals, Sq Rel and RMSE 2) from metrics computed with
// the definitions `sq` and `rmse_log`.
PaperRow RowOf(const DepthMetrics& m) {
  PaperRow row;
  row.method = "synthetic";
  auto& v = row.values["F+B"];
  v["abs_rel"] = ParsePaperValue(Print(m.abs_rel, 3), "t");
  v["sq_rel"] = ParsePaperValue(Print(m.sq_rel, 2), "t");
  v["rmse_m"] = ParsePaperValue(Print(m.rmse_m, 2), "t");
  v["rmse_log"] = ParsePaperValue(Print(m.rmse_log, 3), "t");
  v["delta1"] = ParsePaperValue(Print(m.delta1, 3), "t");
  v["delta2"] = ParsePaperValue(Print(m.delta2, 3), "t");
  v["delta3"] = ParsePaperValue(Print(m.delta3, 3), "t");
  return row;
}

// Soundness: on images whose every definition is computed exactly, the definition a row was
// printed with always fits, per-image mean or pooled, for outlier-heavy and for good
// predictions alike.
TEST(PaperCheck, TheTrueDefinitionAlwaysFits) {
  PaperCheckOptions options;
  options.gt_min_m = 0.5;
  options.gt_max_m = 40.0;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const char* rmse_names[3] = {"ln", "log10", "abs_log10"};
  const RmseLogVariant rmse_variants[3] = {RmseLogVariant::kLn, RmseLogVariant::kLog10,
                                           RmseLogVariant::kAbsLog10};
  const char* sq_names[2] = {"over_gt", "over_gt_squared"};
  const SqRelVariant sq_variants[2] = {SqRelVariant::kOverGt, SqRelVariant::kOverGtSquared};
  int checked = 0, ln_pooled_rejected = 0;
  for (int trial = 0; trial < 40; ++trial) {
    // Some images good, some with a share of wild outliers (as in a crowded scene's people).
    const double sigma = 0.02 + 0.3 * unit(rng);
    const double outliers = trial % 2 ? 0.15 * unit(rng) : 0.0;
    std::vector<MetricSums> images(1 + trial % 5);
    for (MetricSums& sums : images) {
      const double image_outliers = outliers * 2 * unit(rng);
      std::normal_distribution<double> noise(0.1 * (unit(rng) - 0.5), sigma);
      for (int i = 0; i < 500; ++i) {
        const double g =
            options.gt_min_m + (options.gt_max_m - options.gt_min_m) * std::pow(unit(rng), 3.0);
        double d = g * std::exp(noise(rng));
        if (unit(rng) < image_outliers) d = g * (unit(rng) < 0.5 ? 0.2 : 4.0) * (1 + unit(rng));
        d = std::min(std::max(d, options.gt_min_m), options.gt_max_m);  // clipped to the range
        AddPixelReference(d, g, &sums);
      }
    }
    for (int s = 0; s < 2; ++s) {
      for (int l = 0; l < 3; ++l) {
        MetricSums pooled;
        DepthMetrics mean;
        for (const MetricField& field : MetricFields()) mean.*field.member = 0;
        for (const MetricSums& sums : images) {
          pooled.Add(sums);
          const DepthMetrics m = FinalizeMetrics(sums, sq_variants[s], rmse_variants[l]);
          for (const MetricField& field : MetricFields()) {
            mean.*field.member += m.*field.member / static_cast<double>(images.size());
          }
        }
        const DepthMetrics pooled_metrics =
            FinalizeMetrics(pooled, sq_variants[s], rmse_variants[l]);
        for (int aggregate = 0; aggregate < 2; ++aggregate) {
          const PaperRow row = RowOf(aggregate == 0 ? mean : pooled_metrics);
          const std::vector<DefinitionTest> tests = CheckPaperRow(row, "F+B", options);
          const std::string how = aggregate == 0 ? "per-image mean" : "pooled";
          const DefinitionTest& r =
              Find(tests, "rmse_log", std::string(rmse_names[l]) + ", " + how);
          EXPECT_TRUE(r.fits) << "trial " << trial << " " << r.definition << ": " << r.bound
                              << " > " << r.printed_upper;
          const DefinitionTest& q = Find(tests, "sq_rel", sq_names[s]);
          EXPECT_TRUE(q.fits) << "trial " << trial << " " << q.definition << " (" << how
                              << "): " << q.bound << " > " << q.printed_upper;
          EXPECT_TRUE(Find(tests, "abs_rel", "over_gt (delta bound)").fits) << trial;
          if (l == 2 && !Find(tests, "rmse_log", "ln, pooled").fits) ++ln_pooled_rejected;
          ++checked;
        }
      }
    }
  }
  EXPECT_EQ(checked, 40 * 2 * 3 * 2);
  // The bounds are not vacuous: printed mean |log10| values often rule out a pooled ln RMSE.
  EXPECT_GT(ln_pooled_rejected, 5);
}

TEST(PaperCheck, ThePapersRowsRuleOutNaturalLogAndFindTheTypo) {
  const std::vector<PaperTable> tables = ReadPaperTables(DefaultPaperValuesDir());
  PaperCheckOptions options;
  options.gt_min_m = 1.0;
  const PaperCheckResult result = CheckPaperDefinitions(tables, options);
  // The example: Table 1's DnD row on MS has delta3 = 0.919, so a pooled ln RMSE log
  // is at least ~0.2, where the paper prints 0.084.
  const std::vector<PaperTable> table1 = PaperTablesOf(tables, "table1");  // a copy: keep it
  ASSERT_GE(table1.size(), 2u);
  const PaperTable& ms = table1[1];
  ASSERT_EQ(ms.dataset, "MS");
  const std::vector<DefinitionTest> dnd = CheckPaperRow(ms.rows.back(), "F+B", options);
  const DefinitionTest& ln_pooled = Find(dnd, "rmse_log", "ln, pooled");
  EXPECT_FALSE(ln_pooled.fits);
  EXPECT_NEAR(ln_pooled.bound, 0.218, 0.002);
  EXPECT_DOUBLE_EQ(ln_pooled.printed_upper, 0.0845);
  EXPECT_TRUE(Find(dnd, "rmse_log", "abs_log10, pooled").fits);
  const std::vector<std::string> rmse_log = FittingDefinitions(result, "rmse_log");
  EXPECT_EQ(rmse_log, (std::vector<std::string>{"log10, per-image mean",
                                                "abs_log10, per-image mean", "abs_log10, pooled"}));
  EXPECT_EQ(FittingDefinitions(result, "sq_rel"), std::vector<std::string>{"over_gt_squared"});
  EXPECT_EQ(FittingDefinitions(result, "abs_rel").size(), 1u);
  bool typo = false;
  for (const RowCheck& row : result.rows) {
    if (row.dataset == "Dept" && row.row == "DepthComple" && row.region == "F") {
      typo = row.inconsistency == "delta1 0.058 > delta2 0.028";
    }
  }
  EXPECT_TRUE(typo);
  const std::string report = FormatPaperCheck(result, true);
  EXPECT_NE(report.find("RMSE log: log10, per-image mean; abs_log10, per-image mean; "
                        "abs_log10, pooled"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("Sq Rel: over_gt_squared\n"), std::string::npos) << report;
  // Table 1's DepthComple row on Dept, F, decides: over_gt needs ground truth at <= ~0.51 m
  // (solved by hand from (A^2 g_min g_max + E^2) / (g_min + g_max) <= 0.845).
  EXPECT_NEAR(result.over_gt_max_gt_min_m, 0.507, 0.003);
  // With ground truth allowed down to 0.1 m, over_gt can no longer be ruled out.
  options.gt_min_m = 0.1;
  const std::vector<std::string> loose =
      FittingDefinitions(CheckPaperDefinitions(tables, options), "sq_rel");
  EXPECT_EQ(loose, (std::vector<std::string>{"over_gt", "over_gt_squared"}));
  options.gt_min_m = 0.0;
  EXPECT_THROW(CheckPaperDefinitions(tables, options), Error);
}

}  // namespace
}  // namespace dnd
