// Datasets of kinds tum and nyu, their skip messages, --data paths and sweep points with eval
// flags (mask_noise), and the localization experiment's localize and sparsify cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "benchmark/experiment_plan.h"
#include "benchmark/experiment_spec.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

nlohmann::json WithDataset(const nlohmann::json& dataset) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "schema": "dnd.experiment", "schema_version": 1, "name": "t",
    "budgets": {"smoke": {"data": {"frames": 4}}, "quick": {}, "full": {}},
    "methods": [{"name": "nn", "kind": "baseline", "baseline": {"method": "nearest"}}]})");
  j["datasets"] = nlohmann::json::array({dataset});
  return j;
}

// Returns the one command of `cell` whose words start with `first` and `second`.
std::vector<std::string> CommandOf(const PlannedCell& cell, const std::string& first,
                                   const std::string& second) {
  for (const std::vector<std::string>& command : cell.commands) {
    if (command.size() > 2 && command[1] == first && command[2] == second) return command;
  }
  return {};
}

bool Has(const std::vector<std::string>& words, const std::vector<std::string>& run) {
  return std::search(words.begin(), words.end(), run.begin(), run.end()) != words.end();
}

TEST(ExperimentInputs, TumPresetGeneratesAndIngestsTheFirstSequence) {
  const ExperimentSpec spec = ParseExperimentSpec(
      WithDataset({{"name", "m"}, {"kind", "tum"}, {"preset", "metro"}, {"seeds", {2}}}), "t.json",
      "/tmp");
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  ASSERT_TRUE(plan.skipped.empty());
  const PlannedCell* data = plan.Find("data.m.s2");
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(data->commands.size(), 2u);
  EXPECT_TRUE(Has(data->commands[0], {"--format", "tum", "--seed", "2"}));
  EXPECT_TRUE(Has(data->commands[0], {"--frames", "4"}));
  const std::vector<std::string> ingest = CommandOf(*data, "ingest", "tum");
  EXPECT_TRUE(Has(ingest, {"--partition", "test"}));
  EXPECT_TRUE(Has(ingest, {"--input", "{out}/cells/data.m.s2/synth/tum/metro_cam0"}));
  EXPECT_TRUE(Has(ingest, {"--masks", "{out}/cells/data.m.s2/synth/oracle/tum/metro_cam0/masks"}));
  EXPECT_NE(plan.Find("m.s2.nn"), nullptr);
}

TEST(ExperimentInputs, RealTumPathIsIngestedOrSkippedWithItsName) {
  const fs::path dir = fs::temp_directory_path() / ("dnd_inputs_test_" + std::to_string(getpid()));
  CreateDirectories(dir / "rgbd_dataset_freiburg3_walking_xyz");
  const nlohmann::json given = WithDataset(
      {{"name", "xyz"}, {"kind", "tum"}, {"path", "rgbd_dataset_freiburg3_walking_xyz"}});
  const ExperimentPlan plan = PlanExperiment(ParseExperimentSpec(given, "t.json", dir), "smoke");
  ASSERT_TRUE(plan.skipped.empty());
  const PlannedCell* data = plan.Find("data.xyz");
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(data->commands.size(), 1u);
  EXPECT_TRUE(
      Has(data->commands[0], {"--input", (dir / "rgbd_dataset_freiburg3_walking_xyz").string()}));
  // Not given, and given but absent: no cell, one line naming what is missing.
  for (const std::string& path : {std::string(), std::string("nowhere")}) {
    const ExperimentPlan skipped = PlanExperiment(
        ParseExperimentSpec(WithDataset({{"name", "xyz"}, {"kind", "tum"}, {"path", path}}),
                            "t.json", dir),
        "smoke");
    EXPECT_TRUE(skipped.cells.empty());
    ASSERT_EQ(skipped.skipped.size(), 1u);
    EXPECT_NE(
        skipped.skipped[0].find(path.empty() ? "path (a TUM RGB-D sequence folder) not given"
                                             : (dir / "nowhere").string() + " does not exist"),
        std::string::npos)
        << skipped.skipped[0];
  }
  fs::remove_all(dir);
}

// The shipped tum file trains DnD on the generator's sequence of another seed: the data cell
// synthesises and ingests it as train_split/, the pack's train half is made from it, and the
// dnd cells train on that pack and are evaluated on the test sequence.
TEST(ExperimentInputs, ShippedTumTrainsDndOnTheTrainSeedsSequence) {
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("tum"));
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  const PlannedCell* data = plan.Find("data.metro_tum.s1");
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(data->commands.size(), 4u);
  EXPECT_TRUE(Has(data->commands[0], {"--format", "tum", "--seed", "1"}));
  EXPECT_TRUE(Has(data->commands[1], {"--partition", "test"}));
  EXPECT_TRUE(Has(data->commands[2], {"--out", "{out}/cells/data.metro_tum.s1/train_synth"}));
  EXPECT_TRUE(Has(data->commands[2], {"--format", "tum", "--seed", "2"}));
  const std::vector<std::string>& train = data->commands[3];
  EXPECT_TRUE(
      Has(train, {"--out", "{out}/cells/data.metro_tum.s1/train_split", "--partition", "train"}));
  EXPECT_TRUE(Has(train, {"--input", "{out}/cells/data.metro_tum.s1/train_synth/tum/metro_cam0"}));
  EXPECT_TRUE(Has(
      train, {"--masks", "{out}/cells/data.metro_tum.s1/train_synth/oracle/tum/metro_cam0/masks"}));
  EXPECT_TRUE(Has(train, {"--max-keypoints", "200"}));
  const PlannedCell* pack = plan.Find("pack.metro_tum.s1");
  ASSERT_NE(pack, nullptr);
  EXPECT_TRUE(Has(pack->commands.at(0), {"--split", "{out}/cells/data.metro_tum.s1/train_split"}));
  EXPECT_TRUE(Has(pack->commands.at(1), {"--split", "{out}/cells/data.metro_tum.s1/split"}));
  for (const char* method : {"dnd_full", "dnd_ph_only"}) {
    const PlannedCell* cell = plan.Find(std::string("metro_tum.s1.") + method + ".t1");
    ASSERT_NE(cell, nullptr) << method;
    EXPECT_EQ(cell->dependencies,
              (std::vector<std::string>{"data.metro_tum.s1", "pack.metro_tum.s1"}));
    EXPECT_TRUE(Has(CommandOf(*cell, "train", "--pack"),
                    {"--pack", "{out}/cells/pack.metro_tum.s1/train"}));
    EXPECT_TRUE(Has(CommandOf(*cell, "eval", "--split"),
                    {"--split", "{out}/cells/data.metro_tum.s1/split"}));
  }
  const PlannedCell* ph = plan.Find("metro_tum.s1.dnd_ph_only.t1");
  EXPECT_TRUE(Has(CommandOf(*ph, "eval", "--split"), {"--alignment", "median"}));
  EXPECT_NE(plan.Find("metro_tum.s1.nearest"), nullptr);
}

// A real tum dataset takes its train sequence from "train" (--data NAME.train=DIR); without
// one, the fills still run and the dnd methods are left out with a line naming the key.
TEST(ExperimentInputs, RealTumTrainsOnTheGivenTrainSequenceOrLeavesDndOut) {
  const fs::path dir = fs::temp_directory_path() / ("dnd_inputs_tum_" + std::to_string(getpid()));
  for (const char* folder : {"xyz", "static", "static_masks"}) CreateDirectories(dir / folder);
  const ExperimentSpec given = ReadExperimentSpec(
      ResolveExperimentFile("tum"),
      ParseDataPaths("walking_xyz.path=" + (dir / "xyz").string() +
                     ",walking_xyz.train=" + (dir / "static").string() +
                     ",walking_xyz.train_masks=" + (dir / "static_masks").string()));
  const ExperimentPlan plan = PlanExperiment(given, "smoke");
  EXPECT_EQ(plan.skipped.size(), 3u);  // the other real sequences
  const PlannedCell* data = plan.Find("data.walking_xyz");
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(data->commands.size(), 2u);
  EXPECT_TRUE(Has(data->commands[1], {"--input", (dir / "static").string()}));
  EXPECT_TRUE(Has(data->commands[1], {"--masks", (dir / "static_masks").string()}));
  EXPECT_TRUE(Has(data->commands[1], {"--partition", "train"}));
  EXPECT_EQ(data->config.at("inputs").at("train"), (dir / "static").string());
  EXPECT_NE(plan.Find("pack.walking_xyz"), nullptr);
  EXPECT_NE(plan.Find("walking_xyz.dnd_full.t1"), nullptr);
  // Without a train sequence: the fills only, and the note says what to give.
  const ExperimentSpec fills_only = ReadExperimentSpec(
      ResolveExperimentFile("tum"), ParseDataPaths("walking_xyz.path=" + (dir / "xyz").string()));
  const ExperimentPlan fills = PlanExperiment(fills_only, "smoke");
  EXPECT_NE(fills.Find("walking_xyz.nearest"), nullptr);
  EXPECT_EQ(fills.Find("walking_xyz.dnd_full.t1"), nullptr);
  EXPECT_EQ(fills.Find("pack.walking_xyz"), nullptr);
  ASSERT_EQ(fills.skipped.size(), 4u);
  EXPECT_EQ(fills.skipped[3],
            "walking_xyz (dnd methods only): dnd methods need a train sequence: train (a TUM "
            "RGB-D train sequence folder) not given (dnd experiment run tum --data "
            "walking_xyz.train=PATH)");
  // A train folder that does not exist skips the dataset, naming it.
  const ExperimentPlan missing = PlanExperiment(
      ReadExperimentSpec(ResolveExperimentFile("tum"),
                         ParseDataPaths("walking_xyz.path=" + (dir / "xyz").string() +
                                        ",walking_xyz.train=" + (dir / "nowhere").string())),
      "smoke");
  EXPECT_EQ(missing.Find("data.walking_xyz"), nullptr);
  EXPECT_NE(missing.skipped[0].find((dir / "nowhere").string() + " does not exist"),
            std::string::npos)
      << missing.skipped[0];
  fs::remove_all(dir);
}

TEST(ExperimentInputs, TumTrainFieldsAreChecked) {
  const nlohmann::json generated = {
      {"name", "m"}, {"kind", "tum"}, {"preset", "metro"}, {"seeds", {1, 2}}};
  auto error = [](nlohmann::json dataset, const char* key, const nlohmann::json& value) {
    dataset[key] = value;
    try {
      ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(generated, "train_seed", 3), "");
  EXPECT_NE(error(generated, "train_seed", 2).find("is also a test seed"), std::string::npos);
  EXPECT_NE(error(generated, "train_seed", 20).find("held-out"), std::string::npos);
  EXPECT_NE(error(generated, "train_seed", 49).find("held-out"), std::string::npos);
  EXPECT_EQ(error(generated, "train_seed", 50), "");
  EXPECT_NE(error(generated, "train_seed", "3").find("non-negative integer"), std::string::npos);
  EXPECT_NE(error(generated, "train", "/tmp").find("not 'train'"), std::string::npos);
  const nlohmann::json real = {{"name", "x"}, {"kind", "tum"}, {"path", ""}};
  EXPECT_NE(error(real, "train_seed", 3).find("'train_seed' does not apply"), std::string::npos)
      << error(real, "train_seed", 3);
  EXPECT_NE(error(real, "train_masks", "/tmp").find("needs 'train'"), std::string::npos);
  const nlohmann::json synth = {{"name", "s"}, {"kind", "synth"}, {"preset", "metro"}};
  EXPECT_NE(error(synth, "train_seed", 3).find("does not apply"), std::string::npos);
}

TEST(ExperimentInputs, ShippedNyuIsSkippedNamingEveryMissingFile) {
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("nyu"));
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  EXPECT_TRUE(plan.cells.empty());
  ASSERT_EQ(plan.skipped.size(), 1u);
  EXPECT_EQ(plan.skipped[0],
            "nyu: labelled (nyu_depth_v2_labeled.mat) not given; splits (the official "
            "splits.mat) not given; raw (a raw dump scene folder) not given (dnd experiment run "
            "nyu --data nyu.labelled=PATH,nyu.splits=PATH,nyu.raw=PATH)");
}

TEST(ExperimentInputs, DataPathsFillNyuAndTrainOnTheRawSplit) {
  const fs::path dir = fs::temp_directory_path() / ("dnd_inputs_nyu_" + std::to_string(getpid()));
  CreateDirectories(dir / "raw_scene");
  WriteFileAtomic(dir / "labelled.mat", "x");
  WriteFileAtomic(dir / "splits.mat", "y");
  const ExperimentSpec spec = ReadExperimentSpec(
      ResolveExperimentFile("nyu"),
      ParseDataPaths("nyu.labelled=" + (dir / "labelled.mat").string() + ",nyu.splits=" +
                     (dir / "splits.mat").string() + ",nyu.raw=" + (dir / "raw_scene").string()));
  EXPECT_EQ(spec.source.at("datasets")[0].at("raw"), (dir / "raw_scene").string());
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  EXPECT_TRUE(plan.skipped.empty());
  const PlannedCell* data = plan.Find("data.nyu");
  ASSERT_NE(data, nullptr);
  const std::vector<std::string> labelled = data->commands.at(0);
  EXPECT_TRUE(Has(labelled, {"--input", (dir / "labelled.mat").string(), "--labeled"}));
  EXPECT_TRUE(Has(labelled, {"--splits", (dir / "splits.mat").string()}));
  EXPECT_TRUE(Has(data->commands.at(1), {"--partition", "train", "--step", "10"}));
  EXPECT_EQ(data->config.at("inputs").at("labelled").at("bytes"), 1);
  const PlannedCell* pack = plan.Find("pack.nyu");
  ASSERT_NE(pack, nullptr);
  EXPECT_TRUE(Has(pack->commands.at(0), {"--split", "{out}/cells/data.nyu/train_split"}));
  EXPECT_TRUE(Has(pack->commands.at(1), {"--split", "{out}/cells/data.nyu/split"}));
  EXPECT_THROW(ParseDataPaths("nyu.labelled"), Error);
  EXPECT_THROW(ParseDataPaths("labelled=/x"), Error);
  EXPECT_THROW(ReadExperimentSpec(ResolveExperimentFile("nyu"), ParseDataPaths("other.raw=/x")),
               Error);
  fs::remove_all(dir);
}

TEST(ExperimentInputs, SweepPointEvalFlagsReachEveryMethodsEval) {
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("mask_noise"));
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  const PlannedCell* eroded = plan.Find("metro.s1.delaunay-erode2");
  ASSERT_NE(eroded, nullptr);
  EXPECT_TRUE(Has(CommandOf(*eroded, "eval", "--split"), {"--mask-morph", "erode:2"}));
  const PlannedCell* exact = plan.Find("metro.s1.nearest-exact");
  ASSERT_NE(exact, nullptr);
  for (const std::string& word : exact->commands.back()) EXPECT_NE(word, "--mask-morph");
  // Every point evaluates one shared prediction: the fill runs once, DnD trains and predicts
  // once.
  ASSERT_EQ(exact->commands.size(), 1u);
  EXPECT_EQ(exact->dependencies,
            (std::vector<std::string>{"data.metro.s1", "pred.metro.s1.nearest"}));
  EXPECT_TRUE(Has(exact->commands[0], {"--pred", "{out}/cells/pred.metro.s1.nearest/pred"}));
  const PlannedCell* dnd = plan.Find("metro.s1.dnd_full-dilate4.t1");
  ASSERT_NE(dnd, nullptr);
  ASSERT_EQ(dnd->commands.size(), 1u);
  EXPECT_TRUE(Has(dnd->commands[0], {"--mask-morph", "dilate:4"}));
  EXPECT_TRUE(
      Has(dnd->commands[0], {"--pred", "{out}/cells/pred.metro.s1.dnd_full.t1/pred/depth.npy"}));
  const PlannedCell* pred = plan.Find("pred.metro.s1.dnd_full.t1");
  ASSERT_NE(pred, nullptr);
  EXPECT_EQ(pred->dependencies,
            (std::vector<std::string>{"pack.metro.s1", "train.metro.s1.dnd_full.t1"}));
  int method_cells = 0, pred_cells = 0;
  for (const PlannedCell& cell : plan.cells) {
    method_cells += cell.kind == "method";
    pred_cells += cell.kind == "pred";
  }
  EXPECT_EQ(method_cells, 5 * 7);
  EXPECT_EQ(pred_cells, 5);
  // A method may not set what a point sets.
  nlohmann::json j = spec.source;
  j["methods"][0]["eval"] = {{"mask-morph", "erode:1"}};
  EXPECT_THROW(ParseExperimentSpec(j, "t.json", "/tmp"), Error);
}

}  // namespace
}  // namespace dnd

namespace dnd {
namespace {

TEST(ExperimentInputs, LocalizationCellsFeedTheirVariantsAndTheMethodsOnThem) {
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("localization"));
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  const PlannedCell* data = plan.Find("data.metro.s1");
  ASSERT_NE(data, nullptr);
  const std::vector<std::string> ingest = CommandOf(*data, "ingest", "kapture");
  EXPECT_TRUE(Has(ingest, {"--map-images", "train"}));
  EXPECT_TRUE(Has(ingest, {"--test-every", "4"}));
  EXPECT_FALSE(Has(ingest, {"--test-last-share"}));
  EXPECT_EQ(data->commands.size(), 2u);  // the variants need the poses: not in the data cell
  const PlannedCell* colmap = plan.Find("localize.metro.s1.colmap");
  ASSERT_NE(colmap, nullptr);
  EXPECT_EQ(colmap->dependencies, std::vector<std::string>{"data.metro.s1"});
  EXPECT_TRUE(Has(CommandOf(*colmap, "localize", "--split"), {"--method", "colmap"}));
  const PlannedCell* sparsify = plan.Find("sparsify.metro.s1.known_pnp");
  ASSERT_NE(sparsify, nullptr);
  EXPECT_EQ(sparsify->dependencies,
            (std::vector<std::string>{"data.metro.s1", "localize.metro.s1.pnp"}));
  const std::vector<std::string>& words = sparsify->commands.at(0);
  EXPECT_TRUE(Has(words, {"--poses", "{out}/cells/localize.metro.s1.pnp/loc/poses.jsonl"}));
  EXPECT_TRUE(Has(words, {"--pose-source", "known"}));
  // Methods on a localized variant depend on its cell; DnD leaves the failed queries out.
  const PlannedCell* fill = plan.Find("metro.s1.ip_basic-localized_colmap");
  ASSERT_NE(fill, nullptr);
  EXPECT_NE(std::find(fill->dependencies.begin(), fill->dependencies.end(),
                      "sparsify.metro.s1.localized_colmap"),
            fill->dependencies.end());
  EXPECT_TRUE(Has(CommandOf(*fill, "eval", "--split"), {"--allow-missing"}));
  const PlannedCell* dnd = plan.Find("metro.s1.dnd_full-localized_colmap.t1");
  ASSERT_NE(dnd, nullptr);
  EXPECT_TRUE(Has(CommandOf(*dnd, "pack", "--split"), {"--skip-without-sparse"}));
  // Every cell comes after the cells it needs.
  std::set<std::string> seen;
  for (const PlannedCell& cell : plan.cells) {
    for (const std::string& dependency : cell.dependencies) {
      EXPECT_EQ(seen.count(dependency), 1u) << cell.name << " before " << dependency;
    }
    seen.insert(cell.name);
  }
}

TEST(ExperimentInputs, LocalizationFieldsAreChecked) {
  nlohmann::json dataset = {{"name", "m"},
                            {"kind", "synth"},
                            {"preset", "metro"},
                            {"localize", {{{"name", "c"}, {"localize", {{"method", "colmap"}}}}}}};
  // The map must not hold the queries.
  EXPECT_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"), Error);
  dataset["ingest"] = {{"map-images", "train"}};
  EXPECT_NO_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"));
  dataset["sparse_variants"] = {
      {{"name", "v"}, {"poses_from", "other"}, {"sparsify", {{"from-model", true}}}}};
  EXPECT_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"), Error);
  dataset["sparse_variants"][0]["poses_from"] = "c";
  EXPECT_NO_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"));
  dataset["localize"][0]["localize"]["out"] = "x";
  EXPECT_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"), Error);
  dataset["localize"][0]["localize"].erase("out");
  // test_share 0 only with a partition of the ingest's.
  dataset["test_share"] = 0;
  EXPECT_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"), Error);
  dataset["ingest"]["test-every"] = 3;
  EXPECT_NO_THROW(ParseExperimentSpec(WithDataset(dataset), "t.json", "/tmp"));
}

}  // namespace
}  // namespace dnd
