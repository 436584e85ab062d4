// The tables of an experiment run: Markdown, LaTeX (booktabs) and CSV.
//
// table.md / table.tex: one block per dataset, one row per method in the experiment's order,
// the columns of the experiment's `metrics` (the paper's order by default); each entry is
// "F+B / F" of the per-image means, "mean +- spread" where a row has several cells (seeds;
// spread = sample standard deviation); the best value of each column and region within a
// dataset block is bold. The paper's rows for the block's paper_dataset follow, marked
// "(paper, real data)". The caption states the experiment, budget and protocol. A dataset
// skipped for want of its inputs has no block, only a line in the note after the tables.
//
// table.csv: one row per method cell: experiment, budget, protocol, dataset, method, label,
// data_seed, train_seed, cell, then for each region FB, F, B and each metric of MetricFields()
// three columns <region>_<metric>, <region>_<metric>_ci_low, <region>_<metric>_ci_high (the
// bootstrap interval of RESULT.json), values with 17 significant digits, empty when undefined.
// An experiment with localizations also has their table and rows (experiment_localization.h).
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "benchmark/experiment_localization.h"
#include "benchmark/experiment_spec.h"
#include "metrics/eval_result.h"

namespace dnd {

// One published row of the paper: its F+B and F values by metric name, as printed ("0.20").
struct PaperTableRow {
  // The paper's dataset ("MS", "Dept") and row label ("DnD").
  std::string dataset;
  std::string method;
  std::map<std::string, std::string> fb;
  std::map<std::string, std::string> f;
  // The row's numeric parameters ("orientation_error_deg": 2), and the values as numbers
  // (region "F+B" or "F" -> metric -> value; "-" left out).
  std::map<std::string, double> parameters;
  std::map<std::string, std::map<std::string, double>> numbers;
};

// Returns the rows of every paper_values table of `experiment` in `paper_values_dir`
// (benchmark/paper_values.h); empty for an empty folder name or no such table.
std::vector<PaperTableRow> PaperRowsOfExperiment(const std::filesystem::path& paper_values_dir,
                                                 const std::string& experiment);

// One evaluated method cell.
struct TableCell {
  std::string cell;
  std::string dataset;
  std::string method;
  int64_t data_seed = 0;
  int64_t train_seed = 0;
  EvaluationResult result;
};

// What one set of tables shows.
struct TableInput {
  const ExperimentSpec* spec = nullptr;
  std::string budget;
  std::string protocol;
  std::vector<TableCell> cells;
  std::vector<PaperTableRow> paper;
  // Cells of the plan without a result (not run, failed): named in a note.
  std::vector<std::string> missing;
  // Datasets the plan left out, one line each (ExperimentPlan::skipped): named in a note.
  std::vector<std::string> skipped;
  // The finished localization cells (experiment_localization.h).
  std::vector<LocalizationRow> localization;
};

// One metric and region over a row's cells: the mean of the cells' per-image means, their
// sample standard deviation (NaN below two cells) and the number of finite values.
struct CellStatistic {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double spread = std::numeric_limits<double>::quiet_NaN();
  int count = 0;
};

// Summarizes `field` in `region` over `cells` (non-finite values are left out).
CellStatistic SummarizeCells(const std::vector<const TableCell*>& cells, int region,
                             const MetricField& field);

// Returns the field of MetricFields() named `name` ("abs_rel"); throws dnd::Error otherwise.
const MetricField& MetricFieldByName(const std::string& name);

// Returns the Markdown table.
std::string FormatExperimentMarkdown(const TableInput& input);

// Returns the LaTeX table (booktabs; needs \usepackage{booktabs}).
std::string FormatExperimentLatex(const TableInput& input);

// Returns the CSV (header and one row per cell).
std::string FormatExperimentCsv(const TableInput& input);

// Writes `stem`.md, .tex and .csv into `dir` atomically.
void WriteExperimentTables(const std::filesystem::path& dir, const std::string& stem,
                           const TableInput& input);

}  // namespace dnd
