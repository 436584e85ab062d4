// `dnd experiment check-paper`: which metric definitions the paper's published numbers fit.
#include <cstdio>
#include <string>
#include <vector>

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

}  // namespace dnd
