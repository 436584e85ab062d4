// The cells of an experiment at one budget, with their commands and dependencies.
//
// Cells, in the order they run (each folder is DIR/cells/<name>/):
//   data.<dataset>[.s<seed>]      kind synth: `dnd synth` into synth/, `dnd ingest kapture` into
//                                 split/ (COLMAP runs once; every method cell reuses it);
//                                 kind split: no command, the split's split.json is hashed;
//                                 kind tum: (`dnd synth --format tum` into synth/ and) `dnd
//                                 ingest tum --partition test` into split/, and with a train
//                                 sequence (train_seed: synthesised into train_synth/, or
//                                 train) `dnd ingest tum --partition train` into train_split/
//                                 (the train pack's); kind nyu: `dnd ingest nyu
//                                 --labeled` into split/ (test: the official 654) and `dnd
//                                 ingest nyu --raw --step 10` into train_split/ (the train pack's)
//   localize.<dataset>[.s<seed>].<localization>
//                                 the dataset's `localize` entries: `dnd localize` of the test
//                                 frames into loc/ (poses.jsonl, summary.json: the recall table)
//   sparsify.<dataset>[.s<seed>].<variant>
//                                 sparse variants with poses_from: `dnd sparsify --poses
//                                 <localize cell>/loc/poses.jsonl --overwrite`, which adds the
//                                 variant to the data cell's split in place (a split is one
//                                 folder; the cells that use the variant depend on this cell).
//                                 Method cells on such a variant pack the test partition with
//                                 --skip-without-sparse: failed queries get no prediction and
//                                 `dnd eval` (give it allow-missing) counts them as missing
//   pack.<dataset>[.s<seed>]      `dnd pack` of the train and test partitions into train/, test/
//                                 (only when a dnd method exists and the dataset has train
//                                 data: a tum dataset without a train sequence has no pack and
//                                 no dnd cells, and a line in ExperimentPlan::skipped)
//   <dataset>[.s<seed>].<method>[.t<train seed>]
//                                 baseline: `dnd baseline` into pred/; dnd: `dnd train` into run/
//                                 (step budget) and `dnd predict` into pred/; external: nothing;
//                                 then `dnd eval` per protocol into RESULT.json (the first
//                                 protocol) and RESULT.<protocol>.json (the others)
//   train.<dataset>[.s<seed>].<method>.t<train seed>
//                                 sweeps only: the `dnd train` a dnd method's points share; each
//                                 point's cell packs the test partition with its sparse variant
//                                 into test_pack/ (none for the split's own sparse) and predicts
//   pred.<dataset>[.s<seed>].<method>[.t<train seed>]
//                                 sweeps whose points (two or more) use the split's own sparse
//                                 input, e.g. mask_noise's: the prediction (`dnd baseline`, or
//                                 `dnd predict` from the train cell) those points' cells share;
//                                 they only run `dnd eval` on it
//   compare.<method cell>         `dnd compare` of the compare_to method's cell against this one
//                                 into compare.json
// Commands name the dnd binary "{dnd}" and the output folder "{out}", so the config hash does not
// depend on where the run is written.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "benchmark/experiment_spec.h"

namespace dnd {

// One cell of a plan.
struct PlannedCell {
  std::string name;
  // data | localize | sparsify | pack | train | pred | method | compare
  std::string kind;
  std::string dataset;
  std::string method;
  int64_t data_seed = 0;
  int64_t train_seed = 0;
  // Names of the cells whose outputs this one reads (they come earlier in the plan).
  std::vector<std::string> dependencies;
  // What decides the outputs besides the dependencies (see cell.json's config).
  nlohmann::json config = nlohmann::json::object();
  // Command lines with the "{dnd}" and "{out}" placeholders.
  std::vector<std::vector<std::string>> commands;
  // method cells: the RESULT file of each protocol, relative to the cell folder.
  std::vector<std::string> result_files;
  // method cells: the split and the prediction (folder or stack) their eval reads, with the
  // "{out}" placeholder (not part of the config: the commands are).
  std::string split;
  std::string prediction;
};

// All cells of an experiment at one budget.
struct ExperimentPlan {
  std::string budget;
  std::vector<PlannedCell> cells;
  // One line per dataset left out because an input is not given or missing (no cells), and one
  // per tum dataset without a train sequence ("NAME (dnd methods only): ...": no dnd cells).
  std::vector<std::string> skipped;

  // Returns the cell named `name`, or nullptr.
  const PlannedCell* Find(const std::string& name) const;
};

// Expands `spec` at `budget` (smoke | quick | full) into cells; throws dnd::Error for an unknown
// budget.
ExperimentPlan PlanExperiment(const ExperimentSpec& spec, const std::string& budget);

// Returns the name of the method cell of (dataset, data seed, method, training seed).
std::string MethodCellName(const ExperimentSpec& spec, const ExperimentDataset& dataset,
                           int64_t data_seed, const ExperimentMethod& method, int64_t train_seed);

// Replaces "{dnd}" and "{out}" in `command`.
std::vector<std::string> ExpandCommand(const std::vector<std::string>& command,
                                       const std::string& dnd_binary, const std::string& out_dir);

}  // namespace dnd
