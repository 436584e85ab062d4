#include "benchmark/experiment_plan.h"

#include "util/error.h"
#include "util/sha256.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Command = std::vector<std::string>;

std::string SeedSuffix(const ExperimentDataset& dataset, int64_t seed) {
  return !dataset.preset.empty() ? ".s" + std::to_string(seed) : "";  // generated data
}

std::string DataCellName(const ExperimentDataset& dataset, int64_t seed) {
  return "data." + dataset.name + SeedSuffix(dataset, seed);
}

std::string PackCellName(const ExperimentDataset& dataset, int64_t seed) {
  return "pack." + dataset.name + SeedSuffix(dataset, seed);
}

std::string CellDir(const std::string& cell) { return "{out}/cells/" + cell; }

void Append(Command& command, const std::vector<std::string>& more) {
  command.insert(command.end(), more.begin(), more.end());
}

// The split folder of a data cell, as commands name it.
std::string SplitOf(const ExperimentDataset& dataset, int64_t seed) {
  if (dataset.kind == "split") return dataset.split_path.string();
  return CellDir(DataCellName(dataset, seed)) + "/split";
}

// The split whose train partition dnd methods train on (nyu: the raw dumps' split; tum: its
// train sequence's).
std::string TrainSplitOf(const ExperimentDataset& dataset, int64_t seed) {
  if (dataset.kind == "nyu" || dataset.kind == "tum") {
    return CellDir(DataCellName(dataset, seed)) + "/train_split";
  }
  return SplitOf(dataset, seed);
}

// What identifies a given input without reading it whole: its size and modification time
// (a .mat of gigabytes is not hashed); folders by their path alone.
json InputStamp(const fs::path& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) return path.string();
  return json{
      {"path", path.string()},
      {"bytes", static_cast<int64_t>(fs::file_size(path, error))},
      {"mtime", static_cast<int64_t>(fs::last_write_time(path, error).time_since_epoch().count())}};
}

// The `dnd synth` command of a generated dataset into `synth_dir`, in `format`, with the
// budget's data flags under the dataset's own.
Command SynthCommand(const ExperimentDataset& dataset, int64_t seed, const std::string& synth_dir,
                     const ExperimentBudget& budget, const std::string& format) {
  Command synth = {"{dnd}",    "synth", "--preset", dataset.preset,       "--out",  synth_dir,
                   "--format", format,  "--seed",   std::to_string(seed), "--quiet"};
  json synth_flags = budget.data;
  synth_flags.update(dataset.synth);
  Append(synth, FlagsToArgs(synth_flags, dataset.name + ".synth"));
  return synth;
}

// The commands of a data cell of kind tum or nyu (layout in experiment_plan.h).
std::vector<Command> IngestCommands(const ExperimentDataset& dataset, int64_t seed,
                                    const std::string& dir, const ExperimentBudget& budget) {
  std::vector<Command> commands;
  if (dataset.kind == "tum") {
    // The test sequence into split/, the train sequence (if any) into train_split/.
    auto ingest = [&](const std::string& partition, const std::string& split, int64_t synth_seed,
                      const std::string& synth_dir, const char* path_key, const char* masks_key) {
      Command command = {"{dnd}", "ingest", "tum", "--out", split, "--partition", partition};
      if (!dataset.preset.empty()) {
        const std::string sequence = synth_dir + "/tum/" + dataset.preset + "_cam0";
        commands.push_back(SynthCommand(dataset, synth_seed, synth_dir, budget, "tum"));
        Append(command, {"--input", sequence, "--camera", sequence + "/calibration.json", "--masks",
                         synth_dir + "/oracle/tum/" + dataset.preset + "_cam0/masks",
                         "--mask-source", "oracle"});
      } else {
        Append(command, {"--input", dataset.inputs.at(path_key).string()});
        if (dataset.inputs.count(masks_key) == 1) {
          Append(command, {"--masks", dataset.inputs.at(masks_key).string()});
        }
      }
      Append(command, FlagsToArgs(dataset.ingest, dataset.name + ".ingest"));
      commands.push_back(command);
    };
    ingest("test", dir + "/split", seed, dir + "/synth", "path", "masks");
    if (dataset.no_training.empty()) {
      ingest("train", dir + "/train_split", dataset.train_seed, dir + "/train_synth", "train",
             "train_masks");
    }
    return commands;
  }
  Command labelled = {"{dnd}",
                      "ingest",
                      "nyu",
                      "--input",
                      dataset.inputs.at("labelled").string(),
                      "--labeled",
                      "--splits",
                      dataset.inputs.at("splits").string(),
                      "--out",
                      dir + "/split"};
  Append(labelled, FlagsToArgs(dataset.ingest, dataset.name + ".ingest"));
  json raw_flags = json{{"step", 10}};
  raw_flags.update(dataset.raw_ingest);
  Command raw = {"{dnd}",
                 "ingest",
                 "nyu",
                 "--input",
                 dataset.inputs.at("raw").string(),
                 "--raw",
                 "--out",
                 dir + "/train_split",
                 "--partition",
                 "train"};
  Append(raw, FlagsToArgs(raw_flags, dataset.name + ".raw_ingest"));
  commands = {labelled, raw};
  return commands;
}

PlannedCell DataCell(const ExperimentDataset& dataset, int64_t seed,
                     const ExperimentBudget& budget) {
  PlannedCell cell;
  cell.name = DataCellName(dataset, seed);
  cell.kind = "data";
  cell.dataset = dataset.name;
  cell.data_seed = seed;
  if (dataset.kind == "split") {
    const fs::path split_json = dataset.split_path / "split.json";
    Check(fs::is_regular_file(split_json), split_json.string(), ": dataset '", dataset.name,
          "' names a split without split.json");
    cell.config["split"] = dataset.split_path.string();
    cell.config["split_json_sha256"] = Sha256File(split_json);
  } else if (dataset.kind == "tum" || dataset.kind == "nyu") {
    cell.commands = IngestCommands(dataset, seed, CellDir(cell.name), budget);
    for (const auto& [key, path] : dataset.inputs) cell.config["inputs"][key] = InputStamp(path);
  } else {
    const std::string dir = CellDir(cell.name);
    const Command synth = SynthCommand(dataset, seed, dir + "/synth", budget, "kapture");
    Command ingest = {"{dnd}",
                      "ingest",
                      "kapture",
                      "--input",
                      dir + "/synth/kapture",
                      "--masks",
                      dir + "/synth/oracle/kapture/masks",
                      "--out",
                      dir + "/split",
                      "--world-up-from",
                      dir + "/synth/oracle/scene.json",
                      "--quiet"};
    // test_share 0: the ingest flags give the partition (e.g. test-every).
    if (dataset.test_share > 0) {
      Append(ingest, {"--test-last-share", std::to_string(dataset.test_share)});
    }
    Append(ingest, FlagsToArgs(dataset.ingest, dataset.name + ".ingest"));
    cell.commands = {synth, ingest};
    for (const auto& [variant, flags] : dataset.sparse_variants) {
      if (dataset.variant_poses_from.count(variant) == 1) continue;  // a sparsify cell's
      Command sparsify = {"{dnd}",        "sparsify",         "--split",
                          dir + "/split", "--sparse-variant", variant};
      Append(sparsify, FlagsToArgs(flags, dataset.name + ".sparse_variants." + variant));
      cell.commands.push_back(sparsify);
    }
  }
  cell.config["kind"] = "data";
  cell.config["dataset"] = dataset.name;
  cell.config["commands"] = cell.commands;
  return cell;
}

PlannedCell PackCell(const ExperimentDataset& dataset, int64_t seed,
                     const ExperimentBudget& budget) {
  PlannedCell cell;
  cell.name = PackCellName(dataset, seed);
  cell.kind = "pack";
  cell.dataset = dataset.name;
  cell.data_seed = seed;
  cell.dependencies = {DataCellName(dataset, seed)};
  const std::string dir = CellDir(cell.name);
  const std::string split = SplitOf(dataset, seed);
  Command train = {"{dnd}", "pack",         "--split", TrainSplitOf(dataset, seed),
                   "--out", dir + "/train", "--quiet"};
  Append(train, FlagsToArgs(budget.pack, "budget.pack"));
  // The test pack keeps every test frame (every method is evaluated on the same frames).
  json test_flags = budget.pack;
  test_flags.erase("limit-frames");
  Command test = {"{dnd}", "pack",  "--split",     split,    "--partition",
                  "test",  "--out", dir + "/test", "--quiet"};
  Append(test, FlagsToArgs(test_flags, "budget.pack"));
  cell.commands = {train, test};
  cell.config["kind"] = "pack";
  cell.config["commands"] = cell.commands;
  return cell;
}

PlannedCell NewCell(const std::string& name, const char* kind, const std::string& dataset,
                    const std::string& method, int64_t data_seed, int64_t train_seed) {
  PlannedCell cell;
  cell.name = name;
  cell.kind = kind;
  cell.dataset = dataset;
  cell.method = method;
  cell.data_seed = data_seed;
  cell.train_seed = train_seed;
  return cell;
}

std::string LocalizeCellName(const ExperimentDataset& dataset, int64_t seed,
                             const std::string& localization) {
  return "localize." + dataset.name + SeedSuffix(dataset, seed) + "." + localization;
}

std::string SparsifyCellName(const ExperimentDataset& dataset, int64_t seed,
                             const std::string& variant) {
  return "sparsify." + dataset.name + SeedSuffix(dataset, seed) + "." + variant;
}

// `dnd localize` of the data cell's test frames into DIR/loc.
PlannedCell LocalizeCell(const ExperimentDataset& dataset, int64_t seed,
                         const std::string& localization, const FlagMap& flags) {
  PlannedCell cell = NewCell(LocalizeCellName(dataset, seed, localization), "localize",
                             dataset.name, localization, seed, 0);
  cell.dependencies = {DataCellName(dataset, seed)};
  // The vocabulary tree is cached in the cell (not beside the data cell's map).
  Command localize = {"{dnd}",
                      "localize",
                      "--split",
                      SplitOf(dataset, seed),
                      "--out",
                      CellDir(cell.name) + "/loc",
                      "--vocab-cache",
                      CellDir(cell.name) + "/vocab_tree_cache"};
  Append(localize, FlagsToArgs(flags, dataset.name + ".localize." + localization));
  cell.commands = {localize};
  cell.config["kind"] = "localize";
  cell.config["commands"] = cell.commands;
  return cell;
}

// `dnd sparsify` of a variant made from a localization's poses. It adds the variant to the data
// cell's split in place (--overwrite: a recomputed cell replaces it); its own folder holds only
// the log.
PlannedCell SparsifyCell(const ExperimentDataset& dataset, int64_t seed, const std::string& variant,
                         const FlagMap& flags) {
  const std::string localize_cell =
      LocalizeCellName(dataset, seed, dataset.variant_poses_from.at(variant));
  PlannedCell cell =
      NewCell(SparsifyCellName(dataset, seed, variant), "sparsify", dataset.name, variant, seed, 0);
  cell.dependencies = {DataCellName(dataset, seed), localize_cell};
  Command sparsify = {"{dnd}",
                      "sparsify",
                      "--split",
                      SplitOf(dataset, seed),
                      "--sparse-variant",
                      variant,
                      "--poses",
                      CellDir(localize_cell) + "/loc/poses.jsonl",
                      "--overwrite"};
  Append(sparsify, FlagsToArgs(flags, dataset.name + ".sparse_variants." + variant));
  cell.commands = {sparsify};
  cell.config["kind"] = "sparsify";
  cell.config["commands"] = cell.commands;
  return cell;
}

Command TrainCommand(const std::string& pack, const std::string& run_dir,
                     const ExperimentMethod& method, int64_t train_seed,
                     const ExperimentBudget& budget) {
  Command train = {"{dnd}",  "train", "--pack", pack + "/train",
                   "--out",  run_dir, "--seed", std::to_string(train_seed),
                   "--quiet"};
  json train_flags = budget.train;
  train_flags.update(method.train);
  Append(train, FlagsToArgs(train_flags, method.name + ".train"));
  return train;
}

// The training a sweep's points of one dnd method share.
std::string TrainCellName(const ExperimentDataset& dataset, int64_t data_seed,
                          const ExperimentMethod& method, int64_t train_seed) {
  return "train." + dataset.name + SeedSuffix(dataset, data_seed) + "." + method.sweep_base + ".t" +
         std::to_string(train_seed);
}

PlannedCell TrainCell(const ExperimentDataset& dataset, int64_t data_seed,
                      const ExperimentMethod& method, int64_t train_seed,
                      const ExperimentBudget& budget) {
  PlannedCell cell = NewCell(TrainCellName(dataset, data_seed, method, train_seed), "train",
                             dataset.name, method.sweep_base, data_seed, train_seed);
  cell.dependencies = {PackCellName(dataset, data_seed)};
  cell.commands = {TrainCommand(CellDir(PackCellName(dataset, data_seed)),
                                CellDir(cell.name) + "/run", method, train_seed, budget)};
  cell.config["kind"] = "train";
  cell.config["commands"] = cell.commands;
  return cell;
}

Command BaselineCommand(const ExperimentMethod& method, const std::string& split,
                        const std::string& pred_dir) {
  Command baseline = {
      "{dnd}",   "baseline", "--method", method.baseline.at("method").get<std::string>(),
      "--split", split,      "--out",    pred_dir};
  json rest = method.baseline;
  rest.erase("method");
  Append(baseline, FlagsToArgs(rest, method.name + ".baseline"));
  return baseline;
}

Command PredictCommand(const ExperimentMethod& method, const std::string& model,
                       const std::string& test_pack, const std::string& pred_dir) {
  Command predict = {"{dnd}",   "predict", "--model", model,    "--pack",
                     test_pack, "--out",   pred_dir,  "--quiet"};
  Append(predict, FlagsToArgs(method.predict, method.name + ".predict"));
  return predict;
}

// True when `method` is a sweep point without a sparse variant of a sweep with two or more
// such points (mask_noise: every point evaluates one prediction differently): those points
// share one prediction in a cell pred.<...>.
bool SharesPrediction(const ExperimentSpec& spec, const ExperimentMethod& method) {
  if (method.sweep_base.empty() || !method.sparse_variant.empty()) return false;
  int same_input = 0;
  for (const SweepPoint& point : spec.sweep.points) same_input += point.sparse_variant.empty();
  return same_input >= 2;
}

std::string SharedPredCellName(const ExperimentDataset& dataset, int64_t data_seed,
                               const ExperimentMethod& method, int64_t train_seed) {
  return "pred." + dataset.name + SeedSuffix(dataset, data_seed) + "." + method.sweep_base +
         (method.kind == "dnd" ? ".t" + std::to_string(train_seed) : "");
}

// The prediction of a sweep method that its points share (see SharesPrediction).
PlannedCell SharedPredCell(const ExperimentDataset& dataset, int64_t data_seed,
                           const ExperimentMethod& method, int64_t train_seed) {
  PlannedCell cell = NewCell(SharedPredCellName(dataset, data_seed, method, train_seed), "pred",
                             dataset.name, method.sweep_base, data_seed, train_seed);
  const std::string dir = CellDir(cell.name);
  if (method.kind == "baseline") {
    cell.dependencies = {DataCellName(dataset, data_seed)};
    cell.commands = {BaselineCommand(method, SplitOf(dataset, data_seed), dir + "/pred")};
  } else {
    const std::string train_cell = TrainCellName(dataset, data_seed, method, train_seed);
    cell.dependencies = {PackCellName(dataset, data_seed), train_cell};
    cell.commands = {PredictCommand(method, CellDir(train_cell) + "/run",
                                    CellDir(PackCellName(dataset, data_seed)) + "/test",
                                    dir + "/pred")};
  }
  cell.config["kind"] = "pred";
  cell.config["commands"] = cell.commands;
  return cell;
}

PlannedCell MethodCell(const ExperimentSpec& spec, const ExperimentDataset& dataset,
                       int64_t data_seed, const ExperimentMethod& method, int64_t train_seed,
                       const ExperimentBudget& budget) {
  PlannedCell cell = NewCell(MethodCellName(spec, dataset, data_seed, method, train_seed), "method",
                             dataset.name, method.name, data_seed, train_seed);
  cell.dependencies = {DataCellName(dataset, data_seed)};
  // A variant from a localization's poses: only the localized queries have it.
  const bool localized_variant = dataset.variant_poses_from.count(method.sparse_variant) == 1;
  if (localized_variant) {
    cell.dependencies.push_back(SparsifyCellName(dataset, data_seed, method.sparse_variant));
  }
  const std::string dir = CellDir(cell.name);
  const std::string split = SplitOf(dataset, data_seed);
  std::string pred;
  if (SharesPrediction(spec, method)) {
    const std::string pred_cell = SharedPredCellName(dataset, data_seed, method, train_seed);
    cell.dependencies.push_back(pred_cell);
    pred = CellDir(pred_cell) + (method.kind == "dnd" ? "/pred/depth.npy" : "/pred");
  } else if (method.kind == "baseline") {
    cell.commands.push_back(BaselineCommand(method, split, dir + "/pred"));
    pred = dir + "/pred";
  } else if (method.kind == "dnd") {
    const std::string pack = CellDir(PackCellName(dataset, data_seed));
    cell.dependencies.push_back(PackCellName(dataset, data_seed));
    std::string model = dir + "/run";
    std::string test_pack = pack + "/test";
    if (method.sweep_base.empty()) {
      cell.commands = {TrainCommand(pack, model, method, train_seed, budget)};
    } else {
      // A sweep's points share one training; each packs the test frames with its variant.
      const std::string train_cell = TrainCellName(dataset, data_seed, method, train_seed);
      cell.dependencies.push_back(train_cell);
      model = CellDir(train_cell) + "/run";
      if (!method.sparse_variant.empty()) {
        test_pack = dir + "/test_pack";
        Command test = {"{dnd}",
                        "pack",
                        "--split",
                        split,
                        "--partition",
                        "test",
                        "--out",
                        test_pack,
                        "--quiet",
                        "--sparse-variant",
                        method.sparse_variant};
        // Queries that failed to localize have no input: no prediction, counted by eval.
        if (localized_variant) test.push_back("--skip-without-sparse");
        json test_flags = budget.pack;
        test_flags.erase("limit-frames");
        Append(test, FlagsToArgs(test_flags, "budget.pack"));
        cell.commands.push_back(test);
      }
    }
    cell.commands.push_back(PredictCommand(method, model, test_pack, dir + "/pred"));
    pred = dir + "/pred/depth.npy";
  } else {  // external
    std::string pattern = method.pred;
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{dataset}", dataset.name},
                                     {"{seed}", std::to_string(data_seed)}}) {
      for (size_t at = pattern.find(key); at != std::string::npos; at = pattern.find(key)) {
        pattern.replace(at, key.size(), value);
      }
    }
    pred = pattern;
    const fs::path pred_json = fs::is_directory(pred) ? fs::path(pred) / "pred.json"
                                                      : fs::path(pred).replace_extension(".json");
    cell.config["pred_json_sha256"] =
        fs::is_regular_file(pred_json) ? Sha256File(pred_json) : std::string("missing");
  }
  for (size_t p = 0; p < spec.protocols.size(); ++p) {
    const std::string file =
        p == 0 ? std::string("RESULT.json") : "RESULT." + spec.protocols[p] + ".json";
    Command eval = {"{dnd}",  "eval",       "--split",    split,
                    "--pred", pred,         "--out",      dir + "/" + file,
                    "--name", method.label, "--protocol", spec.protocols[p]};
    Append(eval, FlagsToArgs(method.eval, method.name + ".eval"));
    cell.commands.push_back(eval);
    cell.result_files.push_back(file);
  }
  cell.split = split;
  cell.prediction = pred;
  cell.config["kind"] = "method";
  cell.config["commands"] = cell.commands;
  return cell;
}

}  // namespace

const PlannedCell* ExperimentPlan::Find(const std::string& cell_name) const {
  for (const PlannedCell& cell : cells) {
    if (cell.name == cell_name) return &cell;
  }
  return nullptr;
}

std::string MethodCellName(const ExperimentSpec& spec, const ExperimentDataset& dataset,
                           int64_t data_seed, const ExperimentMethod& method, int64_t train_seed) {
  (void)spec;
  std::string name = dataset.name + SeedSuffix(dataset, data_seed) + "." + method.name;
  if (method.kind == "dnd") name += ".t" + std::to_string(train_seed);
  return name;
}

ExperimentPlan PlanExperiment(const ExperimentSpec& spec, const std::string& budget_name) {
  const auto budget_it = spec.budgets.find(budget_name);
  Check(budget_it != spec.budgets.end(), spec.path.string(), ": no budget '", budget_name,
        "' (smoke, quick, full)");
  const ExperimentBudget& budget = budget_it->second;
  ExperimentPlan plan;
  plan.budget = budget_name;
  bool any_dnd = false;
  for (const ExperimentMethod& method : spec.methods) any_dnd = any_dnd || method.kind == "dnd";
  for (const ExperimentDataset& dataset : spec.datasets) {
    if (dataset.skipped.empty()) continue;
    std::string data;
    for (const std::string& key : dataset.skipped_keys) {
      data += (data.empty() ? "" : ",") + dataset.name + "." + key + "=PATH";
    }
    plan.skipped.push_back(dataset.name + ": " + dataset.skipped + " (dnd experiment run " +
                           spec.name + " --data " + data + ")");
  }
  for (const ExperimentDataset& dataset : spec.datasets) {
    if (!dataset.skipped.empty() || dataset.no_training.empty() || !any_dnd) continue;
    plan.skipped.push_back(dataset.name + " (dnd methods only): " + dataset.no_training +
                           (dataset.preset.empty() ? " (dnd experiment run " + spec.name +
                                                         " --data " + dataset.name + ".train=PATH)"
                                                   : ""));
  }
  for (const ExperimentDataset& dataset : spec.datasets) {
    if (!dataset.skipped.empty()) continue;
    for (int64_t seed : dataset.seeds) {
      plan.cells.push_back(DataCell(dataset, seed, budget));
      for (const auto& [localization, flags] : dataset.localizations) {
        plan.cells.push_back(LocalizeCell(dataset, seed, localization, flags));
      }
      for (const auto& [variant, flags] : dataset.sparse_variants) {
        if (dataset.variant_poses_from.count(variant) == 1) {
          plan.cells.push_back(SparsifyCell(dataset, seed, variant, flags));
        }
      }
      if (any_dnd && dataset.no_training.empty()) {
        plan.cells.push_back(PackCell(dataset, seed, budget));
      }
    }
  }
  for (const ExperimentDataset& dataset : spec.datasets) {
    if (!dataset.skipped.empty()) continue;
    for (int64_t data_seed : dataset.seeds) {
      for (const ExperimentMethod& method : spec.methods) {
        if (method.kind == "dnd" && !dataset.no_training.empty()) continue;  // in plan.skipped
        for (int64_t train_seed : method.seeds) {
          if (method.kind == "dnd" && !method.sweep_base.empty()) {
            PlannedCell train = TrainCell(dataset, data_seed, method, train_seed, budget);
            if (plan.Find(train.name) == nullptr) plan.cells.push_back(std::move(train));
          }
          if (SharesPrediction(spec, method)) {
            PlannedCell pred = SharedPredCell(dataset, data_seed, method, train_seed);
            if (plan.Find(pred.name) == nullptr) plan.cells.push_back(std::move(pred));
          }
          plan.cells.push_back(MethodCell(spec, dataset, data_seed, method, train_seed, budget));
        }
      }
      for (const ExperimentMethod& method : spec.methods) {
        if (method.compare_to.empty()) continue;
        const ExperimentMethod& reference = *spec.FindMethod(method.compare_to);
        const bool needs_training = method.kind == "dnd" || reference.kind == "dnd";
        if (needs_training && !dataset.no_training.empty()) continue;
        for (int64_t train_seed : method.seeds) {
          const std::string a = MethodCellName(spec, dataset, data_seed, reference, train_seed);
          const std::string b = MethodCellName(spec, dataset, data_seed, method, train_seed);
          PlannedCell cell;
          cell.name = "compare." + b;
          cell.kind = "compare";
          cell.dataset = dataset.name;
          cell.method = method.name;
          cell.data_seed = data_seed;
          cell.train_seed = train_seed;
          cell.dependencies = {a, b};
          cell.commands = {{"{dnd}", "compare", CellDir(a) + "/RESULT.json",
                            CellDir(b) + "/RESULT.json", "--out",
                            CellDir(cell.name) + "/compare.json"}};
          cell.config["kind"] = "compare";
          cell.config["commands"] = cell.commands;
          plan.cells.push_back(cell);
        }
      }
    }
  }
  return plan;
}

std::vector<std::string> ExpandCommand(const std::vector<std::string>& command,
                                       const std::string& dnd_binary, const std::string& out_dir) {
  std::vector<std::string> expanded;
  for (std::string arg : command) {
    if (arg == "{dnd}") {
      expanded.push_back(dnd_binary);
      continue;
    }
    if (arg.rfind("{out}", 0) == 0) arg = out_dir + arg.substr(5);
    expanded.push_back(arg);
  }
  return expanded;
}

}  // namespace dnd
