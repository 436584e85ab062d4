#include "benchmark/experiment_table.h"

#include <gtest/gtest.h>

#include "benchmark/paper_values.h"
#include "util/string_util.h"

namespace dnd {
namespace {

ExperimentSpec Spec() {
  return ParseExperimentSpec(nlohmann::json::parse(R"({
    "schema": "dnd.experiment", "schema_version": 1, "name": "t", "title": "T",
    "budgets": {"smoke": {}, "quick": {}, "full": {}},
    "datasets": [{"name": "metro", "label": "Metro", "paper_dataset": "MS", "kind": "synth",
                  "preset": "metro"}],
    "methods": [
      {"name": "nn", "label": "Nearest", "kind": "baseline", "baseline": {"method": "nearest"}},
      {"name": "dnd", "label": "DnD_full", "kind": "dnd", "seeds": [1, 2]}
    ],
    "metrics": ["abs_rel", "delta1"]})"),
                             "t.json", "/tmp");
}

TableCell Cell(const std::string& method, int64_t seed, double abs_rel, double delta1) {
  TableCell cell;
  cell.cell = "metro.s1." + method + ".t" + std::to_string(seed);
  cell.dataset = "metro";
  cell.method = method;
  cell.data_seed = 1;
  cell.train_seed = seed;
  for (int r = 0; r < kNumRegions; ++r) {
    cell.result.regions[r].mean.abs_rel = abs_rel * (r + 1);
    cell.result.regions[r].mean.delta1 = delta1 / (r + 1);
    cell.result.regions[r].ci_low.abs_rel = abs_rel * (r + 1) - 0.01;
    cell.result.regions[r].ci_high.abs_rel = abs_rel * (r + 1) + 0.01;
  }
  return cell;
}

TableInput Input(const ExperimentSpec& spec) {
  TableInput input;
  input.spec = &spec;
  input.budget = "smoke";
  input.protocol = "dnd";
  input.cells = {Cell("nn", 0, 0.15, 0.65), Cell("dnd", 1, 0.1, 0.8), Cell("dnd", 2, 0.3, 0.6)};
  PaperTableRow paper;
  paper.dataset = "MS";
  paper.method = "DnD";
  paper.fb = {{"abs_rel", "0.05"}, {"delta1", "0.950"}};
  paper.f = {{"abs_rel", "0.060"}};
  input.paper = {paper};
  return input;
}

TEST(ExperimentTable, MarkdownShowsMeanSpreadBestAndPaperRows) {
  const ExperimentSpec spec = Spec();
  const std::string md = FormatExperimentMarkdown(Input(spec));
  // DnD over two seeds: mean 0.2, sample sd 0.1414; F = 2x.
  EXPECT_NE(md.find("| DnD_full | 0.200 +- 0.141 / 0.400 +- 0.283 | **0.700 +- 0.141** / "
                    "**0.350 +- 0.071** |"),
            std::string::npos)
      << md;
  // Nearest is best on Abs Rel, DnD on delta; the paper's (better) row is never bold.
  EXPECT_NE(md.find("| Nearest | **0.150** / **0.300** | 0.650 / 0.325 |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| DnD (paper, real data) | 0.05 / 0.060 | 0.950 / - |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("Budget smoke, protocol dnd"), std::string::npos);
  EXPECT_NE(md.find("mean +- sample standard deviation"), std::string::npos);
}

TEST(ExperimentTable, LatexIsBooktabsAndEscaped) {
  const ExperimentSpec spec = Spec();
  const std::string tex = FormatExperimentLatex(Input(spec));
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\bottomrule"), std::string::npos);
  EXPECT_NE(tex.find("Method & Abs Rel & $\\delta<1.25$ \\\\"), std::string::npos) << tex;
  EXPECT_NE(
      tex.find("DnD\\_full & 0.200$\\pm$0.141 / 0.400$\\pm$0.283 & \\textbf{0.700$\\pm$0.141}"),
      std::string::npos)
      << tex;
  EXPECT_NE(tex.find("Nearest & \\textbf{0.150} / \\textbf{0.300} & 0.650 / 0.325"),
            std::string::npos)
      << tex;
}

TEST(ExperimentTable, CsvHasOneRowPerCellWithIntervals) {
  const ExperimentSpec spec = Spec();
  const std::string csv = FormatExperimentCsv(Input(spec));
  const std::vector<std::string> lines = SplitAndTrim(csv, '\n');
  ASSERT_EQ(lines.size(), 5u);  // header, 3 cells, trailing empty
  const std::vector<std::string> header = SplitAndTrim(lines[0], ',');
  const std::vector<std::string> row = SplitAndTrim(lines[2], ',');
  ASSERT_EQ(header.size(), row.size());
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return row[i];
    }
    return std::string("absent");
  };
  EXPECT_EQ(column("method"), "dnd");
  EXPECT_EQ(column("train_seed"), "1");
  EXPECT_EQ(std::stod(column("FB_abs_rel")), 0.1);
  EXPECT_EQ(std::stod(column("F_abs_rel")), 0.2);
  EXPECT_EQ(std::stod(column("FB_abs_rel_ci_low")), 0.1 - 0.01);
  EXPECT_EQ(std::stod(column("FB_abs_rel_ci_high")), 0.1 + 0.01);
}

TEST(ExperimentTable, LocalizationRowsAndColumnsInCsvAndMarkdown) {
  const ExperimentSpec spec = Spec();
  TableInput input = Input(spec);
  LocalizationRow row;
  row.cell = "localize.metro.s1.colmap";
  row.dataset = "metro";
  row.name = "colmap";
  row.method = "colmap";
  row.data_seed = 1;
  row.queries = 60;
  row.localized = 57;
  row.recall = {0.9, 0.925, 0.95, 0.5, 0.9, 0.95};
  row.seconds_per_query = 1.5;
  input.localization = {row};
  const std::vector<std::string> lines = SplitAndTrim(FormatExperimentCsv(input), '\n');
  ASSERT_EQ(lines.size(), 6u);  // header, 3 cells, the localization, trailing empty
  const std::vector<std::string> header = SplitAndTrim(lines[0], ',');
  const std::vector<std::string> cell = SplitAndTrim(lines[1], ',');
  const std::vector<std::string> loc = SplitAndTrim(lines[4], ',');
  ASSERT_EQ(header.size(), cell.size());
  ASSERT_EQ(header.size(), loc.size());
  auto column = [&](const std::vector<std::string>& fields, const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return fields[i];
    }
    return std::string("absent");
  };
  EXPECT_EQ(column(loc, "method"), "localize.colmap");
  EXPECT_EQ(column(loc, "localized"), "57");
  EXPECT_EQ(std::stod(column(loc, "recall_kapture_0.25m_2deg")), 0.9);
  EXPECT_EQ(std::stod(column(loc, "recall_naver_0.1m_1deg")), 0.5);
  EXPECT_EQ(column(loc, "FB_abs_rel"), "");
  EXPECT_EQ(column(cell, "recall_kapture_0.25m_2deg"), "");
  const std::string markdown = FormatExperimentMarkdown(input);
  EXPECT_NE(markdown.find("| metro s1 | colmap | 57 / 60 | 90.0 % | 92.5 % | 95.0 % |"),
            std::string::npos)
      << markdown;
  // Without localizations the CSV has no such columns.
  EXPECT_EQ(FormatExperimentCsv(Input(spec)).find("recall_"), std::string::npos);
}

TEST(ExperimentTable, PaperRowsOfTable1AreTheShippedOnes) {
  const std::vector<PaperTableRow> rows = PaperRowsOfExperiment(DefaultPaperValuesDir(), "table1");
  bool found = false;
  for (const PaperTableRow& row : rows) {
    if (row.dataset == "MS" && row.method == "DnD") {
      found = true;
      EXPECT_EQ(row.fb.at("rmse_log"), "0.084");
      EXPECT_EQ(row.f.at("abs_rel"), "0.240");
    }
  }
  EXPECT_TRUE(found);
  EXPECT_TRUE(PaperRowsOfExperiment("", "table1").empty());
  EXPECT_TRUE(PaperRowsOfExperiment(DefaultPaperValuesDir(), "no_such_experiment").empty());
}

}  // namespace
}  // namespace dnd
