// The localization table of an experiment run: one row per `localize.<...>` cell, from its
// loc/summary.json (ingest/localize/localization_scoring.h).
//
// table.md: "Localization of the test frames" after the method blocks: dataset, localization
// (the cell's name in the experiment file and its method), queries, localized, recall in the
// kapture-localization bins (0.25 m, 2 deg), (0.5 m, 5 deg), (5 m, 10 deg) and the NAVER LABS
// indoor bins (0.1 m, 1 deg), (0.25 m, 2 deg), (1 m, 5 deg), median errors, seconds per query.
// table.csv: when an experiment has localizations, LocalizationCsvColumns() are appended to the
// header (empty on the method rows), and each localization is a row of its own with method
// "localize.<name>" and empty metric columns.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// One localization cell's scores.
struct LocalizationRow {
  std::string cell;
  std::string dataset;
  // The localization's name in the experiment file and its method (colmap | pnp).
  std::string name;
  std::string method;
  int64_t data_seed = 0;
  int64_t queries = 0;
  int64_t localized = 0;
  // kapture bins then NAVER LABS bins (3 each), shares in [0, 1].
  std::vector<double> recall;
  double median_rotation_error_deg = 0;
  double median_position_error_m = 0;
  double seconds_per_query = 0;
};

// Reads `summary_json` (LOC/summary.json) into a row; throws dnd::Error naming the file when a
// field is missing.
LocalizationRow ReadLocalizationRow(const std::filesystem::path& summary_json);

// Returns the names of the columns appended to table.csv ("queries", ..., "recall_0.25m_2deg").
std::vector<std::string> LocalizationCsvColumns();

// Returns the values of those columns for `row` (17 significant digits).
std::vector<std::string> LocalizationCsvValues(const LocalizationRow& row);

// Returns the Markdown table of `rows` (empty string for none).
std::string FormatLocalizationMarkdown(const std::vector<LocalizationRow>& rows);

}  // namespace dnd
