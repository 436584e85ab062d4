// Runs the cells of an experiment plan as `dnd` subprocesses, skipping the cells whose
// cell.json matches, and writes the tables.
//
// DIR/ after a run:
//   experiment.json     the experiment file as read, with the budget
//   cells/<cell>/       one folder per cell (see experiment_plan.h, experiment_cell.h); log.txt
//                       holds the output of its commands
//   run_summary.json    the last run: {budget, computed: [cells], reused: [cells], failed:
//                       [cells], blocked: [cells whose dependencies failed], not_selected:
//                       [cells left out by --only], wall_s}
//   table.md, table.tex, table.csv   the first protocol's tables (experiment_table.h);
//   table.<protocol>.{md,tex,csv}    the others'
//   provenance.json
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "benchmark/experiment_plan.h"
#include "benchmark/experiment_spec.h"
#include "benchmark/experiment_table.h"

namespace dnd {

// How to run an experiment.
struct ExperimentRunOptions {
  std::filesystem::path out;
  // The dnd binary the commands run.
  std::filesystem::path dnd_binary;
  // Run only the cells matching one of these (exact names or shell globs) and what they need.
  std::vector<std::string> only;
  // Recompute the cells matching one of these even when their cell.json matches.
  std::vector<std::string> force;
  // The paper_values folder whose rows stand beside the suite's (empty: none).
  std::filesystem::path paper_values_dir;

  // Throws dnd::Error naming the first bad field.
  void Check() const;
};

// What a run did, cell by cell.
struct ExperimentRunSummary {
  std::vector<std::string> computed;
  std::vector<std::string> reused;
  std::vector<std::string> failed;
  std::vector<std::string> blocked;
  std::vector<std::string> not_selected;
  double wall_s = 0;
};

// Runs `plan` of `spec` into options.out; returns the summary (failed cells are counted, not
// thrown; a cell locked by another live process throws).
ExperimentRunSummary RunExperiment(const ExperimentSpec& spec, const ExperimentPlan& plan,
                                   const ExperimentRunOptions& options);

// Returns `cell.config` with "inputs": {dependency: output_id} from `output_ids` (the finished
// cells); nothing when a dependency is not finished (the cell is blocked).
std::optional<nlohmann::json> CellConfigWithInputs(
    const PlannedCell& cell, const std::map<std::string, std::string>& output_ids);

// Returns the cells of `plan` whose `cells_dir`/<cell>/cell.json is current: its config hash is
// the plan's with the output ids of current dependencies (what a rerun would reuse).
std::set<std::string> CurrentCells(const ExperimentPlan& plan,
                                   const std::filesystem::path& cells_dir);

// Returns the table of protocol index `protocol`: the method cells in `done` with a RESULT file
// of that protocol; the other method cells are listed in `missing`.
TableInput CollectExperimentTable(const ExperimentSpec& spec, const ExperimentPlan& plan,
                                  const std::filesystem::path& cells_dir, size_t protocol,
                                  const std::set<std::string>& done);

// What DIR/experiment.json records: the experiment as read and the budget of the last run.
struct ExperimentRunRecord {
  ExperimentSpec spec;
  std::string budget;
};

// Reads `dir`/experiment.json (relative paths of the experiment are taken from its file's
// folder); throws dnd::Error naming the file when it is missing or malformed.
ExperimentRunRecord ReadExperimentRunRecord(const std::filesystem::path& dir);

// Runs `argv` (argv[0] a path) with stdout and stderr appended to `log`; the child dies with
// its parent. Returns the exit code (128 + signal for a signal).
int RunSubprocess(const std::vector<std::string>& argv, const std::filesystem::path& log);

// True when `name` equals `pattern` or matches it as a shell glob.
bool CellMatches(const std::string& pattern, const std::string& name);

}  // namespace dnd
