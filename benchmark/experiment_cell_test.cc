#include "benchmark/experiment_cell.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TestDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("experiment_cell_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(ExperimentCell, ConfigHashIsCanonicalAndSensitive) {
  const nlohmann::json a = nlohmann::json::parse(R"({"b": 1, "a": [1, 2], "c": {"y": 1, "x": 2}})");
  const nlohmann::json b = nlohmann::json::parse(R"({"c": {"x": 2, "y": 1}, "a": [1, 2], "b": 1})");
  EXPECT_EQ(ConfigHash(a), ConfigHash(b));
  EXPECT_EQ(ConfigHash(a).size(), 64u);
  nlohmann::json changed = a;
  changed["c"]["x"] = 3;
  EXPECT_NE(ConfigHash(a), ConfigHash(changed));
  nlohmann::json reordered = a;
  reordered["a"] = {2, 1};  // array order matters (command lines)
  EXPECT_NE(ConfigHash(a), ConfigHash(reordered));
}

TEST(ExperimentCell, RecordRoundTripsAndBadRecordsAreIgnored) {
  const fs::path dir = TestDir("record");
  CellRecord record;
  record.cell = "metro.s1.nearest";
  record.config = {{"kind", "method"}};
  record.config_hash = ConfigHash(record.config);
  record.commands = {{"/bin/dnd", "baseline", "--method", "nearest"}};
  record.output_id = NewOutputId();
  record.wall_s = 1.5;
  WriteCellRecord(dir, record);
  const std::optional<CellRecord> read = ReadCellRecord(dir);
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->cell, record.cell);
  EXPECT_EQ(read->config_hash, record.config_hash);
  EXPECT_EQ(read->commands, record.commands);
  EXPECT_EQ(read->output_id, record.output_id);
  EXPECT_EQ(read->output_id.size(), 32u);
  EXPECT_NE(NewOutputId(), record.output_id);
  WriteFileAtomic(dir / "cell.json", "{\"schema\": \"dnd.experiment_cell\", \"cell\": ");
  EXPECT_FALSE(ReadCellRecord(dir).has_value());
  EXPECT_FALSE(ReadCellRecord(dir / "missing").has_value());
}

}  // namespace
}  // namespace dnd
