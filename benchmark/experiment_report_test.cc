#include "benchmark/experiment_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>

#include "benchmark/experiment_cell.h"
#include "benchmark/experiment_plan.h"
#include "benchmark/experiment_runner.h"
#include "benchmark/paper_values.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "reports/report_tables.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// An experiment run folder as `dnd experiment run` leaves it, without running anything: a
// synthetic split (kind split), three baselines of increasing noise (one named like an
// injection attempt) and a dnd method over two training seeds, every cell.json current.
struct FakeRun {
  fs::path dir;
  ExperimentSpec spec;
  ExperimentPlan plan;
};

const char* kFakeExperiment = R"({
    "schema": "dnd.experiment", "schema_version": 1, "name": "fake", "title": "Fake <b>table</b>",
    "paper_table": "table1", "protocols": ["dnd"],
    "budgets": {"smoke": {}, "quick": {}, "full": {}},
    "datasets": [{"name": "metro", "label": "Metro", "paper_dataset": "MS", "kind": "split",
                  "path": "split"}],
    "methods": [
      {"name": "good", "label": "Good", "kind": "baseline", "baseline": {"method": "nearest"}},
      {"name": "evil", "label": "<script>alert(1)</script>", "kind": "baseline",
       "baseline": {"method": "delaunay"}},
      {"name": "bad", "label": "Bad", "kind": "baseline", "baseline": {"method": "bilateral"}},
      {"name": "dnd", "label": "DnD full", "paper_row": "DnD", "kind": "dnd", "seeds": [1, 2]}
    ]})";

// The log-noise of a method cell's prediction.
double FakeNoise(const ExperimentMethod& method) {
  const std::map<std::string, double> base = {
      {"good", 0.02}, {"evil", 0.15}, {"bad", 0.4}, {"dnd", 0.08}};
  const std::string name = method.sweep_base.empty() ? method.name : method.sweep_base;
  return base.at(name) * (std::isfinite(method.sweep_x) ? method.sweep_x : 1.0);
}

// `edit` may change the experiment (given the split's folder) before it is written.
FakeRun MakeFakeRun(const fs::path& dir,
                    const std::function<void(json*, const fs::path&)>& edit = {}) {
  Progress::SetQuiet(true);
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 6; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(64, 48, 1 + i % 3, 0.1, 700 + i);
    SyntheticSplitFrame frame;
    frame.id = "f" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.rgb = image.rgb;
    frame.sparse = SampleSparse(image.gt, 40, 3 + i);
    frames.push_back(frame);
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  json experiment = json::parse(kFakeExperiment);
  if (edit) edit(&experiment, dir / "split");
  WriteFileAtomic(dir / "fake.json", experiment.dump(2));
  FakeRun run{dir / "run", ReadExperimentSpec(dir / "fake.json"), {}};
  run.plan = PlanExperiment(run.spec, "smoke");
  json record;
  record["file"] = run.spec.path.string();
  record["budget"] = "smoke";
  record["experiment"] = json::parse(ReadFileToString(run.spec.path));
  CreateDirectories(run.dir);
  WriteFileAtomic(run.dir / "experiment.json", record.dump(2));
  std::map<std::string, std::string> ids;
  uint64_t seed = 0;
  for (const PlannedCell& cell : run.plan.cells) {
    const fs::path cell_dir = run.dir / "cells" / cell.name;
    CreateDirectories(cell_dir);
    if (cell.kind == "method") {
      // Baselines write a folder where the plan says; the dnd cells' depth.npy stays absent
      // (no figures for them), their predictions lie elsewhere.
      const fs::path planned = ExpandCommand({cell.prediction}, "", run.dir.string()).front();
      const fs::path pred = planned.extension() == ".npy" ? dir / ("pred_" + cell.name) : planned;
      CreateDirectories(pred);
      for (const SyntheticSplitFrame& frame : frames) {
        WriteDepth(pred / (frame.id + ".tiff"),
                   MakeNoisyPrediction(frame.gt, FakeNoise(*run.spec.FindMethod(cell.method)),
                                       40 + ++seed),
                   DefaultDepthEncoding());
      }
      WritePredictionInfo(pred, PredictionInfo());
      EvaluateOptions options;
      options.method_name = run.spec.FindMethod(cell.method)->label;
      options.threads = 2;
      options.bootstrap.samples = 200;
      WriteResult(cell_dir / "RESULT.json", Evaluate(dir / "split", pred, options));
    }
    CellRecord rec;
    rec.cell = cell.name;
    rec.config = *CellConfigWithInputs(cell, ids);
    rec.config_hash = ConfigHash(rec.config);
    rec.output_id = NewOutputId();
    WriteCellRecord(cell_dir, rec);
    ids[cell.name] = rec.output_id;
  }
  return run;
}

TEST(ExperimentReport, TablesPaperRowsComparisonsPlotsAndDatasetReport) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "experiment_report";
  const FakeRun run = MakeFakeRun(dir);
  // A stale cell (its configuration changed since) is left out and named.
  CellRecord stale = *ReadCellRecord(run.dir / "cells" / "metro.bad");
  stale.config_hash = "0";
  WriteCellRecord(run.dir / "cells" / "metro.bad", stale);

  ExperimentReportOptions options;
  options.paper_values_dir = DefaultPaperValuesDir();
  const ExperimentReportSummary summary = WriteExperimentReport(run.dir, options, dir / "report");
  EXPECT_EQ(summary.cells, 4u);
  ASSERT_EQ(summary.missing, std::vector<std::string>({"metro.bad"}));
  ASSERT_EQ(summary.dataset_reports, std::vector<std::string>({"metro/index.html"}));
  const std::string html = ReadFileToString(dir / "report" / "index.html");

  // Every string from the inputs is text; the only script is the table sorter.
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_GE(Count(html, "&lt;script&gt;alert(1)&lt;/script&gt;"), 2);
  EXPECT_EQ(Count(html, "<script>"), 1);
  EXPECT_NE(html.find("Fake &lt;b&gt;table&lt;/b&gt;"), std::string::npos);

  // The table: each single-cell entry equals its RESULT.json, with its interval.
  const EvaluationResult good = ReadResult(run.dir / "cells" / "metro.good" / "RESULT.json");
  const std::string good_abs_rel = "<span class=\"best\">" +
                                   FormatMetric(good.regions[kRegionFB].mean.abs_rel) +
                                   "</span> / <span class=\"best\">" +
                                   FormatMetric(good.regions[kRegionF].mean.abs_rel) + "</span>";
  EXPECT_NE(html.find(good_abs_rel), std::string::npos) << good_abs_rel;
  EXPECT_NE(html.find("[" + FormatMetric(good.regions[kRegionFB].ci_low.abs_rel) + ", " +
                      FormatMetric(good.regions[kRegionFB].ci_high.abs_rel) + "]"),
            std::string::npos);
  // The dnd row: mean +- sample standard deviation over its two training seeds.
  const EvaluationResult t1 = ReadResult(run.dir / "cells" / "metro.dnd.t1" / "RESULT.json");
  const EvaluationResult t2 = ReadResult(run.dir / "cells" / "metro.dnd.t2" / "RESULT.json");
  const double a = t1.regions[kRegionFB].mean.rmse_m, b = t2.regions[kRegionFB].mean.rmse_m;
  EXPECT_NE(html.find(">" + FormatMetric((a + b) / 2) + " / "), std::string::npos);
  EXPECT_NE(html.find("+- " + FormatMetric(std::abs(a - b) / std::sqrt(2.0)) + " (2)"),
            std::string::npos);
  // The stale cell's method has no value and is named.
  EXPECT_NE(html.find("from another configuration): metro.bad."), std::string::npos);

  // The paper's rows of Table 1 on MS stand beside, as printed, never bold.
  int paper_rows = 0;
  for (const PaperTable& table :
       PaperTablesOf(ReadPaperTables(DefaultPaperValuesDir()), "table1")) {
    if (table.dataset != "MS") continue;
    for (const PaperRow& row : table.rows) {
      const PaperValue* fb = row.Find("F+B", "abs_rel");
      const PaperValue* f = row.Find("F", "abs_rel");
      ASSERT_TRUE(fb != nullptr) << row.Label();
      ++paper_rows;
      const std::string cell = fb->text + " / " + (f ? f->text : "-");
      EXPECT_NE(html.find(">" + cell + "</td>"), std::string::npos) << row.Label() << " " << cell;
    }
  }
  EXPECT_GT(paper_rows, 3);
  EXPECT_GE(Count(html, "(paper, real data)</td>"), paper_rows);
  EXPECT_GE(Count(html, "<td class=\"paper\""), paper_rows * 10);

  // Paired differences against the DnD row (paper_row DnD), one matrix per training seed; the
  // noisier baselines are significantly worse.
  EXPECT_EQ(Count(html, "Paired differences against DnD full on Metro, training seed"), 2);
  EXPECT_EQ(Count(html, "<table class=\"sortable\">"), 3);
  EXPECT_GE(Count(html, "<span class=\"worse\">"), 2 * 7);
  // Plots: 4 depth-bin panels, 1 scatter, 3 histograms (good, evil, the first dnd cell; the
  // stale cell has none).
  EXPECT_EQ(Count(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\""), 8);
  // The dataset's report has the grid and a page per frame, linked from the index.
  EXPECT_NE(html.find("<a href=\"metro/index.html\">Metro</a>"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "report" / "metro" / "frames" / "f3.html"));
  EXPECT_TRUE(fs::exists(dir / "report" / "metro" / "examples" / "f0_rgb.png") ||
              Count(ReadFileToString(dir / "report" / "metro" / "index.html"), "_rgb.png") > 0);
  EXPECT_TRUE(fs::exists(dir / "report" / "provenance.json"));
  EXPECT_NE(html.find("metro.good/RESULT.json sha256"), std::string::npos);
}

TEST(ExperimentReport, SweepCurvesWithThePapersRowsAndCrowdTables) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "experiment_report_sweep";
  double median_density = 0;
  const FakeRun run = MakeFakeRun(dir, [&](json* j, const fs::path& split_dir) {
    (*j)["paper_table"] = "orientation_noise";
    (*j)["methods"] = json::array({(*j)["methods"][0], (*j)["methods"][3]});  // good, dnd
    (*j)["sweep"] = json::parse(R"({"name": "rotation <x>", "x_label": "deg",
        "paper_parameter": "orientation_error_deg", "points": [
        {"name": "a", "x": 1, "sparse_variant": "va"}, {"name": "b", "x": 2, "sparse_variant": "vb"},
        {"name": "c", "x": 4}, {"name": "own", "label": "own"}]})");
    // The split's median crowd density: both sides of the crowd split have frames.
    std::vector<double> densities;
    for (const FrameRecord& frame : ReadSplit(split_dir).frames) {
      densities.push_back(frame.stats.crowd_density);
    }
    std::sort(densities.begin(), densities.end());
    median_density = densities[densities.size() / 2];
    (*j)["crowd_split"] = median_density;
  });
  ASSERT_GT(median_density, 0);
  ASSERT_EQ(run.spec.methods.size(), 8u);
  ExperimentReportOptions options;
  options.paper_values_dir = DefaultPaperValuesDir();
  options.frame_pages = false;
  WriteExperimentReport(run.dir, options, dir / "report");
  const std::string html = ReadFileToString(dir / "report" / "index.html");
  // Four curves (delta1 and RMSE, F+B and F), each with the two swept methods and the paper's
  // DnD row over its orientation errors; the sweep's name is escaped.
  EXPECT_EQ(Count(html, "against rotation &lt;x&gt;</text>"), 4) << html.substr(0, 2000);
  EXPECT_EQ(Count(html, "<polyline"), 4 * 3);
  EXPECT_EQ(Count(html, "<title>DnD (paper, real data)</title>"), 4);
  EXPECT_EQ(Count(html, "against rotation <x>"), 0);
  // Noise grows with x: the good method's RMSE line rises from x = 1 to x = 4 (3 markers).
  const EvaluationResult a = ReadResult(run.dir / "cells" / "metro.good-a" / "RESULT.json");
  const EvaluationResult c = ReadResult(run.dir / "cells" / "metro.good-c" / "RESULT.json");
  EXPECT_LT(a.regions[kRegionFB].mean.rmse_m, c.regions[kRegionFB].mean.rmse_m);
  // Crowd tables: the frames at or above the split and the rest, every method in each.
  EXPECT_NE(html.find("Crowded frames against the rest, Metro"), std::string::npos);
  const size_t dense = html.find("Frames with crowd density &gt;=");
  const size_t rest = html.find("The other frames (crowd density &lt;");
  ASSERT_NE(dense, std::string::npos);
  ASSERT_NE(rest, std::string::npos);
  const std::string dense_table = html.substr(dense, rest - dense);
  EXPECT_EQ(Count(dense_table, "<tr>") - 1, 8) << dense_table;
  // Its entries are the means over those frames alone.
  std::map<std::string, double> density;
  for (const FrameRecord& frame : ReadSplit(dir / "split").frames) {
    density[frame.id] = frame.stats.crowd_density;
  }
  double sum = 0;
  int n = 0;
  for (const ImageResult& image : a.images) {
    if (!image.in_average[kRegionFB] || density.at(image.frame_id) < median_density) continue;
    sum += image.metrics[kRegionFB].abs_rel;
    ++n;
  }
  ASSERT_GT(n, 0);
  ASSERT_LT(n, static_cast<int>(a.images.size()));
  EXPECT_NE(dense_table.find(FormatMetric(sum / n) + "</span> / "), std::string::npos)
      << FormatMetric(sum / n) << dense_table;
}

TEST(ExperimentReport, BadInputIsOneLineError) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "experiment_report_bad";
  fs::remove_all(dir);
  CreateDirectories(dir);
  try {
    WriteExperimentReport(dir, ExperimentReportOptions(), dir / "report");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.json: missing"), std::string::npos)
        << e.what();
  }
  const FakeRun run = MakeFakeRun(dir / "ok");
  ExperimentReportOptions options;
  options.reference = "nobody";
  EXPECT_THROW(WriteExperimentReport(run.dir, options, dir / "report"), Error);
  options.reference = "";
  options.num_examples = 99;
  EXPECT_THROW(options.Check(), Error);
  // Without paper values there are no paper rows.
  options.num_examples = 1;
  options.frame_pages = false;
  options.views_3d = false;  // --no-3d reaches the dataset reports' grids
  const ExperimentReportSummary summary = WriteExperimentReport(run.dir, options, dir / "report2");
  EXPECT_EQ(ReadFileToString(dir / "report2" / "index.html").find("(paper, real data)"),
            std::string::npos);
  ASSERT_FALSE(summary.dataset_reports.empty());
  for (const std::string& page : summary.dataset_reports) {
    EXPECT_NE(ReadFileToString(dir / "report2" / page).find("3D views: not written (--no-3d)."),
              std::string::npos)
        << page;
  }
}

}  // namespace
}  // namespace dnd
