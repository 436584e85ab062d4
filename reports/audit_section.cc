#include "reports/audit_section.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <vector>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace {

std::string Percent(const nlohmann::json& bucket, const char* key) {
  if (!bucket.contains(key) || !bucket[key].is_number()) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f %%", 100.0 * bucket[key].get<double>());
  return buffer;
}

std::string Number(const nlohmann::json& bucket, const char* key, const char* format) {
  if (!bucket.contains(key) || !bucket[key].is_number()) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), format, bucket[key].get<double>());
  return buffer;
}

}  // namespace

bool AddAuditSection(const std::filesystem::path& path, HtmlReport* report) {
  if (!std::filesystem::exists(path)) return false;
  nlohmann::json audit;
  try {
    audit = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception&) {
    Fail(path.string(), ": not valid JSON");
  }
  Check(audit.is_object() && audit.contains("kind") && audit["kind"].is_string() &&
            audit.contains("buckets") && audit["buckets"].is_array(),
        path.string(), ": not an audit (expected kind and buckets, as `dnd audit` writes)");
  const std::string kind = audit["kind"].get<std::string>();
  report->AddHeading(std::string("Audit of the ") +
                     (kind == "gt" ? "ground truth" : "sparse input") +
                     " against the exact depth (dnd audit " + kind + ")");
  report->AddParagraph(
      "F = person pixels, B = the rest; relative error = (value - exact) / exact; frames: " +
      (audit.contains("frames") ? audit["frames"].dump() : std::string("?")) + ".");
  const std::vector<std::string> header = {"region",          "bin",         "coverage",
                                           "within 5 %",      "within 10 %", "> 10 % too far",
                                           "> 10 % too near", "median |rel|"};
  std::vector<std::vector<std::string>> rows;
  for (const nlohmann::json& bucket : audit["buckets"]) {
    if (!bucket.is_object() || !bucket.contains("covered") || !bucket["covered"].is_number() ||
        bucket["covered"].get<double>() <= 0) {
      continue;
    }
    const std::string bin_kind = bucket.value("bin_kind", std::string());
    const std::string bin = bucket.value("bin", std::string());
    rows.push_back(
        {bucket.value("region", std::string()),
         bin_kind == "all" ? "all" : bin_kind + " " + bin + (bin_kind == "depth" ? " m" : " m/s"),
         Percent(bucket, "coverage"), Percent(bucket, "within_5"), Percent(bucket, "within_10"),
         Percent(bucket, "far_10"), Percent(bucket, "near_10"),
         Number(bucket, "median_rel_abs", "%.4f")});
  }
  report->AddTable(header, rows);
  return true;
}

}  // namespace dnd
