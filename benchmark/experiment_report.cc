#include "benchmark/experiment_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "benchmark/experiment_curves.h"
#include "benchmark/experiment_plan.h"
#include "benchmark/experiment_runner.h"
#include "benchmark/experiment_table.h"
#include "core/split.h"
#include "metrics/protocol.h"
#include "reports/eval_report.h"
#include "reports/html_report.h"
#include "reports/report_plots.h"
#include "reports/report_tables.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/sha256.h"
#include "util/string_util.h"
#include "util/version.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

void ExperimentReportOptions::Check() const {
  dnd::Check(num_examples >= 0 && num_examples <= 50, "report: --examples must be in [0, 50]");
  dnd::Check(worst_frames >= 0, "report: --worst must be >= 0");
  dnd::Check(threads >= 0, "report: --threads must be >= 0");
}

namespace {

constexpr int kRegions[2] = {kRegionFB, kRegionF};

std::string Interval(double low, double high) {
  return "[" + FormatMetric(low) + ", " + FormatMetric(high) + "]";
}

std::vector<const TableCell*> CellsOf(const TableInput& input, const std::string& dataset,
                                      const std::string& method) {
  std::vector<const TableCell*> cells;
  for (const TableCell& cell : input.cells) {
    if (cell.dataset == dataset && cell.method == method) cells.push_back(&cell);
  }
  return cells;
}

const TableCell* FindCell(const TableInput& input, const std::string& dataset, int64_t data_seed,
                          const std::string& method, int64_t train_seed) {
  for (const TableCell& cell : input.cells) {
    if (cell.dataset == dataset && cell.method == method && cell.data_seed == data_seed &&
        cell.train_seed == train_seed) {
      return &cell;
    }
  }
  return nullptr;
}

// The suite's rows of one dataset, then the paper's rows for its paper_dataset.
void AddDatasetTable(const TableInput& input, const ExperimentDataset& dataset,
                     HtmlReport* report) {
  const ExperimentSpec& spec = *input.spec;
  std::vector<std::string> header = {"method"};
  for (const std::string& metric : spec.metrics) {
    header.push_back(MetricFieldByName(metric).heading);
  }
  header.push_back("cells");
  header.push_back("images F+B / F");
  // [method][metric][region] and the best per [metric][region].
  std::vector<std::vector<std::array<CellStatistic, 2>>> stats(spec.methods.size());
  std::vector<std::array<double, 2>> best(spec.metrics.size(), {std::nan(""), std::nan("")});
  for (size_t k = 0; k < spec.methods.size(); ++k) {
    const std::vector<const TableCell*> cells = CellsOf(input, dataset.name, spec.methods[k].name);
    for (size_t m = 0; m < spec.metrics.size(); ++m) {
      const MetricField& field = MetricFieldByName(spec.metrics[m]);
      std::array<CellStatistic, 2> pair;
      for (int r = 0; r < 2; ++r) {
        pair[r] = SummarizeCells(cells, kRegions[r], field);
        const double v = pair[r].mean;
        if (std::isfinite(v) && (!std::isfinite(best[m][r]) ||
                                 (field.higher_is_better ? v > best[m][r] : v < best[m][r]))) {
          best[m][r] = v;
        }
      }
      stats[k].push_back(pair);
    }
  }
  std::vector<std::vector<HtmlCell>> rows;
  for (size_t k = 0; k < spec.methods.size(); ++k) {
    const std::vector<const TableCell*> cells = CellsOf(input, dataset.name, spec.methods[k].name);
    std::vector<HtmlCell> row = {TextCell(spec.methods[k].label)};
    for (size_t m = 0; m < spec.metrics.size(); ++m) {
      const MetricField& field = MetricFieldByName(spec.metrics[m]);
      HtmlCell cell;
      std::string line1, line2;
      for (int r = 0; r < 2; ++r) {
        const CellStatistic& s = stats[k][m][r];
        const std::string text = FormatMetric(s.mean);
        const bool is_best = std::isfinite(s.mean) && text == FormatMetric(best[m][r]);
        line1 += (r ? " / " : "") + (is_best ? "<span class=\"best\">" + text + "</span>" : text);
        std::string second = "-";
        if (cells.size() == 1) {
          const RegionSummary& summary = cells[0]->result.regions[kRegions[r]];
          second = Interval(summary.ci_low.*field.member, summary.ci_high.*field.member);
        } else if (std::isfinite(s.spread)) {
          second = "+- " + FormatMetric(s.spread) + " (" + std::to_string(s.count) + ")";
        }
        line2 += (r ? " / " : "") + second;
        cell.tooltip += std::string(r ? "; " : "") + RegionName(kRegions[r]) + " " + text +
                        (cells.size() == 1 ? ", 95 % interval " : ", spread over seeds ") + second;
      }
      for (const TableCell* c : cells) {
        cell.tooltip +=
            "; " + c->cell + ": " + FormatMetric(c->result.regions[kRegionFB].mean.*field.member);
      }
      cell.html = line1 + "<span class=\"ci\">" + line2 + "</span>";
      cell.sort_value = stats[k][m][0].mean;
      row.push_back(cell);
    }
    HtmlCell count = TextCell(std::to_string(cells.size()));
    count.sort_value = static_cast<double>(cells.size());
    row.push_back(count);
    row.push_back(TextCell(
        cells.empty() ? "-"
                      : std::to_string(cells[0]->result.regions[kRegionFB].num_images) + " / " +
                            std::to_string(cells[0]->result.regions[kRegionF].num_images)));
    rows.push_back(row);
  }
  for (const PaperTableRow& paper : input.paper) {
    if (dataset.paper_dataset.empty() || paper.dataset != dataset.paper_dataset) continue;
    std::vector<HtmlCell> row = {TextCell(paper.method + " (paper, real data)")};
    for (const std::string& metric : spec.metrics) {
      const auto fb = paper.fb.find(metric);
      const auto f = paper.f.find(metric);
      const std::string fb_text = fb != paper.fb.end() ? fb->second : "-";
      HtmlCell cell = TextCell(fb_text + " / " + (f != paper.f.end() ? f->second : "-"));
      const std::optional<double> value = ParseDouble(fb_text);
      if (value) cell.sort_value = *value;
      cell.tooltip = "published in the paper, on the real " + paper.dataset + " data";
      row.push_back(cell);
    }
    row.push_back(TextCell("paper"));
    row.push_back(TextCell("real data"));
    for (HtmlCell& cell : row) cell.css_class = "paper";
    rows.push_back(row);
  }
  report->AddSortableTable(header, rows);
}

// The method the paired differences are taken against (see ExperimentReportOptions).
const ExperimentMethod& ReferenceMethod(const ExperimentSpec& spec, const std::string& wanted) {
  if (!wanted.empty()) {
    for (const ExperimentMethod& method : spec.methods) {
      if (method.name == wanted || method.label == wanted) return method;
    }
    std::string names;
    for (const ExperimentMethod& method : spec.methods) {
      names += (names.empty() ? "" : ", ") + method.name;
    }
    Fail("report: --reference ", wanted, " is not a method of ", spec.name, " (", names, ")");
  }
  std::map<std::string, int> named;
  for (const ExperimentMethod& method : spec.methods) {
    if (!method.compare_to.empty()) ++named[method.compare_to];
  }
  const ExperimentMethod* best = nullptr;
  int most = 0;
  for (const ExperimentMethod& method : spec.methods) {
    const auto it = named.find(method.name);
    if (it != named.end() && it->second > most) {
      most = it->second;
      best = &method;
    }
  }
  if (best) return *best;
  for (const ExperimentMethod& method : spec.methods) {
    if (method.paper_row == "DnD") return method;
  }
  return spec.methods.front();
}

// One matrix per (dataset, data seed, reference training seed): every other method's cell of
// that data seed (the same training seed where it has one, else its first) against the
// reference's.
void AddComparisons(const TableInput& input, const ExperimentMethod& reference,
                    HtmlReport* report) {
  const ExperimentSpec& spec = *input.spec;
  for (const ExperimentDataset& dataset : spec.datasets) {
    for (int64_t data_seed : dataset.seeds) {
      for (int64_t train_seed : reference.seeds) {
        const TableCell* ref = FindCell(input, dataset.name, data_seed, reference.name, train_seed);
        std::string where = dataset.label;
        if (dataset.seeds.size() > 1) where += ", data seed " + std::to_string(data_seed);
        if (reference.seeds.size() > 1) where += ", training seed " + std::to_string(train_seed);
        if (ref == nullptr) {
          report->AddParagraph("No paired differences on " + where + ": the reference cell of " +
                               reference.label + " has no result.");
          continue;
        }
        std::vector<EvaluationResult> results = {ref->result};
        for (const ExperimentMethod& method : spec.methods) {
          if (method.name == reference.name) continue;
          const bool same =
              std::find(method.seeds.begin(), method.seeds.end(), train_seed) != method.seeds.end();
          const TableCell* cell = FindCell(input, dataset.name, data_seed, method.name,
                                           same ? train_seed : method.seeds.front());
          if (cell) results.push_back(cell->result);
        }
        if (results.size() < 2) continue;
        report->AddHeading("Paired differences against " + reference.label + " on " + where +
                           " (dnd compare: method - reference, F+B / F; green: better, red: "
                           "worse, 95 % paired bootstrap interval excludes 0)");
        AddComparisonMatrix(results, 0, report);
      }
    }
  }
}

// A path of the plan ("{out}/cells/...") in the run folder.
fs::path InRun(const std::string& planned, const fs::path& run_dir) {
  return ExpandCommand({planned}, "", run_dir.string()).front();
}

// The method cells of one dataset's first data seed, each method's first training seed.
std::vector<const PlannedCell*> FirstCellsOf(const ExperimentSpec& spec, const ExperimentPlan& plan,
                                             const ExperimentDataset& dataset) {
  std::vector<const PlannedCell*> cells;
  for (const ExperimentMethod& method : spec.methods) {
    const PlannedCell* cell = plan.Find(
        MethodCellName(spec, dataset, dataset.seeds.front(), method, method.seeds.front()));
    if (cell) cells.push_back(cell);
  }
  return cells;
}

std::string ReadSummaryLine(const fs::path& run_dir) {
  const fs::path path = run_dir / "run_summary.json";
  if (!fs::is_regular_file(path)) return "";
  try {
    const json j = json::parse(ReadFileToString(path));
    auto count = [&](const char* key) {
      return std::to_string(j.contains(key) ? j.at(key).size() : 0);
    };
    return "Last run (budget " + j.value("budget", std::string("?")) + "): " + count("computed") +
           " cells computed, " + count("reused") + " reused, " + count("failed") + " failed, " +
           count("blocked") + " blocked, " + count("not_selected") + " not selected.";
  } catch (const json::exception& e) {
    return path.string() + ": unreadable (" + e.what() + ")";
  }
}

}  // namespace

ExperimentReportSummary WriteExperimentReport(const fs::path& run_dir,
                                              const ExperimentReportOptions& options,
                                              const fs::path& out_dir) {
  options.Check();
  const ExperimentRunRecord run = ReadExperimentRunRecord(run_dir);
  const ExperimentSpec& spec = run.spec;
  const ExperimentPlan plan = PlanExperiment(spec, run.budget);
  const fs::path cells_dir = run_dir / "cells";
  const std::set<std::string> current = CurrentCells(plan, cells_dir);
  const std::vector<PaperTableRow> paper =
      PaperRowsOfExperiment(options.paper_values_dir, spec.paper_table);
  std::vector<TableInput> inputs;
  for (size_t p = 0; p < spec.protocols.size(); ++p) {
    inputs.push_back(CollectExperimentTable(spec, plan, cells_dir, p, current));
    inputs.back().paper = paper;
  }
  const ExperimentMethod& reference = ReferenceMethod(spec, options.reference);
  CreateDirectories(out_dir);
  ExperimentReportSummary summary;
  summary.cells = inputs[0].cells.size();
  summary.missing = inputs[0].missing;

  HtmlReport report(options.title.empty() ? spec.title : options.title);
  report.AddParagraph("Experiment " + spec.name + " (" + spec.path.filename().string() +
                      "), budget " + run.budget + ", from " + fs::absolute(run_dir).string() + ".");
  const std::string last_run = ReadSummaryLine(run_dir);
  if (!last_run.empty()) report.AddParagraph(last_run);
  report.AddHtml(
      std::string("<nav><a href=\"#results\">results</a><a href=\"#compare\">paired "
                  "differences</a>") +
      (spec.sweep.points.empty() ? "" : "<a href=\"#sweep\">sweep</a>") +
      "<a href=\"#plots\">plots</a><a href=\"#datasets\">per-dataset reports</a><a "
      "href=\"#conventions\">conventions</a><a href=\"#provenance\">provenance</a></nav>");
  report.AddHtml("<a id=\"results\"></a>");
  report.AddParagraph(
      "Each cell: F+B / F, per-image means; second line: the 95 % bootstrap interval of a single "
      "cell, or +- the sample standard deviation over seeds (n); best of the suite's rows in "
      "bold; click a heading to sort.");
  for (const TableInput& input : inputs) {
    for (const ExperimentDataset& dataset : spec.datasets) {
      report.AddHeading(dataset.label + ": protocol " + input.protocol + ", budget " + run.budget);
      report.AddHtml("<div class=\"scroll\">");
      AddDatasetTable(input, dataset, &report);
      report.AddHtml("</div>");
    }
  }
  if (!paper.empty()) {
    report.AddParagraph(
        "Rows marked (paper, real data) are the values the paper publishes for its real "
        "dataset (paper_values/ of " +
        spec.paper_table + "), as printed; the suite's rows are on the synthetic stand-ins.");
  }
  if (!summary.missing.empty()) {
    std::string names;
    for (const std::string& name : summary.missing) names += (names.empty() ? "" : ", ") + name;
    report.AddParagraph(
        "Cells without a current result (not run, failed, or from another "
        "configuration): " +
        names + ".");
  }
  if (!spec.sweep.points.empty()) {
    report.AddHtml("<a id=\"sweep\"></a>");
    for (const ExperimentDataset& dataset : spec.datasets) {
      const std::string curves = SweepCurvesHtml(inputs[0], dataset);
      report.AddHeading("Against " + spec.sweep.name + ", " + dataset.label + " (protocol " +
                        inputs[0].protocol + "; mean over each point's cells)");
      if (curves.empty()) {
        report.AddParagraph("No sweep point with an x value has a result.");
      } else {
        report.AddHtml(curves);
      }
    }
  }
  report.AddHtml("<a id=\"compare\"></a>");
  AddComparisons(inputs[0], reference, &report);

  report.AddHtml("<a id=\"plots\"></a>");
  std::vector<std::pair<std::string, fs::path>> dataset_reports;
  for (const ExperimentDataset& dataset : spec.datasets) {
    std::vector<ReportMethod> methods;
    std::vector<EvaluationResult> results;
    const std::vector<const PlannedCell*> cells = FirstCellsOf(spec, plan, dataset);
    for (const PlannedCell* cell : cells) {
      const fs::path result = cells_dir / cell->name / cell->result_files[0];
      if (current.count(cell->name) == 0 || !fs::is_regular_file(result)) continue;
      results.push_back(ReadResult(result));
      const fs::path pred = InRun(cell->prediction, run_dir);
      methods.push_back({result, fs::exists(pred) ? pred : fs::path()});
    }
    std::string where = dataset.label;
    if (dataset.seeds.size() > 1) where += ", data seed " + std::to_string(dataset.seeds.front());
    if (results.empty()) {
      report.AddParagraph("No plots for " + where + ": no method cell has a result.");
      continue;
    }
    const std::string bins = DepthBinPlotsHtml(results);
    if (!bins.empty()) {
      report.AddHeading("Error per ground-truth depth bin, " + where);
      report.AddHtml(bins);
    }
    report.AddHeading("Per-image Abs Rel (F+B), " + where);
    report.AddHtml(AbsRelHistogramsHtml(results));
    const fs::path split_dir = InRun(cells.front()->split, run_dir);
    if (!fs::is_regular_file(split_dir / "split.json")) {
      report.AddParagraph("No crowd-density plot or per-frame pages for " + where + ": " +
                          split_dir.string() + " has no split.json.");
      continue;
    }
    const Split split = ReadSplit(split_dir);
    report.AddHeading("Error against crowd density, " + where);
    report.AddHtml(CrowdDensityPlotHtml(results, split));
    if (std::isfinite(spec.crowd_split)) {
      report.AddHeading("Crowded frames against the rest, " + where);
      AddCrowdSplitTables(results, split, spec.crowd_split, &report);
    }
    // The dataset's own report: qualitative grid, worst frames, drill-down pages.
    const std::string name =
        dataset.name +
        (!dataset.preset.empty() ? ".s" + std::to_string(dataset.seeds.front()) : std::string());
    EvaluationReportOptions sub;
    sub.title = spec.name + ": " + where;
    sub.num_examples = options.num_examples;
    sub.frame_pages = options.frame_pages;
    sub.views_3d = options.views_3d;
    sub.worst_frames = options.worst_frames;
    sub.threads = options.threads;
    sub.reference = results.size() > 1 && std::any_of(results.begin(), results.end(),
                                                      [&](const EvaluationResult& r) {
                                                        return r.method == reference.label;
                                                      })
                        ? reference.label
                        : "";
    sub.notes = {"Part of the report of experiment " + spec.name + " (budget " + run.budget + ")."};
    WriteEvaluationReport(split, methods, sub, out_dir / name);
    dataset_reports.push_back({where, fs::path(name) / "index.html"});
    summary.dataset_reports.push_back((fs::path(name) / "index.html").string());
  }
  report.AddHtml("<a id=\"datasets\"></a>");
  report.AddHeading("Per-dataset reports (qualitative grid, worst frames, a page per frame)");
  std::string links = "<ul>";
  for (const auto& [where, path] : dataset_reports) {
    links += "<li><a href=\"" + HtmlReport::Escape(path.string()) + "\">" +
             HtmlReport::Escape(where) + "</a></li>";
  }
  report.AddHtml(links + "</ul>");

  report.AddHtml("<a id=\"conventions\"></a>");
  report.AddHeading("Conventions");
  for (const TableInput& input : inputs) {
    if (input.cells.empty()) continue;
    report.AddParagraph("Protocol " + input.protocol + ":");
    report.AddPreformatted(DescribeProtocol(input.cells.front().result.protocol));
  }
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputFile("experiment_json", run_dir / "experiment.json");
  std::string text = "report: " + provenance.command_line + "\ndnd " + DndVersion() + " (git " +
                     DndGitHash() + ")\nexperiment: " + spec.path.string() + " (budget " +
                     run.budget + ")\n";
  for (size_t p = 0; p < inputs.size(); ++p) {
    for (const TableCell& cell : inputs[p].cells) {
      const fs::path result = cells_dir / cell.cell / plan.Find(cell.cell)->result_files[p];
      provenance.AddInputFile(cell.cell + "/" + result.filename().string(), result);
      text += "\n" + cell.cell + "/" + result.filename().string() + " sha256 " +
              Sha256File(result).substr(0, 16) + "\n  evaluated by: " +
              cell.result.provenance.value("command_line", std::string("?")) + "\n";
    }
  }
  report.AddHtml("<a id=\"provenance\"></a>");
  report.AddHeading("Provenance");
  report.AddPreformatted(text);
  report.Write(out_dir / "index.html");
  provenance.WriteToDirectory(out_dir);
  return summary;
}

}  // namespace dnd
