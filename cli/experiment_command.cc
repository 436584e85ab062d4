// `dnd experiment check-paper`: which metric definitions the paper's published numbers fit.
// `dnd experiment run`: an experiment file's cells as dnd subprocesses, then its tables.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "benchmark/experiment_plan.h"
#include "benchmark/experiment_runner.h"
#include "benchmark/experiment_spec.h"
#include "benchmark/paper_check.h"
#include "benchmark/paper_values.h"
#include "cli/commands.h"
#include "util/error.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

int RunExperimentCheckPaperCommand(const CommandArgs& args) {
  std::string dir = DefaultPaperValuesDir().string();
  std::string range = "0.5,100";
  bool per_row = false;
  OptionParser parser(
      "dnd experiment check-paper [--paper-values DIR] [--gt-range-m MIN,MAX] [--per-row]",
      "For every published row in paper_values, test the lower bounds its deltas, Abs Rel and "
      "RMSE imply against RMSE log as {ln, log10, abs_log10} x {per-image mean, pooled} and "
      "Sq Rel as {over_gt, over_gt_squared}; print which definitions fit every row (the "
      "dnd_paper protocol uses them).");
  parser.AddString("paper-values", &dir, "Folder of paper_values *.json.");
  parser.AddString("gt-range-m", &range,
                   "Ground-truth depth range (m) assumed by the Sq Rel over_gt test, MIN,MAX.");
  parser.AddFlag("per-row", &per_row, "Also print every row's bounds.");
  if (!parser.Parse(args)) return 0;
  const std::vector<std::string> parts = SplitAndTrim(range, ',');
  PaperCheckOptions options;
  const std::optional<double> lo = parts.size() == 2 ? ParseDouble(parts[0]) : std::nullopt;
  const std::optional<double> hi = parts.size() == 2 ? ParseDouble(parts[1]) : std::nullopt;
  Check(lo.has_value() && hi.has_value(), "--gt-range-m must be MIN,MAX in metres, got '", range,
        "'");
  options.gt_min_m = *lo;
  options.gt_max_m = *hi;
  options.Check();
  const PaperCheckResult result = CheckPaperDefinitions(ReadPaperTables(dir), options);
  std::printf("%s", FormatPaperCheck(result, per_row).c_str());
  return 0;
}

namespace fs = std::filesystem;

int RunExperimentRunCommand(const CommandArgs& args) {
  std::string experiment, out, budget = "smoke", only, force, data;
  std::string paper_values = DefaultPaperValuesDir().string();
  bool list = false;
  OptionParser parser(
      "dnd experiment run NAME|FILE --out DIR [--budget smoke|quick|full] [--only CELL,...] "
      "[--force CELL,...]",
      "Run an experiment of benchmark/experiments/ (or a FILE in that format): every (dataset, "
      "method, seed) cell as dnd subprocesses into DIR/cells/<cell>/, skipping cells whose "
      "cell.json matches, then DIR/table.md, table.tex and table.csv. Shipped: " +
          [] {
            std::string names;
            for (const std::string& name : ShippedExperimentNames()) {
              names += (names.empty() ? "" : ", ") + name;
            }
            return names;
          }() +
          ".");
  parser.AddPositional("EXPERIMENT", &experiment, "Experiment name or file.", true);
  parser.AddString("out", &out, "Output folder (cells/, tables); a rerun reuses it.", true);
  parser.AddChoice("budget", &budget, {"smoke", "quick", "full"},
                   "Data size and training length (smoke: minutes, quick: <= 60 min on 2 cores, "
                   "full: the paper's schedule).");
  parser.AddString("only", &only,
                   "Comma list of cell names or globs: run only these (and what they need).");
  parser.AddString("force", &force, "Comma list of cell names or globs to recompute anyway.");
  parser.AddString("paper-values", &paper_values,
                   "Folder of the paper's values shown beside the rows (\"\": none).");
  parser.AddString("data", &data,
                   "Comma list of DATASET.KEY=PATH: input paths of the experiment's datasets "
                   "(e.g. nyu.labelled=nyu_depth_v2_labeled.mat, tum_walking_xyz.path=DIR); a "
                   "dataset without its inputs is skipped with a message.");
  parser.AddFlag("list", &list, "Print the cells and their commands; run nothing.");
  if (!parser.Parse(args)) return 0;
  const ExperimentSpec spec =
      ReadExperimentSpec(ResolveExperimentFile(experiment), ParseDataPaths(data));
  const ExperimentPlan plan = PlanExperiment(spec, budget);
  for (const std::string& line : plan.skipped) {
    std::printf("%s: skipped dataset %s\n", spec.name.c_str(), line.c_str());
  }
  if (list) {
    for (const PlannedCell& cell : plan.cells) {
      std::printf("%s (%s)\n", cell.name.c_str(), cell.kind.c_str());
      for (const std::vector<std::string>& command : cell.commands) {
        std::string line;
        for (const std::string& arg : ExpandCommand(command, "dnd", out)) line += " " + arg;
        std::printf("   %s\n", line.c_str());
      }
    }
    return 0;
  }
  ExperimentRunOptions options;
  options.out = out;
  options.dnd_binary = fs::read_symlink("/proc/self/exe");
  options.paper_values_dir = paper_values;
  if (!only.empty()) options.only = SplitAndTrim(only, ',');
  if (!force.empty()) options.force = SplitAndTrim(force, ',');
  if (plan.cells.empty()) {
    std::printf("%s: skipped (no dataset has its inputs)\n", spec.name.c_str());
  }
  const ExperimentRunSummary summary = RunExperiment(spec, plan, options);
  std::printf(
      "\n%s (budget %s): %zu cells computed, %zu reused, %zu failed, %zu blocked, %zu not "
      "selected; %.0f s\ntables: %s\n",
      spec.name.c_str(), budget.c_str(), summary.computed.size(), summary.reused.size(),
      summary.failed.size(), summary.blocked.size(), summary.not_selected.size(), summary.wall_s,
      (fs::absolute(out) / "table.md").c_str());
  return summary.failed.empty() && summary.blocked.empty() ? 0 : 1;
}

}  // namespace dnd
