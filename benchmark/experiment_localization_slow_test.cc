// `dnd experiment run localization --budget smoke` through the built binary: a small metro
// capture (16 frames x 2 cameras, 320x240; every fourth image time is a query), localized with
// colmap and pnp, every method on the known and the localized arm of each, and the recall rows.
// (417 s wall, 95 CPU-s, on the 2 shared cores at load ~18; cells of 15-32 s each.)
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "benchmark/experiment_localization.h"
#include "benchmark/experiment_spec.h"
#include "cli/dnd_process_testing.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json ReadJson(const fs::path& path) { return json::parse(ReadFileToString(path)); }

// Splits a CSV line whose quoted fields ("IP-Basic, localized pose") hold commas.
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

TEST(ExperimentLocalizationSmoke, EveryMethodOnBothArmsAndTheRecallRows) {
  const fs::path dir = fs::temp_directory_path() / "experiment_localization_smoke";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "out";
  const testing_dnd::RunResult run = testing_dnd::RunDnd(
      {"experiment", "run", "localization", "--out", out.string(), "--budget", "smoke"}, dir);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const json summary = ReadJson(out / "run_summary.json");
  EXPECT_TRUE(summary.at("failed").empty()) << summary.dump();

  // table.csv: every method at every arm, and one row per localization with its recall.
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("localization"));
  std::set<std::string> expected;
  for (const ExperimentMethod& method : spec.methods) expected.insert(method.name);
  ASSERT_EQ(expected.size(), 5u * 4u);  // 4 fills and DnD, at 4 arms
  expected.insert("localize.colmap");
  expected.insert("localize.pnp");
  const std::vector<std::string> lines = ReadLines(out / "table.csv");
  ASSERT_FALSE(lines.empty());
  const std::vector<std::string> header = CsvFields(lines[0]);
  std::map<std::string, size_t> column;
  for (size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  ASSERT_EQ(column.count("recall_kapture_0.25m_2deg"), 1u) << lines[0];
  std::set<std::string> methods;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string> fields = CsvFields(lines[i]);
    ASSERT_EQ(fields.size(), header.size()) << lines[i];
    const std::string method = fields.at(4);
    methods.insert(method);
    const std::string recall = fields.at(column.at("recall_kapture_0.25m_2deg"));
    if (method.rfind("localize.", 0) == 0) {
      const double value = std::stod(recall);
      EXPECT_GE(value, 0.0);
      EXPECT_LE(value, 1.0);
      // Image times 2, 6, 10 and 14 of 16, two cameras each.
      EXPECT_EQ(fields.at(column.at("queries")), "8") << lines[i];
    } else {
      EXPECT_TRUE(recall.empty()) << lines[i];
      EXPECT_FALSE(fields.at(column.at("FB_abs_rel")).empty()) << lines[i];
    }
  }
  EXPECT_EQ(methods, expected);
  EXPECT_NE(ReadFileToString(out / "table.md").find("Localization of the test frames"),
            std::string::npos);

  // The localized arm misses at least the failed queries, the fills and DnD the same ones; the
  // known arm (the same points, the known pose) misses no more.
  for (const char* localization : {"colmap", "pnp"}) {
    const json loc =
        ReadJson(out / "cells" / (std::string("localize.metro.s1.") + localization) / "loc" /
                 "summary.json");
    const auto counts = [&](const std::string& method, const std::string& arm) {
      const std::string suffix = method == "dnd_full" ? ".t1" : "";
      return ReadJson(out / "cells" /
                      ("metro.s1." + method + "-" + arm + "_" + localization + suffix) /
                      "RESULT.json")
          .at("counts");
    };
    const json fill = counts("ip_basic", "localized");
    const json dnd = counts("dnd_full", "localized");
    EXPECT_GE(fill.at("missing_predictions").get<int64_t>(), loc.at("failed").get<int64_t>())
        << localization;
    EXPECT_EQ(fill.at("missing_predictions"), dnd.at("missing_predictions")) << localization;
    EXPECT_EQ(fill.at("evaluated").get<int64_t>() + fill.at("missing_predictions").get<int64_t>(),
              8);
    EXPECT_LE(counts("ip_basic", "known").at("missing_predictions").get<int64_t>(),
              fill.at("missing_predictions").get<int64_t>())
        << localization;
  }

  // A rerun computes nothing.
  const testing_dnd::RunResult again = testing_dnd::RunDnd(
      {"experiment", "run", "localization", "--out", out.string(), "--budget", "smoke"}, dir);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_TRUE(ReadJson(out / "run_summary.json").at("computed").empty()) << again.out;
}

}  // namespace
}  // namespace dnd
