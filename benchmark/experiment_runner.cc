#include "benchmark/experiment_runner.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <set>

#include "benchmark/child_process.h"
#include "benchmark/experiment_cell.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/unit_lock.h"
#include "util/version.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ISO-8601 UTC time of now, for cell.json.
std::string UtcNowText() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string Join(const std::vector<std::string>& args) {
  std::string text;
  for (const std::string& arg : args) {
    const bool quote = arg.empty() || arg.find_first_of(" \t\"'") != std::string::npos;
    text += (text.empty() ? "" : " ") + (quote ? "'" + arg + "'" : arg);
  }
  return text;
}

bool MatchesAny(const std::vector<std::string>& patterns, const std::string& name) {
  for (const std::string& pattern : patterns) {
    if (CellMatches(pattern, name)) return true;
  }
  return false;
}

// The cells --only selects, with everything they depend on.
std::set<std::string> SelectedCells(const ExperimentPlan& plan,
                                    const std::vector<std::string>& only) {
  std::set<std::string> selected;
  for (const PlannedCell& cell : plan.cells) {
    if (only.empty() || MatchesAny(only, cell.name)) selected.insert(cell.name);
  }
  // Dependencies come earlier in the plan: walk backwards once.
  for (auto it = plan.cells.rbegin(); it != plan.cells.rend(); ++it) {
    if (selected.count(it->name) == 0) continue;
    for (const std::string& dependency : it->dependencies) selected.insert(dependency);
  }
  return selected;
}

void ClearCellFolder(const fs::path& dir) {
  std::error_code error;
  fs::remove_all(dir, error);
  Check(!error, dir.string(), ": cannot clear the cell folder: ", error.message());
  CreateDirectories(dir);
}

json SummaryToJson(const ExperimentRunSummary& s, const std::string& budget) {
  json j;
  j["budget"] = budget;
  j["computed"] = s.computed;
  j["reused"] = s.reused;
  j["failed"] = s.failed;
  j["blocked"] = s.blocked;
  j["not_selected"] = s.not_selected;
  j["wall_s"] = s.wall_s;
  return j;
}

}  // namespace

void ExperimentRunOptions::Check() const {
  dnd::Check(!out.empty(), "--out is required");
  dnd::Check(fs::is_regular_file(dnd_binary), dnd_binary.string(), ": the dnd binary is missing");
}

std::optional<json> CellConfigWithInputs(const PlannedCell& cell,
                                         const std::map<std::string, std::string>& output_ids) {
  json config = cell.config;
  for (const std::string& dependency : cell.dependencies) {
    const auto it = output_ids.find(dependency);
    if (it == output_ids.end()) return std::nullopt;
    config["inputs"][dependency] = it->second;
  }
  return config;
}

std::set<std::string> CurrentCells(const ExperimentPlan& plan, const fs::path& cells_dir) {
  std::set<std::string> current;
  std::map<std::string, std::string> output_ids;
  for (const PlannedCell& cell : plan.cells) {
    const std::optional<CellRecord> record = ReadCellRecord(cells_dir / cell.name);
    const std::optional<json> config = CellConfigWithInputs(cell, output_ids);
    if (!record || !config || record->config_hash != ConfigHash(*config)) continue;
    current.insert(cell.name);
    output_ids[cell.name] = record->output_id;
  }
  return current;
}

TableInput CollectExperimentTable(const ExperimentSpec& spec, const ExperimentPlan& plan,
                                  const fs::path& cells_dir, size_t protocol,
                                  const std::set<std::string>& done) {
  Check(protocol < spec.protocols.size(), spec.name, ": no protocol ", protocol);
  TableInput input;
  input.spec = &spec;
  input.budget = plan.budget;
  input.protocol = spec.protocols[protocol];
  input.skipped = plan.skipped;
  for (const PlannedCell& cell : plan.cells) {
    if (cell.kind == "localize") {
      const fs::path summary = cells_dir / cell.name / "loc" / "summary.json";
      if (done.count(cell.name) == 0 || !fs::is_regular_file(summary)) {
        input.missing.push_back(cell.name);
        continue;
      }
      LocalizationRow row = ReadLocalizationRow(summary);
      row.cell = cell.name;
      row.dataset = cell.dataset;
      row.name = cell.method;
      row.data_seed = cell.data_seed;
      input.localization.push_back(std::move(row));
      continue;
    }
    if (cell.kind != "method") continue;
    const fs::path result = cells_dir / cell.name / cell.result_files[protocol];
    if (done.count(cell.name) == 0 || !fs::is_regular_file(result)) {
      input.missing.push_back(cell.name);
      continue;
    }
    TableCell table_cell;
    table_cell.cell = cell.name;
    table_cell.dataset = cell.dataset;
    table_cell.method = cell.method;
    table_cell.data_seed = cell.data_seed;
    table_cell.train_seed = cell.train_seed;
    table_cell.result = ReadResult(result);
    input.cells.push_back(std::move(table_cell));
  }
  return input;
}

ExperimentRunRecord ReadExperimentRunRecord(const fs::path& dir) {
  const fs::path path = dir / "experiment.json";
  Check(fs::is_regular_file(path), path.string(),
        ": missing (not the --out folder of dnd experiment run)");
  json j;
  try {
    j = json::parse(ReadFileToString(path));
  } catch (const json::parse_error& e) {
    Fail(path.string(), ": not valid JSON: ", e.what());
  }
  Check(j.is_object() && j.contains("file") && j.at("file").is_string() && j.contains("budget") &&
            j.at("budget").is_string() && j.contains("experiment"),
        path.string(), ": needs 'file', 'budget' and 'experiment'");
  const fs::path file = j.at("file").get<std::string>();
  ExperimentRunRecord record;
  record.spec =
      ParseExperimentSpec(j.at("experiment"), path.string() + ": experiment", file.parent_path());
  record.spec.path = file;
  record.budget = j.at("budget").get<std::string>();
  return record;
}

bool CellMatches(const std::string& pattern, const std::string& name) {
  return pattern == name || fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
}

int RunSubprocess(const std::vector<std::string>& argv, const fs::path& log) {
  return RunChildProcess(argv, log).exit_code;
}

ExperimentRunSummary RunExperiment(const ExperimentSpec& spec, const ExperimentPlan& plan,
                                   const ExperimentRunOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const fs::path out = fs::absolute(options.out).lexically_normal();
  const fs::path cells_dir = out / "cells";
  CreateDirectories(cells_dir);
  {
    const json record =
        spec.source.is_null() ? json::parse(ReadFileToString(spec.path)) : spec.source;
    json experiment;
    experiment["file"] = spec.path.string();
    experiment["budget"] = plan.budget;
    experiment["experiment"] = record;
    WriteFileAtomic(out / "experiment.json", experiment.dump(2) + "\n");
  }
  for (const std::string& pattern : options.only) {
    bool any = false;
    for (const PlannedCell& cell : plan.cells) any = any || CellMatches(pattern, cell.name);
    Check(any, "--only ", pattern, ": no cell of ", spec.name, " matches (see ", out.string(),
          "/cells or dnd experiment run --list)");
  }
  const std::set<std::string> selected = SelectedCells(plan, options.only);
  ExperimentRunSummary summary;
  std::map<std::string, std::string> output_ids;  // cell -> output_id of a finished cell
  std::set<std::string> done;
  size_t index = 0;
  for (const PlannedCell& cell : plan.cells) {
    ++index;
    const fs::path dir = cells_dir / cell.name;
    const std::optional<CellRecord> existing = ReadCellRecord(dir);
    if (selected.count(cell.name) == 0) {
      summary.not_selected.push_back(cell.name);
      // A cell outside --only still counts as finished for the tables when it is.
      if (existing) output_ids[cell.name] = existing->output_id;
      if (existing) done.insert(cell.name);
      continue;
    }
    const std::optional<json> config_with_inputs = CellConfigWithInputs(cell, output_ids);
    if (!config_with_inputs) {
      std::printf("[%zu/%zu] %s: blocked (a cell it needs failed)\n", index, plan.cells.size(),
                  cell.name.c_str());
      summary.blocked.push_back(cell.name);
      continue;
    }
    const json& config = *config_with_inputs;
    const std::string hash = ConfigHash(config);
    const bool forced = MatchesAny(options.force, cell.name);
    if (existing && existing->config_hash == hash && !forced) {
      std::printf("[%zu/%zu] %s: reused (cell.json matches)\n", index, plan.cells.size(),
                  cell.name.c_str());
      summary.reused.push_back(cell.name);
      output_ids[cell.name] = existing->output_id;
      done.insert(cell.name);
      continue;
    }
    UnitLock lock(cells_dir / (cell.name + ".lock"), "the cell");
    if (lock.took_over_stale()) {
      std::printf("%s: took over a stale lock (its process is gone)\n", cell.name.c_str());
    }
    std::printf("[%zu/%zu] %s: computing (%s)\n", index, plan.cells.size(), cell.name.c_str(),
                !existing ? "new"
                : forced  ? "--force"
                          : "its configuration changed");
    std::fflush(stdout);
    ClearCellFolder(dir);
    CellRecord record;
    record.cell = cell.name;
    record.config_hash = hash;
    record.config = config;
    const auto cell_start = std::chrono::steady_clock::now();
    bool ok = true;
    for (const std::vector<std::string>& command : cell.commands) {
      const std::vector<std::string> argv =
          ExpandCommand(command, options.dnd_binary.string(), out.string());
      record.commands.push_back(argv);
      std::vector<std::string> shown(argv.begin(), argv.end());
      shown[0] = "dnd";
      std::printf("  $ %s\n", Join(shown).c_str());
      std::fflush(stdout);
      const int code = RunSubprocess(argv, dir / "log.txt");
      if (code != 0) {
        std::printf("  failed with exit code %d: see %s\n", code, (dir / "log.txt").c_str());
        ok = false;
        break;
      }
    }
    if (!ok) {
      summary.failed.push_back(cell.name);
      continue;
    }
    record.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - cell_start).count();
    record.output_id = NewOutputId();
    record.created_utc = UtcNowText();
    record.git_hash = DndGitHash();
    record.version = DndVersion();
    WriteCellRecord(dir, record);
    std::printf("  done in %.1f s\n", record.wall_s);
    summary.computed.push_back(cell.name);
    output_ids[cell.name] = record.output_id;
    done.insert(cell.name);
  }
  for (size_t p = 0; p < spec.protocols.size(); ++p) {
    TableInput input = CollectExperimentTable(spec, plan, cells_dir, p, done);
    input.paper = PaperRowsOfExperiment(options.paper_values_dir, spec.paper_table);
    WriteExperimentTables(out, p == 0 ? "table" : "table." + spec.protocols[p], input);
  }
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteFileAtomic(out / "run_summary.json", SummaryToJson(summary, plan.budget).dump(2) + "\n");
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputFile("experiment", spec.path);
  provenance.options["budget"] = plan.budget;
  provenance.WriteToDirectory(out);
  return summary;
}

}  // namespace dnd
