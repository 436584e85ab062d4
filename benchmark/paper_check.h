// `dnd experiment check-paper`: which metric definitions the paper's published numbers fit.
//
// A row's printed delta values and Abs Rel (and RMSE for one test) imply lower bounds on its
// other metrics, whatever the data were. Each candidate definition is tested against them:
//   RMSE log as {ln, log10, abs_log10} x {per-image mean, pooled}, where ln is
//     sqrt(mean((ln d - ln g)^2)), log10 the same in log10 and abs_log10 mean(|log10 d - log10 g|);
//   Sq Rel as over_gt (mean((d-g)^2 / g)) and over_gt_squared (mean((d-g)^2 / g^2)).
// With e = |ln(d / g)| and F_k the share of pixels between the delta thresholds (F_1 = d2 - d1,
// F_2 = d3 - d2, F_3 = 1 - d3), every pixel in band k has e >= k ln 1.25 and a relative error
// r = |d - g| / g >= 1 - 1.25^-k. Hence
//   pooled RMSE in ln            >= ln 1.25 * sqrt(F_1 + 4 F_2 + 9 F_3)
//   per-image mean RMSE in ln    >= ln 1.25 * (F_1 + 2 F_2 + 3 F_3)  (RMS >= mean per image)
//   mean |.| in ln, either way   >= ln 1.25 * (F_1 + 2 F_2 + 3 F_3)
// and the log10 forms are these / ln 10. For Sq Rel (A = Abs Rel, E = RMSE in m, the ground
// truth assumed within [g_min, g_max]):
//   over_gt_squared >= max(A^2, E^2 / g_max^2, sum_k F_k (1 - 1.25^-k)^2)
//   over_gt         >= max(A^2 g_min, E^2 / g_max, (A^2 g_min g_max + E^2) / (g_min + g_max),
//                          g_min sum_k F_k (1 - 1.25^-k)^2)
// (the third term is the Lagrange dual of minimising mean(r^2 g) given mean(r) and
// mean(r^2 g^2)). Every bound is convex in the per-image values, so it holds for per-image
// means as for pooled values. A definition fits a row when no bound exceeds the printed value;
// the bound uses the printed deltas at the top and A, E at the bottom of their rounding
// interval, the printed value at its top, so rounding never rejects a definition. Abs Rel is
// also checked against its delta bound, sum_k F_k (1 - 1.25^-k), as a consistency test.
#pragma once

#include <string>
#include <vector>

#include "benchmark/paper_values.h"

namespace dnd {

// Options of CheckPaperDefinitions().
struct PaperCheckOptions {
  // The ground-truth depth range assumed for the Sq Rel over_gt test, which needs a scale.
  double gt_min_m = 0.5;
  double gt_max_m = 100.0;

  // Throws dnd::Error naming the first bad option.
  void Check() const;
};

// One definition tested on one row and region.
struct DefinitionTest {
  // rmse_log | sq_rel | abs_rel.
  std::string metric;
  // "ln, per-image mean", "abs_log10, pooled", "over_gt", ...
  std::string definition;
  // The lower bound the row's other values imply, and the top of the printed value's interval.
  double bound = 0;
  double printed_upper = 0;
  // bound <= printed_upper.
  bool fits = true;
};

// The tests of one region of one row.
struct RowCheck {
  std::string table;    // "main paper, Table 1"
  std::string dataset;  // MS, Dept, ...
  std::string row;      // PaperRow::Label()
  std::string region;   // F+B, F
  std::vector<DefinitionTest> tests;
  // Printed deltas that decrease with the threshold (a typo in the paper), or empty.
  std::string inconsistency;

  // "main paper, Table 1, MS, DnD, F+B".
  std::string Label() const;
};

// How one definition fared over all rows.
struct DefinitionVerdict {
  std::string metric;
  std::string definition;
  int tested = 0;
  int fit = 0;
  // The row with the largest bound / printed ratio: the worst violation, or the closest call.
  std::string tightest_row;
  double tightest_bound = 0;
  double tightest_printed_upper = 0;
};

// Everything CheckPaperDefinitions() found.
struct PaperCheckResult {
  PaperCheckOptions options;
  int tables = 0;
  std::vector<RowCheck> rows;
  // One per definition, in the order RMSE log (6), Sq Rel (2), Abs Rel (1).
  std::vector<DefinitionVerdict> verdicts;
  // The largest ground-truth minimum (m, with options.gt_max_m) for which Sq Rel over_gt fits
  // every row, to 1 mm; 0 when none does, options.gt_max_m when every one does.
  double over_gt_max_gt_min_m = 0;
};

// The definition names tested for `metric` (rmse_log, sq_rel, abs_rel), in printed order.
const std::vector<std::string>& PaperCheckDefinitions(const std::string& metric);

// Tests every definition on one region of one row; regions without the needed printed values
// give no tests (an empty vector). Throws dnd::Error for bad options.
std::vector<DefinitionTest> CheckPaperRow(const PaperRow& row, const std::string& region,
                                          const PaperCheckOptions& options);

// Tests every row and region of `tables` and summarises each definition.
PaperCheckResult CheckPaperDefinitions(const std::vector<PaperTable>& tables,
                                       const PaperCheckOptions& options);

// Returns the definitions of `metric` that fit every row tested (none if no row was tested).
std::vector<std::string> FittingDefinitions(const PaperCheckResult& result,
                                            const std::string& metric);

// The report `dnd experiment check-paper` prints; `per_row` adds every row's tests.
std::string FormatPaperCheck(const PaperCheckResult& result, bool per_row);

}  // namespace dnd
