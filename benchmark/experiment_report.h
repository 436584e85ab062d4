// The HTML report of an experiment run (`dnd report --experiment DIR`), from the run's cells
// (DIR/experiment.json, DIR/cells/<cell>/cell.json and RESULT*.json; experiment_runner.h).
//
// Output folder layout:
//   index.html        per protocol, one table per dataset in the paper's layout: each entry
//                     F+B / F of the per-image means; second line: the cell's 95 % bootstrap
//                     interval, or "+- spread (n)" (sample standard deviation) where a row has
//                     several seeds; best of the suite's rows bold; the paper's published values
//                     as rows marked "(paper, real data)"; columns sort on a click. Then the
//                     `dnd compare` matrix of every method against the reference per dataset
//                     and seed pair, the sweep's curves (experiment_curves.h), the plots per
//                     dataset (depth bins, crowd density, histograms; with crowd_split, the
//                     tables on the crowded frames and on the rest), the cells without a current
//                     result, conventions and provenance
//   <dataset>[.s<seed>]/  the evaluation report of the dataset's first data seed and each
//                     method's first training seed (reports/eval_report.h): qualitative grid,
//                     worst frames, one drill-down page per frame; written when the split and the
//                     predictions are still in the cells
//   provenance.json
// A cell counts when its cell.json is current (what a rerun would reuse); the others are named.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// Options of WriteExperimentReport().
struct ExperimentReportOptions {
  // Page title (empty: the experiment's title).
  std::string title;
  // Method (name or label) the paired differences are taken against; empty: the method most
  // others name in compare_to, else the one with paper_row "DnD", else the first.
  std::string reference;
  // The paper_values folder (empty: no paper rows).
  std::filesystem::path paper_values_dir;
  // Rows of each dataset's qualitative grid, drill-down pages, worst frames linked, threads.
  int num_examples = 3;
  bool frame_pages = true;
  int worst_frames = 20;
  int threads = 0;
  // True: each dataset report's grid frames get point clouds (.vtp) and 3D views (--no-3d:
  // false).
  bool views_3d = true;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// What WriteExperimentReport() wrote.
struct ExperimentReportSummary {
  // Method cells in the tables (first protocol) and those without a current result.
  size_t cells = 0;
  std::vector<std::string> missing;
  // The per-dataset evaluation reports, relative to the output folder ("metro.s1/index.html";
  // no seed for datasets of kind split).
  std::vector<std::string> dataset_reports;
};

// Writes the report of the experiment run in `run_dir` into `out_dir`. Throws dnd::Error
// naming the file when run_dir holds no experiment run (DIR/experiment.json) or a RESULT file
// cannot be read.
ExperimentReportSummary WriteExperimentReport(const std::filesystem::path& run_dir,
                                              const ExperimentReportOptions& options,
                                              const std::filesystem::path& out_dir);

}  // namespace dnd
