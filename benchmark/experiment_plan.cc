#include "benchmark/experiment_plan.h"

#include "util/error.h"
#include "util/sha256.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Command = std::vector<std::string>;

std::string SeedSuffix(const ExperimentDataset& dataset, int64_t seed) {
  return dataset.kind == "synth" ? ".s" + std::to_string(seed) : "";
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
  } else {
    const std::string dir = CellDir(cell.name);
    Command synth = {"{dnd}",        "synth",    "--preset", dataset.preset, "--out",
                     dir + "/synth", "--format", "kapture",  "--seed",       std::to_string(seed),
                     "--quiet"};
    json synth_flags = budget.data;
    synth_flags.update(dataset.synth);
    Append(synth, FlagsToArgs(synth_flags, dataset.name + ".synth"));
    Command ingest = {"{dnd}",
                      "ingest",
                      "kapture",
                      "--input",
                      dir + "/synth/kapture",
                      "--masks",
                      dir + "/synth/oracle/kapture/masks",
                      "--out",
                      dir + "/split",
                      "--test-last-share",
                      std::to_string(dataset.test_share),
                      "--world-up-from",
                      dir + "/synth/oracle/scene.json",
                      "--quiet"};
    Append(ingest, FlagsToArgs(dataset.ingest, dataset.name + ".ingest"));
    cell.commands = {synth, ingest};
    for (const auto& [variant, flags] : dataset.sparse_variants) {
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
  Command train = {"{dnd}", "pack", "--split", split, "--out", dir + "/train", "--quiet"};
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

PlannedCell MethodCell(const ExperimentSpec& spec, const ExperimentDataset& dataset,
                       int64_t data_seed, const ExperimentMethod& method, int64_t train_seed,
                       const ExperimentBudget& budget) {
  PlannedCell cell = NewCell(MethodCellName(spec, dataset, data_seed, method, train_seed), "method",
                             dataset.name, method.name, data_seed, train_seed);
  cell.dependencies = {DataCellName(dataset, data_seed)};
  const std::string dir = CellDir(cell.name);
  const std::string split = SplitOf(dataset, data_seed);
  std::string pred;
  if (method.kind == "baseline") {
    Command baseline = {
        "{dnd}",   "baseline", "--method", method.baseline.at("method").get<std::string>(),
        "--split", split,      "--out",    dir + "/pred"};
    json rest = method.baseline;
    rest.erase("method");
    Append(baseline, FlagsToArgs(rest, method.name + ".baseline"));
    cell.commands.push_back(baseline);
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
        json test_flags = budget.pack;
        test_flags.erase("limit-frames");
        Append(test, FlagsToArgs(test_flags, "budget.pack"));
        cell.commands.push_back(test);
      }
    }
    Command predict = {"{dnd}",   "predict", "--model",     model,    "--pack",
                       test_pack, "--out",   dir + "/pred", "--quiet"};
    Append(predict, FlagsToArgs(method.predict, method.name + ".predict"));
    cell.commands.push_back(predict);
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
    for (int64_t seed : dataset.seeds) {
      plan.cells.push_back(DataCell(dataset, seed, budget));
      if (any_dnd) plan.cells.push_back(PackCell(dataset, seed, budget));
    }
  }
  for (const ExperimentDataset& dataset : spec.datasets) {
    for (int64_t data_seed : dataset.seeds) {
      for (const ExperimentMethod& method : spec.methods) {
        for (int64_t train_seed : method.seeds) {
          if (method.kind == "dnd" && !method.sweep_base.empty()) {
            PlannedCell train = TrainCell(dataset, data_seed, method, train_seed, budget);
            if (plan.Find(train.name) == nullptr) plan.cells.push_back(std::move(train));
          }
          plan.cells.push_back(MethodCell(spec, dataset, data_seed, method, train_seed, budget));
        }
      }
      for (const ExperimentMethod& method : spec.methods) {
        if (method.compare_to.empty()) continue;
        const ExperimentMethod& reference = *spec.FindMethod(method.compare_to);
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
