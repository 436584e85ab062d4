// The HTML evaluation report: the paper's table (F+B / F per cell), the conventions, per-region
// image counts, and colour-mapped examples (jet, grey where there is no value).
//
// Output folder layout:
//   index.html                 the page: tables, paired differences, plots, examples,
//                              conventions, provenance
//   audit.html                 the split's audit_gt.json / audit_sparse.json, when there
//   examples/<id>_<what>.png   rgb (person outlines in white), sparse, gt, one per method, and
//                              the abs-rel error map of each method
//   provenance.json
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/evaluate.h"

namespace dnd {

// One method on the report: its RESULT and where its predictions are (for the figures).
struct ReportMethod {
  std::filesystem::path result_path;
  // Prediction folder or stack; empty: no figure for this method.
  std::filesystem::path prediction_path;
};

// Options of WriteEvaluationReport().
struct EvaluationReportOptions {
  std::string title = "dnd evaluation";
  // Number of example frames (test frames with the most person pixels first).
  int num_examples = 3;
  // Free-form lines shown under the title (e.g. the demo's stage times).
  std::vector<std::string> notes;
  // Method the paired differences are taken against (empty: the first result).
  std::string reference;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Writes the report for `methods` evaluated on `split` into `out_dir`. Throws dnd::Error when a
// RESULT cannot be read or was made on another split (hash mismatch).
void WriteEvaluationReport(const Split& split, const std::vector<ReportMethod>& methods,
                           const EvaluationReportOptions& options,
                           const std::filesystem::path& out_dir);

}  // namespace dnd
