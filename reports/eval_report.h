// The HTML evaluation report: the paper's table (F+B / F per cell), the conventions, per-region
// image counts, and colour-mapped examples (jet, grey where there is no value).
//
// Output folder layout:
//   index.html                 the page: tables, paired differences, plots, examples,
//                              conventions, provenance
//   audit.html                 the split's audit_gt.json / audit_sparse.json, when there
//   examples/<id>_<what>.png   the qualitative grid at full size: rgb (person outlines in
//                              white), sparse, gt, per method m<k> and its error map m<k>_err
//   examples/<id>_*.vtp, _m<k>_3d.png  the grid frames' point clouds and 3D views
//                              (reports/point_cloud_view.h)
//   qualitative_frames.txt     the grid's frames (reports/qualitative_grid.h)
//   frames/<id>.html, .jpg     a drill-down page and composite per frame (reports/frame_pages.h)
//   provenance.json
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/evaluate.h"
#include "reports/point_cloud_view.h"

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
  // Rows of the qualitative grid (frames with the largest spread between methods first).
  int num_examples = 3;
  // A file listing the grid's frame ids instead (one per line, as qualitative_frames.txt);
  // empty: the largest spread.
  std::string grid_frames_file;
  // Write a drill-down page per frame, and link each method's worst frames from the index.
  bool frame_pages = true;
  int worst_frames = 20;
  // Back-project the grid's frames to point clouds (.vtp) and render them in 3D (PNG).
  bool views_3d = true;
  PointCloudViewOptions view_3d_options;
  // Worker threads over frames (0: hardware concurrency).
  int threads = 0;
  // Free-form lines shown under the title (e.g. the demo's stage times).
  std::vector<std::string> notes;
  // Method the paired differences are taken against (empty: the first result).
  std::string reference;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Writes the report for `methods` evaluated on `split` into `out_dir`. Throws dnd::Error when a
// RESULT cannot be read or was made on another split (hash mismatch). Sets glibc's mmap and trim
// thresholds of the process to 32 and 256 MiB (the figures' maps then reuse heap pages).
void WriteEvaluationReport(const Split& split, const std::vector<ReportMethod>& methods,
                           const EvaluationReportOptions& options,
                           const std::filesystem::path& out_dir);

}  // namespace dnd
