// The runner on a small synthetic split with two baselines and a comparison, through the built
// dnd binary: reuse, option changes, --only, --force, locks and the tables.
#include "benchmark/experiment_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>

#include "benchmark/experiment_cell.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"
#include "util/unit_lock.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

const char* kExperiment = R"({
  "schema": "dnd.experiment", "schema_version": 1, "name": "tiny", "title": "Tiny",
  "budgets": {"smoke": {}, "quick": {}, "full": {}},
  "datasets": [{"name": "syn", "kind": "split", "path": "split"}],
  "methods": [
    {"name": "nn", "label": "Nearest", "kind": "baseline", "baseline": {"method": "nearest"},
     "eval": {"bootstrap": 20}},
    {"name": "dl", "label": "Delaunay", "kind": "baseline", "baseline": {"method": "delaunay"},
     "eval": {"bootstrap": 20}, "compare_to": "nn"}
  ]})";

class ExperimentRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dnd_ = fs::path(DND_BINARY_DIR) / "bin" / "dnd";
    if (!fs::exists(dnd_)) GTEST_SKIP() << dnd_ << " is not built";
    dir_ = fs::temp_directory_path() / "experiment_runner_test";
    fs::remove_all(dir_);
    std::vector<SyntheticSplitFrame> frames;
    for (int i = 0; i < 3; ++i) {
      const SyntheticEvalImage image = MakeSyntheticEvalImage(32, 24, 1, 0.0, i);
      SyntheticSplitFrame frame;
      frame.id = "f" + std::to_string(i);
      frame.gt = image.gt;
      frame.mask = image.mask;
      frame.sparse = SampleSparse(image.gt, 60, i);
      frames.push_back(frame);
    }
    WriteSyntheticSplit(dir_ / "split", frames, {0.1, 100.0});
    WriteExperiment(nlohmann::json::parse(kExperiment));
  }

  void WriteExperiment(const nlohmann::json& experiment) {
    WriteFileAtomic(dir_ / "tiny.json", experiment.dump(2));
  }

  ExperimentRunSummary Run(const std::vector<std::string>& only = {},
                           const std::vector<std::string>& force = {}) {
    const ExperimentSpec spec = ReadExperimentSpec(dir_ / "tiny.json");
    ExperimentRunOptions options;
    options.out = dir_ / "out";
    options.dnd_binary = dnd_;
    options.only = only;
    options.force = force;
    return RunExperiment(spec, PlanExperiment(spec, "smoke"), options);
  }

  static std::set<std::string> Set(const std::vector<std::string>& names) {
    return {names.begin(), names.end()};
  }

  fs::path dnd_, dir_;
};

TEST_F(ExperimentRunnerTest, RerunReusesAndAChangedOptionRerunsItsCellsAlone) {
  const ExperimentRunSummary first = Run();
  EXPECT_TRUE(first.failed.empty());
  EXPECT_EQ(Set(first.computed), Set({"data.syn", "syn.nn", "syn.dl", "compare.syn.dl"}));
  EXPECT_TRUE(fs::exists(dir_ / "out/cells/compare.syn.dl/compare.json"));
  EXPECT_TRUE(fs::exists(dir_ / "out/table.tex"));
  const std::string csv = ReadFileToString(dir_ / "out/table.csv");
  EXPECT_NE(csv.find(",syn,nn,Nearest,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",syn,dl,Delaunay,"), std::string::npos) << csv;

  const ExperimentRunSummary second = Run();
  EXPECT_TRUE(second.computed.empty());
  EXPECT_EQ(second.reused.size(), 4u);
  EXPECT_EQ(ReadFileToString(dir_ / "out/table.csv"), csv);

  nlohmann::json changed = nlohmann::json::parse(kExperiment);
  changed["methods"][1]["eval"]["bootstrap"] = 30;
  WriteExperiment(changed);
  const ExperimentRunSummary third = Run();
  // The changed cell and the comparison that reads it; nothing else.
  EXPECT_EQ(Set(third.computed), Set({"syn.dl", "compare.syn.dl"}));

  // --force reruns one cell; its dependants see its new output id and rerun too.
  const ExperimentRunSummary forced = Run({}, {"syn.nn"});
  EXPECT_EQ(Set(forced.computed), Set({"syn.nn", "compare.syn.dl"}));

  // --only runs the selected cell (and what it needs), nothing else.
  const ExperimentRunSummary only = Run({"syn.n*"}, {"syn.nn"});
  EXPECT_EQ(Set(only.computed), Set({"syn.nn"}));
  EXPECT_EQ(Set(only.reused), Set({"data.syn"}));
  EXPECT_EQ(Set(only.not_selected), Set({"syn.dl", "compare.syn.dl"}));
  EXPECT_THROW(Run({"nope"}), Error);
}

TEST_F(ExperimentRunnerTest, DndReportExperimentReadsTheRun) {
  Run();
  const fs::path log = dir_ / "report.log";
  ASSERT_EQ(RunSubprocess({dnd_.string(), "report", "--experiment", (dir_ / "out").string(),
                           "--out", (dir_ / "report").string()},
                          log),
            0)
      << ReadFileToString(log);
  const std::string html = ReadFileToString(dir_ / "report/index.html");
  // The reference is the method the others compare_to; both rows, the dataset's own report.
  EXPECT_NE(html.find("Paired differences against Nearest on syn"), std::string::npos);
  EXPECT_NE(html.find("<td>Delaunay</td>"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "report/syn/index.html"));
  // Not a run folder: one line naming the file.
  EXPECT_NE(RunSubprocess({dnd_.string(), "report", "--experiment", (dir_ / "split").string(),
                           "--out", (dir_ / "report2").string()},
                          log),
            0);
  EXPECT_NE(ReadFileToString(log).find("experiment.json: missing"), std::string::npos);
}

TEST_F(ExperimentRunnerTest, ALockedCellRefusesAndAStaleLockIsTakenOver) {
  Run();
  const fs::path lock = dir_ / "out/cells/syn.nn.lock";
  // Held by a live process (this one, standing in for a second runner).
  WriteFileAtomic(lock, std::to_string(getpid()) + " " + HostName() + "\n");
  try {
    Run({}, {"syn.nn"});
    FAIL() << "a locked cell must refuse";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("pid " + std::to_string(getpid())), std::string::npos);
  }
  // The cell was not touched: still finished.
  EXPECT_TRUE(ReadCellRecord(dir_ / "out/cells/syn.nn").has_value());
  fs::remove(lock);
  // A lock whose process is gone (pid beyond pid_max) is taken over.
  WriteFileAtomic(lock, "99999999 " + HostName() + "\n");
  const ExperimentRunSummary summary = Run({}, {"syn.nn"});
  EXPECT_EQ(Set(summary.computed), Set({"syn.nn", "compare.syn.dl"}));
  EXPECT_FALSE(fs::exists(lock));
}

TEST_F(ExperimentRunnerTest, AFailedCellIsCountedAndBlocksItsDependants) {
  nlohmann::json broken = nlohmann::json::parse(kExperiment);
  broken["methods"][0]["baseline"]["sparse-variant"] = "no_such_variant";
  WriteExperiment(broken);
  const ExperimentRunSummary summary = Run();
  EXPECT_EQ(Set(summary.failed), Set({"syn.nn"}));
  EXPECT_EQ(Set(summary.blocked), Set({"compare.syn.dl"}));
  EXPECT_EQ(Set(summary.computed), Set({"data.syn", "syn.dl"}));
  EXPECT_FALSE(ReadCellRecord(dir_ / "out/cells/syn.nn").has_value());
  EXPECT_NE(ReadFileToString(dir_ / "out/table.md").find("without a result"), std::string::npos);
}

}  // namespace
}  // namespace dnd
