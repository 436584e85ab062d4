#include "benchmark/experiment_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "benchmark/experiment_plan.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

nlohmann::json Minimal() {
  return nlohmann::json::parse(R"({
    "schema": "dnd.experiment", "schema_version": 1, "name": "t",
    "budgets": {"smoke": {"train": {"max-steps": 1}}, "quick": {}, "full": {}},
    "datasets": [{"name": "metro", "kind": "synth", "preset": "metro", "seeds": [1, 2]}],
    "methods": [
      {"name": "nn", "kind": "baseline", "baseline": {"method": "nearest"}},
      {"name": "dnd", "kind": "dnd", "seeds": [3], "train": {"variant": "full", "resnet": 18}}
    ]})");
}

std::string ErrorOf(const nlohmann::json& j) {
  try {
    ParseExperimentSpec(j, "t.json", "/tmp");
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(ExperimentSpec, ShippedExperimentsParseAndPlan) {
  const std::vector<std::string> names = ShippedExperimentNames();
  ASSERT_GE(names.size(), 2u);
  for (const std::string& name : names) {
    const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile(name));
    EXPECT_EQ(spec.name, name);
    for (const char* budget : {"smoke", "quick", "full"}) {
      const ExperimentPlan plan = PlanExperiment(spec, budget);
      // nyu needs the user's NYU files: without them it plans no cell and says so.
      EXPECT_EQ(plan.cells.empty(), name == "nyu") << name << " " << budget;
      EXPECT_EQ(plan.skipped.size(), name == "nyu" ? 1u : name == "tum" ? 4u : 0u) << name;
    }
  }
  const ExperimentSpec table1 = ReadExperimentSpec(ResolveExperimentFile("table1"));
  EXPECT_EQ(table1.methods.size(), 8u);
  EXPECT_EQ(table1.datasets.size(), 2u);
}

TEST(ExperimentSpec, PlanNamesCellsAndOrdersDependencies) {
  const ExperimentSpec spec = ParseExperimentSpec(Minimal(), "t.json", "/tmp");
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  std::vector<std::string> names;
  for (const PlannedCell& cell : plan.cells) names.push_back(cell.name);
  const std::vector<std::string> expected = {"data.metro.s1", "pack.metro.s1",  "data.metro.s2",
                                             "pack.metro.s2", "metro.s1.nn",    "metro.s1.dnd.t3",
                                             "metro.s2.nn",   "metro.s2.dnd.t3"};
  EXPECT_EQ(names, expected);
  const PlannedCell* dnd = plan.Find("metro.s1.dnd.t3");
  ASSERT_NE(dnd, nullptr);
  EXPECT_EQ(dnd->dependencies, (std::vector<std::string>{"data.metro.s1", "pack.metro.s1"}));
  // The budget's step count and the method's flags reach `dnd train`; no wall-time cap.
  const std::vector<std::string>& train = dnd->commands[0];
  const std::string line = [&] {
    std::string text;
    for (const std::string& arg : train) text += arg + " ";
    return text;
  }();
  EXPECT_NE(line.find("--max-steps 1 "), std::string::npos) << line;
  EXPECT_NE(line.find("--resnet 18 "), std::string::npos) << line;
  EXPECT_NE(line.find("--seed 3 "), std::string::npos) << line;
  EXPECT_EQ(line.find("max-minutes"), std::string::npos) << line;
  EXPECT_EQ(line.find("--pack {out}/cells/pack.metro.s1/train "), 12u) << line;
  // The config names the output folder as {out}: its hash does not depend on where DIR is.
  EXPECT_EQ(ExpandCommand(train, "/bin/dnd", "/x")[3], "/x/cells/pack.metro.s1/train");
}

TEST(ExperimentSpec, BadFieldsAreOneLineErrors) {
  nlohmann::json j = Minimal();
  j["methods"][0]["baselin"] = {{"method", "nearest"}};
  EXPECT_NE(ErrorOf(j).find("unknown key 'baselin'"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["methods"][1]["train"]["max-minutes"] = 5;
  EXPECT_NE(ErrorOf(j).find("max-minutes"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["budgets"]["smoke"]["train"]["variant"] = "full";
  EXPECT_NE(ErrorOf(j).find("only data size and training length"), std::string::npos);
  j = Minimal();
  j["budgets"].erase("full");
  EXPECT_NE(ErrorOf(j).find("budgets.full is missing"), std::string::npos);
  j = Minimal();
  j["methods"][1]["name"] = "nn";
  EXPECT_NE(ErrorOf(j).find("appears twice"), std::string::npos);
  j = Minimal();
  j["methods"][0]["compare_to"] = "dnd";
  EXPECT_NE(ErrorOf(j).find("same seeds"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["protocols"] = {"nope"};
  EXPECT_FALSE(ErrorOf(j).empty());
  j = Minimal();
  j["datasets"][0]["preset"] = "airport";
  EXPECT_NE(ErrorOf(j).find("preset"), std::string::npos);
  EXPECT_EQ(ErrorOf(Minimal()), "");
  EXPECT_THROW(ResolveExperimentFile("no_such_experiment"), Error);
}

nlohmann::json Swept() {
  nlohmann::json j = Minimal();
  j["datasets"][0]["seeds"] = {1};
  j["datasets"][0]["sparse_variants"] = nlohmann::json::parse(
      R"([{"name": "u25", "sparsify": {"from": "sparse", "uniform": 25, "seed": 4}},
          {"name": "rot5", "sparsify": {"from-model": true, "rotate-deg": 5}}])");
  j["sweep"] = nlohmann::json::parse(R"({"name": "points", "x_label": "points", "points": [
      {"name": "p25", "label": "25 points", "x": 25, "sparse_variant": "u25"},
      {"name": "r5", "x": 5, "sparse_variant": "rot5"},
      {"name": "own", "label": "own sparse"}]})");
  j["methods"][0]["compare_to"] = "nn";
  j["methods"][0]["name"] = "nn0";
  j["methods"].push_back(nlohmann::json::parse(
      R"({"name": "nn", "kind": "baseline", "baseline": {"method": "nearest"}})"));
  return j;
}

std::string Line(const std::vector<std::string>& command) {
  std::string text;
  for (const std::string& arg : command) text += arg + " ";
  return text;
}

TEST(ExperimentSpec, SweepExpandsMethodsSharesTrainingAndAddsVariants) {
  const ExperimentSpec spec = ParseExperimentSpec(Swept(), "t.json", "/tmp");
  ASSERT_EQ(spec.methods.size(), 9u);
  const ExperimentMethod* nn = spec.FindMethod("nn0-p25");
  ASSERT_NE(nn, nullptr);
  EXPECT_EQ(nn->label, "nn0, 25 points");
  EXPECT_EQ(nn->baseline.at("sparse-variant"), "u25");
  EXPECT_EQ(nn->compare_to, "nn-p25");
  EXPECT_EQ(nn->sweep_x, 25);
  EXPECT_EQ(nn->sweep_base, "nn0");
  EXPECT_FALSE(spec.FindMethod("nn0-own")->baseline.contains("sparse-variant"));
  EXPECT_TRUE(std::isnan(spec.FindMethod("nn0-own")->sweep_x));

  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  // The data cell adds the variants after the ingest.
  const PlannedCell* data = plan.Find("data.metro.s1");
  ASSERT_EQ(data->commands.size(), 4u);
  EXPECT_EQ(Line(data->commands[2]),
            "{dnd} sparsify --split {out}/cells/data.metro.s1/split --sparse-variant u25 --from "
            "sparse --seed 4 --uniform 25 ");
  EXPECT_NE(Line(data->commands[3]).find("--from-model --rotate-deg 5"), std::string::npos);
  // One training for the three points of dnd; each point packs its variant and predicts.
  int trains = 0;
  for (const PlannedCell& cell : plan.cells) trains += cell.kind == "train";
  EXPECT_EQ(trains, 1);
  const PlannedCell* train = plan.Find("train.metro.s1.dnd.t3");
  ASSERT_NE(train, nullptr);
  EXPECT_NE(Line(train->commands[0]).find("--out {out}/cells/train.metro.s1.dnd.t3/run "),
            std::string::npos);
  const PlannedCell* point = plan.Find("metro.s1.dnd-r5.t3");
  ASSERT_NE(point, nullptr);
  EXPECT_EQ(point->dependencies,
            (std::vector<std::string>{"data.metro.s1", "pack.metro.s1", "train.metro.s1.dnd.t3"}));
  EXPECT_NE(Line(point->commands[0])
                .find("--partition test --out "
                      "{out}/cells/metro.s1.dnd-r5.t3/test_pack --quiet "
                      "--sparse-variant rot5"),
            std::string::npos)
      << Line(point->commands[0]);
  EXPECT_NE(Line(point->commands[1])
                .find("--model {out}/cells/train.metro.s1.dnd.t3/run --pack "
                      "{out}/cells/metro.s1.dnd-r5.t3/test_pack "),
            std::string::npos)
      << Line(point->commands[1]);
  // The split's own sparse: the shared pack's test partition.
  EXPECT_NE(Line(plan.Find("metro.s1.dnd-own.t3")->commands[0])
                .find("--pack {out}/cells/pack.metro.s1/test "),
            std::string::npos);
  // Training comes before every point that reads it.
  size_t train_at = 0, first_point = plan.cells.size();
  for (size_t i = 0; i < plan.cells.size(); ++i) {
    if (plan.cells[i].name == train->name) train_at = i;
    if (plan.cells[i].method.rfind("dnd-", 0) == 0) first_point = std::min(first_point, i);
  }
  EXPECT_LT(train_at, first_point);

  nlohmann::json j = Swept();
  j["sweep"]["points"][0]["sparse_variant"] = "u50";
  EXPECT_NE(ErrorOf(j).find("does not declare"), std::string::npos) << ErrorOf(j);
  j = Swept();
  j["datasets"][0]["sparse_variants"][0]["sparsify"]["split"] = "x";
  EXPECT_NE(ErrorOf(j).find("set by the runner"), std::string::npos) << ErrorOf(j);
  j = Swept();
  j["methods"][0]["baseline"]["sparse-variant"] = "u25";
  EXPECT_NE(ErrorOf(j).find("the sweep sets --sparse-variant"), std::string::npos);
  j = Swept();
  j["sweep"]["log_x"] = true;
  j["sweep"]["points"][1]["x"] = 0;
  EXPECT_NE(ErrorOf(j).find("> 0 with log_x"), std::string::npos);
  j = Minimal();
  j["datasets"][0] = nlohmann::json::parse(
      R"({"name": "s", "kind": "split", "path": "x", "sparse_variants": []})");
  EXPECT_NE(ErrorOf(j).find("never rewritten"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["crowd_split"] = 12;
  EXPECT_NE(ErrorOf(j).find("crowd_split"), std::string::npos);
}

TEST(ExperimentSpec, FlagsToArgs) {
  const nlohmann::json flags = {{"b", 2}, {"a", "x y"}, {"c", true}, {"d", false}, {"e", 0.5}};
  EXPECT_EQ(FlagsToArgs(flags, "t"),
            (std::vector<std::string>{"--a", "x y", "--b", "2", "--c", "--e", "0.5"}));
  EXPECT_THROW(FlagsToArgs(nlohmann::json{{"a", nlohmann::json::array()}}, "t"), Error);
  // Fractions in the shortest text that reads back exactly.
  EXPECT_EQ(FlagsToArgs(nlohmann::json{{"r", 0.1}, {"s", 1.0 / 3}}, "t"),
            (std::vector<std::string>{"--r", "0.1", "--s", "0.3333333333333333"}));
}

// ablation's NSC sampling-ratio rows: full (the paper's 30 %, the default) beside 10 % and 50 %,
// each `dnd train --nsc-sample-ratio R`, 3 seeds, compared with full.
TEST(ExperimentSpec, AblationHasTheNscSamplingRatioRows) {
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("ablation"));
  const ExperimentPlan plan = PlanExperiment(spec, "smoke");
  for (const auto& [method, ratio] :
       std::map<std::string, std::string>{{"nsc_10", "0.1"}, {"nsc_50", "0.5"}}) {
    const ExperimentMethod* m = spec.FindMethod(method);
    ASSERT_NE(m, nullptr) << method;
    EXPECT_EQ(m->seeds, (std::vector<int64_t>{1, 2, 3}));
    EXPECT_EQ(m->compare_to, "full");
    for (int seed = 1; seed <= 3; ++seed) {
      const std::string cell = "metro.s1." + method + ".t" + std::to_string(seed);
      const PlannedCell* planned = plan.Find(cell);
      ASSERT_NE(planned, nullptr) << cell;
      const std::string train = Line(planned->commands[0]);
      EXPECT_NE(train.find(" train "), std::string::npos) << train;
      EXPECT_NE(train.find(" --nsc-sample-ratio " + ratio + " "), std::string::npos) << train;
      EXPECT_NE(train.find(" --variant full "), std::string::npos) << train;
      EXPECT_NE(plan.Find("compare." + cell), nullptr) << cell;
    }
  }
  // full runs at the default ratio (no flag) and says in its label that it is the 30 % row.
  const PlannedCell* full = plan.Find("metro.s1.full.t1");
  ASSERT_NE(full, nullptr);
  EXPECT_EQ(Line(full->commands[0]).find("nsc-sample-ratio"), std::string::npos);
  EXPECT_NE(spec.FindMethod("full")->label.find("30 %"), std::string::npos);
}

// A dnd method's train.method (the learned baselines) reaches `dnd train --method`.
TEST(ExperimentSpec, Table1TrainsTheLearnedBaselinesWithTheirMethod) {
  const ExperimentSpec table1 = ReadExperimentSpec(ResolveExperimentFile("table1"));
  const ExperimentPlan table1_plan = PlanExperiment(table1, "smoke");
  for (const char* method : {"completion", "supervised_mono"}) {
    const PlannedCell* cell = table1_plan.Find(std::string("metro.s1.") + method + ".t1");
    ASSERT_NE(cell, nullptr) << method;
    EXPECT_NE(Line(cell->commands[0]).find(std::string(" --method ") + method),
              std::string::npos)
        << Line(cell->commands[0]);
  }
  nlohmann::json bad = nlohmann::json::parse(ReadFileToString(ResolveExperimentFile("table1")));
  bad["methods"][4]["train"]["method"] = 3;
  EXPECT_THROW(ParseExperimentSpec(bad, "t.json", "/tmp"), Error);
}

}  // namespace
}  // namespace dnd
