#include "benchmark/experiment_localization.h"

#include <nlohmann/json.hpp>

#include <cstdio>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace {

using nlohmann::json;

// The bins' column suffixes, in the order of LocalizationRow::recall.
const std::vector<std::string>& BinNames() {
  static const std::vector<std::string> names = {
      "kapture_0.25m_2deg", "kapture_0.5m_5deg",  "kapture_5m_10deg",
      "naver_0.1m_1deg",    "naver_0.25m_2deg",   "naver_1m_5deg"};
  return names;
}

std::string Number(double value) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string Percent(double share) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f %%", 100 * share);
  return text;
}

}  // namespace

LocalizationRow ReadLocalizationRow(const std::filesystem::path& summary_json) {
  LocalizationRow row;
  try {
    const json j = json::parse(ReadFileToString(summary_json));
    row.method = j.at("method").get<std::string>();
    row.queries = j.at("queries").get<int64_t>();
    row.localized = j.at("localized").get<int64_t>();
    for (const char* key : {"recall_kapture", "recall_naver"}) {
      const json& bins = j.at(key);
      Check(bins.is_array() && bins.size() == 3, summary_json.string(), ": '", key,
            "' must hold 3 bins");
      for (const json& bin : bins) row.recall.push_back(bin.at("recall").get<double>());
    }
    row.median_rotation_error_deg = j.at("median_rotation_error_deg").get<double>();
    row.median_position_error_m = j.at("median_position_error_m").get<double>();
    row.seconds_per_query = j.value("seconds_per_query", 0.0);
  } catch (const json::exception& e) {
    Fail(summary_json.string(), ": not a dnd localize summary: ", e.what());
  }
  return row;
}

std::vector<std::string> LocalizationCsvColumns() {
  std::vector<std::string> columns = {"queries", "localized"};
  for (const std::string& bin : BinNames()) columns.push_back("recall_" + bin);
  for (const char* name :
       {"median_rotation_error_deg", "median_position_error_m", "seconds_per_query"}) {
    columns.push_back(name);
  }
  return columns;
}

std::vector<std::string> LocalizationCsvValues(const LocalizationRow& row) {
  std::vector<std::string> values = {std::to_string(row.queries), std::to_string(row.localized)};
  for (double recall : row.recall) values.push_back(Number(recall));
  values.push_back(Number(row.median_rotation_error_deg));
  values.push_back(Number(row.median_position_error_m));
  values.push_back(Number(row.seconds_per_query));
  return values;
}

std::string FormatLocalizationMarkdown(const std::vector<LocalizationRow>& rows) {
  if (rows.empty()) return "";
  std::string text =
      "\n### Localization of the test frames (dnd localize, LOC/summary.json)\n\n"
      "| Dataset | Localization | localized | (0.25 m, 2 deg) | (0.5 m, 5 deg) | (5 m, 10 deg) "
      "| NAVER (0.1 m, 1 deg) | NAVER (0.25 m, 2 deg) | NAVER (1 m, 5 deg) | median error | "
      "s / query |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LocalizationRow& row : rows) {
    char median[64], seconds[32];
    std::snprintf(median, sizeof(median), "%.3f deg, %.3f m", row.median_rotation_error_deg,
                  row.median_position_error_m);
    std::snprintf(seconds, sizeof(seconds), "%.2f", row.seconds_per_query);
    text += "| " + row.dataset + (row.data_seed != 0 ? " s" + std::to_string(row.data_seed) : "") +
            " | " + row.name + (row.method != row.name ? " (" + row.method + ")" : "") + " | " +
            std::to_string(row.localized) + " / " +
            std::to_string(row.queries) + " |";
    for (double recall : row.recall) text += " " + Percent(recall) + " |";
    text += " " + std::string(median) + " | " + seconds + " |\n";
  }
  return text;
}

}  // namespace dnd
