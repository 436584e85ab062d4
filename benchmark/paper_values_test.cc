// Tests of the paper_values reader, on the shipped files and on broken copies.
#include "benchmark/paper_values.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(PaperValues, ParsesPrintedValues) {
  const PaperValue v = ParsePaperValue("0.084", "t");
  EXPECT_TRUE(v.printed());
  EXPECT_DOUBLE_EQ(v.value, 0.084);
  EXPECT_EQ(v.decimals, 3);
  EXPECT_DOUBLE_EQ(v.Lower(), 0.0835);
  EXPECT_DOUBLE_EQ(v.Upper(), 0.0845);
  const PaperValue one = ParsePaperValue("0.7", "t");
  EXPECT_EQ(one.decimals, 1);
  EXPECT_DOUBLE_EQ(one.Upper(), 0.75);
  EXPECT_DOUBLE_EQ(ParsePaperValue("0.0", "t").Lower(), 0.0);
  const PaperValue dash = ParsePaperValue("-", "t");
  EXPECT_FALSE(dash.printed());
  EXPECT_TRUE(std::isnan(dash.value));
  for (const char* bad : {"", ".5", "5.", "0,60", "1e-3", "-0.5", "0.6x", "nan"}) {
    EXPECT_THROW(ParsePaperValue(bad, "t"), Error) << bad;
  }
}

TEST(PaperValues, ShippedFilesReadAndHoldTheirTables) {
  const std::vector<PaperTable> tables = ReadPaperTables(DefaultPaperValuesDir());
  std::set<std::string> experiments;
  for (const PaperTable& table : tables) experiments.insert(table.experiment);
  EXPECT_EQ(experiments, (std::set<std::string>{"ablation", "localization", "nyu",
                                                "orientation_noise", "table1", "tum"}));
  const std::vector<PaperTable> table1 = PaperTablesOf(tables, "table1");
  ASSERT_EQ(table1.size(), 2u);
  EXPECT_EQ(table1[0].dataset, "Dept");  // files sorted by name: table1_dept, table1_ms
  EXPECT_EQ(table1[1].dataset, "MS");
  const PaperTable& ms = table1[1];
  EXPECT_EQ(ms.table, "main paper, Table 1");
  ASSERT_EQ(ms.rows.size(), 7u);
  const PaperRow& dnd = ms.rows.back();
  EXPECT_EQ(dnd.key, "dnd_full");
  EXPECT_EQ(dnd.scaling, "none");
  ASSERT_NE(dnd.Find("F+B", "rmse_log"), nullptr);
  EXPECT_EQ(dnd.Find("F+B", "rmse_log")->text, "0.084");
  EXPECT_EQ(dnd.Find("F", "delta3")->text, "0.856");
  EXPECT_EQ(dnd.Find("F+B", "silog"), nullptr);
  EXPECT_EQ(dnd.Find("B", "abs_rel"), nullptr);
  const PaperRow& completion = ms.rows[1];
  EXPECT_EQ(completion.stand_in, "completion");
  EXPECT_EQ(completion.Find("F+B", "sq_rel")->text, "0.7");
  EXPECT_FALSE(completion.Find("F", "rmse_log")->printed());
  EXPECT_EQ(ms.rows[2].scaling, "median");  // MiDaS
  const std::vector<PaperTable> tum = PaperTablesOf(tables, "tum");
  ASSERT_EQ(tum.size(), 1u);
  EXPECT_EQ(tum[0].regions, std::vector<std::string>{"F+B"});
  EXPECT_EQ(tum[0].metrics.front(), "rmse_m");
  EXPECT_EQ(tum[0].rows.back().Find("F+B", "delta1")->text, "0.751");
  const std::vector<PaperTable> noise = PaperTablesOf(tables, "orientation_noise");
  ASSERT_EQ(noise.size(), 1u);
  ASSERT_EQ(noise[0].rows.size(), 4u);
  EXPECT_DOUBLE_EQ(noise[0].rows[3].parameters.at("orientation_error_deg"), 10.0);
  // Every row of every table has every cell its table lists, in every region.
  int cells = 0;
  for (const PaperTable& table : tables) {
    for (const PaperRow& row : table.rows) {
      for (const std::string& region : table.regions) {
        for (const std::string& metric : table.metrics) {
          ASSERT_NE(row.Find(region, metric), nullptr) << table.file << " " << row.Label();
          ++cells;
        }
      }
    }
  }
  // 7 + 7 + 5 + 5 + 2 + 4 rows of 14 cells, 6 + 4 rows of 5 cells.
  EXPECT_EQ(cells, 30 * 14 + 10 * 5);
}

class PaperValuesErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(DND_BINARY_DIR) / "test_tmp" / "paper_values_errors";
    fs::remove_all(dir_);
    CreateDirectories(dir_);
  }
  // Writes a one-row table whose row `values` text is `values` and returns the error message.
  std::string ErrorOf(const std::string& values, const std::string& metrics = "[\"abs_rel\"]") {
    const fs::path file = dir_ / "t.json";
    WriteFileAtomic(file,
                    "{\"schema\": \"dnd.paper_values\", \"version\": 1, \"paper\": \"p\", "
                    "\"table\": \"T\", \"experiment\": \"e\", \"dataset\": \"MS\", "
                    "\"data\": \"real\", \"regions\": [\"F+B\"], \"metrics\": " +
                        metrics +
                        ", \"rows\": [{\"method\": \"M\", \"key\": \"m\", "
                        "\"scaling\": \"none\", \"values\": " +
                        values + "}]}");
    try {
      ReadPaperTable(file);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(PaperValuesErrors, NameTheFileRowAndCell) {
  EXPECT_EQ(ErrorOf("{\"F+B\": {\"abs_rel\": \"0.1\"}}"), "");
  EXPECT_NE(ErrorOf("{\"F+B\": {\"abs_rel\": \"0,1\"}}").find("row 1 (M) F+B abs_rel"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{\"F+B\": {\"abs_rel\": 0.1}}").find("as printed"), std::string::npos);
  EXPECT_NE(ErrorOf("{\"F\": {\"abs_rel\": \"0.1\"}}").find("region 'F'"), std::string::npos);
  EXPECT_NE(ErrorOf("{\"F+B\": {}}").find("F+B abs_rel is missing"), std::string::npos);
  EXPECT_NE(ErrorOf("{\"F+B\": {\"abs_rel\": \"0.1\", \"rmse_m\": \"1.0\"}}").find("'rmse_m'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{\"F+B\": {\"abs_rel\": \"0.1\"}}", "[\"rmse\"]").find("metric 'rmse'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{}").find("t.json"), std::string::npos);
  WriteFileAtomic(dir_ / "t.json", "{\"schema\": \"x\"}");
  EXPECT_THROW(ReadPaperTable(dir_ / "t.json"), Error);
  EXPECT_THROW(ReadPaperTables(dir_ / "missing"), Error);
}

}  // namespace
}  // namespace dnd
