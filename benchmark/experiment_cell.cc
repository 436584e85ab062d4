#include "benchmark/experiment_cell.h"

#include <ctime>
#include <random>

#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ConfigHash(const json& config) { return Sha256Hex(config.dump()); }

void WriteCellRecord(const fs::path& dir, const CellRecord& record) {
  json j;
  j["schema"] = "dnd.experiment_cell";
  j["schema_version"] = 1;
  j["cell"] = record.cell;
  j["config_hash"] = record.config_hash;
  j["config"] = record.config;
  j["commands"] = record.commands;
  j["output_id"] = record.output_id;
  j["wall_s"] = record.wall_s;
  j["created_utc"] = record.created_utc;
  j["git_hash"] = record.git_hash;
  j["version"] = record.version;
  WriteFileAtomic(dir / "cell.json", j.dump(2) + "\n");
}

std::optional<CellRecord> ReadCellRecord(const fs::path& dir) {
  const fs::path path = dir / "cell.json";
  if (!fs::is_regular_file(path)) return std::nullopt;
  try {
    const json j = json::parse(ReadFileToString(path));
    if (j.value("schema", "") != "dnd.experiment_cell") return std::nullopt;
    CellRecord record;
    record.cell = j.at("cell").get<std::string>();
    record.config_hash = j.at("config_hash").get<std::string>();
    record.config = j.at("config");
    record.commands = j.at("commands").get<std::vector<std::vector<std::string>>>();
    record.output_id = j.at("output_id").get<std::string>();
    record.wall_s = j.value("wall_s", 0.0);
    record.created_utc = j.value("created_utc", "");
    record.git_hash = j.value("git_hash", "");
    record.version = j.value("version", "");
    return record;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::string NewOutputId() {
  std::random_device device;
  std::string id;
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) id.push_back(hex[device() % 16]);
  return id;
}

}  // namespace dnd
