// The seed paper's published numbers (benchmark/experiments/paper_values/*.json), typed in from
// its LaTeX, one file per table and dataset. The format is documented field by field in
// benchmark/experiments/README.md; values are kept as the paper prints them ("0.60", "-").
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace dnd {

// One printed value of a paper table cell (one region of one metric).
struct PaperValue {
  // The text as printed: a decimal such as "0.084", or "-" where the paper prints a dash.
  std::string text;
  // The value (NaN for "-").
  double value = 0;
  // Digits after the decimal point as printed (3 for "0.084"; 0 for "-").
  int decimals = 0;

  // Returns true when the paper printed a number (not "-").
  bool printed() const { return text != "-"; }
  // Returns the interval of true values that print as `text` when rounded half away from zero:
  // value -+ 0.5 * 10^-decimals (clamped at 0 below).
  double Lower() const;
  double Upper() const;
};

// One row of a paper table.
struct PaperRow {
  // The method as printed, cleaned of LaTeX ("DnD (L_ph only)").
  std::string method;
  // Stable identifier of the method (fast_mvsnet, dnd_full, ...).
  std::string key;
  // The suite method standing in for it where the original cannot be run here (may be empty).
  std::string stand_in;
  // What distinguishes rows of the same method ("SfM", "2 deg", "single view"; may be empty).
  std::string variant;
  // none | median | not_stated: the scaling the paper applied to the prediction.
  std::string scaling;
  // Numeric row parameters ("orientation_error_deg": 2); may be empty.
  std::map<std::string, double> parameters;
  // region ("F+B", "F") -> metric (a RESULT.json field name: abs_rel, rmse_m, ...) -> value.
  std::map<std::string, std::map<std::string, PaperValue>> values;

  // Returns the value of `metric` in `region`, or null when the table has no such cell.
  const PaperValue* Find(const std::string& region, const std::string& metric) const;
  // Returns a label naming the row: "method" or "method [variant]".
  std::string Label() const;
};

// One paper_values file: the rows one table publishes for one dataset.
struct PaperTable {
  // The file it was read from.
  std::filesystem::path file;
  // The paper, and the table in it ("main paper, Table 1").
  std::string paper;
  std::string table;
  // The table's \label in the LaTeX source ("table: metric").
  std::string latex_label;
  // The `dnd experiment` that reproduces it (table1, ablation, tum, nyu, ...).
  std::string experiment;
  // MS | Dept | TUM | NYUv2.
  std::string dataset;
  // Always "real": the paper's numbers are on the real datasets, never on the generator's.
  std::string data;
  // The table's regions in printed order ("F+B", "F"); tables of one region use "F+B".
  std::vector<std::string> regions;
  // The table's metric columns in printed order, as RESULT.json field names.
  std::vector<std::string> metrics;
  // A short paraphrase of the table's caption.
  std::string caption;
  std::vector<PaperRow> rows;
};

// The metric names a paper_values file may use (RESULT.json's names of the paper's seven).
const std::vector<std::string>& PaperMetricNames();

// Parses one printed value ("0.60", "-"); throws dnd::Error naming `source` otherwise.
PaperValue ParsePaperValue(const std::string& text, const std::string& source);

// Reads and validates one paper_values file; throws dnd::Error naming the file and the row for
// a missing or mistyped field, an unknown region or metric, or a cell missing from a row.
PaperTable ReadPaperTable(const std::filesystem::path& path);

// Reads every *.json in `dir`, sorted by file name; throws dnd::Error for an empty folder.
std::vector<PaperTable> ReadPaperTables(const std::filesystem::path& dir);

// Returns the tables of `experiment` among `tables` (in their order).
std::vector<PaperTable> PaperTablesOf(const std::vector<PaperTable>& tables,
                                      const std::string& experiment);

// The paper_values folder of this source tree (benchmark/experiments/paper_values).
std::filesystem::path DefaultPaperValuesDir();

}  // namespace dnd
