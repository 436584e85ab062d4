#include "benchmark/experiment_spec.h"

#include <gtest/gtest.h>

#include "benchmark/experiment_plan.h"
#include "util/error.h"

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
      EXPECT_FALSE(plan.cells.empty()) << name << " " << budget;
    }
  }
  const ExperimentSpec table1 = ReadExperimentSpec(ResolveExperimentFile("table1"));
  EXPECT_EQ(table1.methods.size(), 6u);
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

TEST(ExperimentSpec, FlagsToArgs) {
  const nlohmann::json flags = {{"b", 2}, {"a", "x y"}, {"c", true}, {"d", false}, {"e", 0.5}};
  EXPECT_EQ(FlagsToArgs(flags, "t"),
            (std::vector<std::string>{"--a", "x y", "--b", "2", "--c", "--e", "0.5"}));
  EXPECT_THROW(FlagsToArgs(nlohmann::json{{"a", nlohmann::json::array()}}, "t"), Error);
}

}  // namespace
}  // namespace dnd
