// `dnd report`: the HTML evaluation report from RESULT files.
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "reports/eval_report.h"
#ifdef DND_REPORT_EXPERIMENT
#include "benchmark/experiment_report.h"
#include "benchmark/paper_values.h"
#endif
#include "util/error.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

int RunReportCommand(const CommandArgs& args) {
  std::string split_dir, results, preds, out, title = "dnd evaluation", reference;
  int examples = 3, worst = 20, threads = 0;
  std::string grid_frames, experiment;
  bool no_frame_pages = false, no_3d = false;
  OptionParser parser(
      "dnd report (--experiment DIR | --split SPLIT --results A.json,B.json [--preds PA,PB]) "
      "--out REPORT",
      "Write an HTML report: the paper's table (F+B / F) with intervals, paired differences, "
      "plots, a qualitative grid, a page per frame, conventions and provenance. With "
      "--experiment, from the cells of a `dnd experiment run` folder: one table per protocol "
      "and dataset with the paper's values beside, and a report per dataset.");
  parser.AddString("split", &split_dir, "The split the results were evaluated on.");
  parser.AddString("results", &results, "Comma list of RESULT.json files (one row each).");
#ifdef DND_REPORT_EXPERIMENT
  std::string paper_values = DefaultPaperValuesDir().string();
  parser.AddString("experiment", &experiment,
                   "The --out folder of `dnd experiment run` (instead of --split/--results).");
  parser.AddString("paper-values", &paper_values,
                   "--experiment: folder of the paper's values shown beside (\"\": none).");
#endif
  parser.AddString("preds", &preds,
                   "Comma list of the matching prediction folders/stacks for the figures "
                   "(same order; empty entries for none).");
  parser.AddString("out", &out, "Output folder (index.html, examples/).", true);
  parser.AddString("title", &title, "Page title.");
  parser.AddInt("examples", &examples,
                "Rows of the qualitative grid (frames with the largest spread between methods).");
  parser.AddString("grid-frames", &grid_frames,
                   "File of frame ids for the grid instead (one per line, as the report's "
                   "qualitative_frames.txt).");
  parser.AddFlag("no-frame-pages", &no_frame_pages, "Skip the per-frame drill-down pages.");
  parser.AddFlag("no-3d", &no_3d,
                 "Skip the grid frames' point clouds (.vtp) and 3D views (VTK; rendered on "
                 "$DISPLAY, else on an Xvfb started for the report).");
  parser.AddInt("worst", &worst, "Worst frames per method linked from the index.");
  parser.AddInt("threads", &threads, "Threads over frames (0: all cores).");
  parser.AddString("reference", &reference,
                   "Method the paired differences are taken against (empty: the first result).");
  if (!parser.Parse(args)) return 0;
#ifdef DND_REPORT_EXPERIMENT
  if (!experiment.empty()) {
    Check(split_dir.empty() && results.empty() && preds.empty() && grid_frames.empty(),
          "report: --experiment excludes --split, --results, --preds and --grid-frames");
    ExperimentReportOptions options;
    options.title = title == "dnd evaluation" ? "" : title;
    options.reference = reference;
    options.paper_values_dir = paper_values;
    options.num_examples = examples;
    options.frame_pages = !no_frame_pages;
    options.views_3d = !no_3d;
    options.worst_frames = worst;
    options.threads = threads;
    const ExperimentReportSummary summary = WriteExperimentReport(experiment, options, out);
    std::printf("report: %s (%zu cells; %zu without a current result; %zu dataset reports)\n",
                (std::filesystem::path(out) / "index.html").string().c_str(), summary.cells,
                summary.missing.size(), summary.dataset_reports.size());
    return 0;
  }
#endif
#ifdef DND_REPORT_EXPERIMENT
  const char* alternative = " (or --experiment DIR)";
#else
  const char* alternative = "";
#endif
  Check(!split_dir.empty() && !results.empty(), "report: --split and --results are required",
        alternative);
  const std::vector<std::string> result_list = SplitAndTrim(results, ',');
  const std::vector<std::string> pred_list =
      preds.empty() ? std::vector<std::string>() : SplitAndTrim(preds, ',');
  if (!pred_list.empty() && pred_list.size() != result_list.size()) {
    Fail("--preds has ", pred_list.size(), " entries but --results has ", result_list.size());
  }
  std::vector<ReportMethod> methods;
  for (size_t i = 0; i < result_list.size(); ++i) {
    methods.push_back({result_list[i], pred_list.empty() ? "" : pred_list[i]});
  }
  EvaluationReportOptions options;
  options.title = title;
  options.num_examples = examples;
  options.reference = reference;
  options.grid_frames_file = grid_frames;
  options.frame_pages = !no_frame_pages;
  options.views_3d = !no_3d;
  options.worst_frames = worst;
  options.threads = threads;
  WriteEvaluationReport(ReadSplit(split_dir), methods, options, out);
  std::printf("report: %s\n", (std::filesystem::path(out) / "index.html").string().c_str());
  return 0;
}

}  // namespace dnd
