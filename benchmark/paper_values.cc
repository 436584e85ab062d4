#include "benchmark/paper_values.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

double PaperValue::Lower() const {
  if (!printed()) return std::numeric_limits<double>::quiet_NaN();
  return std::max(0.0, value - 0.5 * std::pow(10.0, -decimals));
}

double PaperValue::Upper() const {
  if (!printed()) return std::numeric_limits<double>::quiet_NaN();
  return value + 0.5 * std::pow(10.0, -decimals);
}

const PaperValue* PaperRow::Find(const std::string& region, const std::string& metric) const {
  auto r = values.find(region);
  if (r == values.end()) return nullptr;
  auto m = r->second.find(metric);
  return m == r->second.end() ? nullptr : &m->second;
}

std::string PaperRow::Label() const {
  return variant.empty() ? method : method + " [" + variant + "]";
}

const std::vector<std::string>& PaperMetricNames() {
  static const std::vector<std::string> names = {"abs_rel", "sq_rel", "rmse_m", "rmse_log",
                                                 "delta1",  "delta2", "delta3"};
  return names;
}

PaperValue ParsePaperValue(const std::string& text, const std::string& source) {
  PaperValue v;
  v.text = text;
  if (text == "-") {
    v.value = std::numeric_limits<double>::quiet_NaN();
    return v;
  }
  // Digits, one '.', digits: as printed in the paper's tables.
  const size_t dot = text.find('.');
  bool ok = !text.empty() && dot != 0 && dot != std::string::npos && dot + 1 < text.size();
  for (size_t i = 0; ok && i < text.size(); ++i) {
    ok = i == dot || (text[i] >= '0' && text[i] <= '9');
  }
  if (!ok) Fail(source, ": value '", text, "' is not a decimal such as \"0.084\" or \"-\"");
  v.value = std::stod(text);
  v.decimals = static_cast<int>(text.size() - dot - 1);
  return v;
}

namespace {

std::string RequiredString(const nlohmann::json& j, const char* key, const std::string& source) {
  if (!j.contains(key)) Fail(source, ": field '", key, "' is missing");
  if (!j.at(key).is_string()) Fail(source, ": field '", key, "' must be a string");
  return j.at(key).get<std::string>();
}

std::string OptionalString(const nlohmann::json& j, const char* key, const std::string& source) {
  if (!j.contains(key)) return "";
  return RequiredString(j, key, source);
}

std::vector<std::string> RequiredStrings(const nlohmann::json& j, const char* key,
                                         const std::string& source) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).empty()) {
    Fail(source, ": field '", key, "' must be a non-empty array of strings");
  }
  std::vector<std::string> out;
  for (const nlohmann::json& e : j.at(key)) {
    if (!e.is_string()) Fail(source, ": field '", key, "' must be a non-empty array of strings");
    out.push_back(e.get<std::string>());
  }
  return out;
}

PaperRow ReadRow(const nlohmann::json& j, const PaperTable& table, const std::string& source) {
  if (!j.is_object()) Fail(source, ": must be an object");
  PaperRow row;
  row.method = RequiredString(j, "method", source);
  const std::string where = source + " (" + row.method + ")";
  row.key = RequiredString(j, "key", where);
  row.stand_in = OptionalString(j, "stand_in", where);
  row.variant = OptionalString(j, "variant", where);
  row.scaling = RequiredString(j, "scaling", where);
  if (row.scaling != "none" && row.scaling != "median" && row.scaling != "not_stated") {
    Fail(where, ": scaling '", row.scaling, "' is not none, median or not_stated");
  }
  if (j.contains("parameters")) {
    if (!j.at("parameters").is_object()) Fail(where, ": field 'parameters' must be an object");
    for (const auto& [name, value] : j.at("parameters").items()) {
      if (!value.is_number()) Fail(where, ": parameter '", name, "' must be a number");
      row.parameters[name] = value.get<double>();
    }
  }
  if (!j.contains("values") || !j.at("values").is_object()) {
    Fail(where, ": field 'values' must be an object of regions");
  }
  const nlohmann::json& values = j.at("values");
  for (const auto& [region, metrics] : values.items()) {
    if (std::find(table.regions.begin(), table.regions.end(), region) == table.regions.end()) {
      Fail(where, ": region '", region, "' is not in the table's regions");
    }
    if (!metrics.is_object()) Fail(where, ": values of region '", region, "' must be an object");
    for (const auto& [metric, text] : metrics.items()) {
      if (std::find(table.metrics.begin(), table.metrics.end(), metric) == table.metrics.end()) {
        Fail(where, ": metric '", metric, "' of region '", region,
             "' is not in the table's metrics");
      }
      if (!text.is_string()) {
        Fail(where, ": ", region, " ", metric, " must be a string as printed (\"0.60\", \"-\")");
      }
      row.values[region][metric] =
          ParsePaperValue(text.get<std::string>(), where + " " + region + " " + metric);
    }
  }
  for (const std::string& region : table.regions) {
    for (const std::string& metric : table.metrics) {
      if (row.Find(region, metric) == nullptr) {
        Fail(where, ": ", region, " ", metric, " is missing (write \"-\" where the paper does)");
      }
    }
  }
  return row;
}

}  // namespace

PaperTable ReadPaperTable(const fs::path& path) {
  const std::string source = path.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": not valid JSON: ", e.what());
  }
  if (!j.is_object()) Fail(source, ": must hold a JSON object");
  const std::string schema = RequiredString(j, "schema", source);
  if (schema != "dnd.paper_values") {
    Fail(source, ": schema is '", schema, "', expected 'dnd.paper_values'");
  }
  if (!j.contains("version") || !j.at("version").is_number_integer() || j.at("version") != 1) {
    Fail(source, ": field 'version' must be 1");
  }
  PaperTable table;
  table.file = path;
  table.paper = RequiredString(j, "paper", source);
  table.table = RequiredString(j, "table", source);
  table.latex_label = OptionalString(j, "latex_label", source);
  table.experiment = RequiredString(j, "experiment", source);
  table.dataset = RequiredString(j, "dataset", source);
  table.data = RequiredString(j, "data", source);
  if (table.data != "real") Fail(source, ": data is '", table.data, "', expected 'real'");
  table.caption = OptionalString(j, "caption", source);
  table.regions = RequiredStrings(j, "regions", source);
  for (const std::string& region : table.regions) {
    if (region != "F+B" && region != "F" && region != "B") {
      Fail(source, ": region '", region, "' is not F+B, F or B");
    }
  }
  table.metrics = RequiredStrings(j, "metrics", source);
  const std::vector<std::string>& known = PaperMetricNames();
  std::set<std::string> seen;
  for (const std::string& metric : table.metrics) {
    if (std::find(known.begin(), known.end(), metric) == known.end()) {
      Fail(source, ": metric '", metric, "' is not one of abs_rel, sq_rel, rmse_m, rmse_log, ",
           "delta1, delta2, delta3");
    }
    if (!seen.insert(metric).second) Fail(source, ": metric '", metric, "' is listed twice");
  }
  if (!j.contains("rows") || !j.at("rows").is_array() || j.at("rows").empty()) {
    Fail(source, ": field 'rows' must be a non-empty array");
  }
  const nlohmann::json& rows = j.at("rows");
  for (size_t i = 0; i < rows.size(); ++i) {
    table.rows.push_back(ReadRow(rows[i], table, source + ": row " + std::to_string(i + 1)));
  }
  return table;
}

std::vector<PaperTable> ReadPaperTables(const fs::path& dir) {
  if (!fs::is_directory(dir)) Fail(dir.string(), ": paper_values folder does not exist");
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json")
      files.push_back(entry.path());
  }
  if (files.empty()) Fail(dir.string(), ": holds no paper_values *.json");
  std::sort(files.begin(), files.end());
  std::vector<PaperTable> tables;
  for (const fs::path& file : files) tables.push_back(ReadPaperTable(file));
  return tables;
}

std::vector<PaperTable> PaperTablesOf(const std::vector<PaperTable>& tables,
                                      const std::string& experiment) {
  std::vector<PaperTable> out;
  for (const PaperTable& table : tables) {
    if (table.experiment == experiment) out.push_back(table);
  }
  return out;
}

fs::path DefaultPaperValuesDir() {
  return fs::path(DND_SOURCE_DIR) / "benchmark" / "experiments" / "paper_values";
}

}  // namespace dnd
