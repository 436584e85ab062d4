// The parts of an experiment's report that only some experiments have: the curves of a sweep
// (experiment_spec.h's `sweep`) and the crowd-density split tables (`crowd_split`).
#pragma once

#include <string>
#include <vector>

#include "benchmark/experiment_table.h"
#include "core/split.h"
#include "metrics/eval_result.h"
#include "reports/html_report.h"

namespace dnd {

// Inline SVG line plots of one dataset's sweep: delta < 1.25 and RMSE (F+B and F) against the
// sweep's x, one line per swept method (mean over its cells), plus the paper's rows whose
// `paper_parameter` is x, one line per published method named "<method> (paper, real data)";
// empty when the experiment has no sweep or no point with an x has a result.
std::string SweepCurvesHtml(const TableInput& input, const ExperimentDataset& dataset);

// Adds two results tables (reports/report_tables.h) of `results` restricted to the frames whose
// crowd density is >= `threshold` and to the rest; means and bootstrap intervals are recomputed
// on each subset with the results' own bootstrap settings. Frames without a crowd density in
// `split` are left out of both and counted in a note.
void AddCrowdSplitTables(const std::vector<EvaluationResult>& results, const Split& split,
                         double threshold, HtmlReport* report);

}  // namespace dnd
