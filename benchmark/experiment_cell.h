// One cell of an experiment run: its record (`cell.json`) and config hash.
//
// DIR/cells/<cell>/cell.json (schema "dnd.experiment_cell", version 1), written last and
// atomically, so a cell folder without it is unfinished:
//   schema, schema_version  "dnd.experiment_cell", 1
//   cell          the cell's name
//   config_hash   SHA-256 of `config` as canonical JSON (sorted keys, no spaces)
//   config        everything that decides the cell's outputs: its kind, dataset, method,
//                 seeds, budget fields, the command lines with the output folder written as
//                 "{out}", and the output_id of every cell it depends on
//   commands      [[argument, ...], ...] the command lines as run (absolute paths)
//   output_id     random id of this computation: a recomputed cell gets a new one, so the
//                 cells that depend on it see the change
//   wall_s        seconds the commands took
//   created_utc, git_hash, version   when and by which build the cell was computed
//                 (informative; not part of the hash)
// DIR/cells/<cell>.lock is the cell's UnitLock (util/unit_lock.h): "pid host" of the process
// computing the cell.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dnd {

// What cell.json holds.
struct CellRecord {
  std::string cell;
  std::string config_hash;
  nlohmann::json config = nlohmann::json::object();
  std::vector<std::vector<std::string>> commands;
  std::string output_id;
  double wall_s = 0;
  std::string created_utc;
  std::string git_hash;
  std::string version;
};

// Returns the hex SHA-256 of `config` dumped as canonical JSON (sorted keys, no whitespace).
std::string ConfigHash(const nlohmann::json& config);

// Writes `dir/cell.json` atomically.
void WriteCellRecord(const std::filesystem::path& dir, const CellRecord& record);

// Reads `dir/cell.json`; returns nothing when it is missing or unreadable (an unfinished or
// foreign folder is recomputed, never trusted).
std::optional<CellRecord> ReadCellRecord(const std::filesystem::path& dir);

// Returns a new random id (32 hex digits) for CellRecord::output_id.
std::string NewOutputId();

}  // namespace dnd
