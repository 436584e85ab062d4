// Kill and resume of `dnd experiment run` (issue 17): the runner is sent SIGKILL at 4 seeded
// points of its progress (after a seeded number of finished cells, plus a seeded delay into the
// next one, so a loaded machine cannot make the run finish first; its cells' children die with
// it), and the rerun of the same command must
// finish with a table.csv byte-identical to an uninterrupted run's, leaving no cell lock.
// Three classical fills on a small synthetic split, smoke budget, through the built binary.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <thread>

#include "cli/dnd_process_testing.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;
using testing_dnd::RunDnd;

// Returns the number of finished cells under OUT/cells (each has its cell.json).
int FinishedCells(const fs::path& out) {
  std::error_code error;
  int count = 0;
  for (fs::directory_iterator it(out / "cells", error), end; !error && it != end;
       it.increment(error)) {
    count += fs::exists(it->path() / "cell.json", error) ? 1 : 0;
  }
  return count;
}
using testing_dnd::RunResult;

const char* kFills = R"({
  "schema": "dnd.experiment", "schema_version": 1, "name": "fills", "title": "Fills",
  "budgets": {"smoke": {}, "quick": {}, "full": {}},
  "datasets": [{"name": "syn", "kind": "split", "path": "split"}],
  "methods": [
    {"name": "nearest", "label": "Nearest", "kind": "baseline",
     "baseline": {"method": "nearest"}, "eval": {"bootstrap": 200}},
    {"name": "delaunay", "label": "Delaunay", "kind": "baseline",
     "baseline": {"method": "delaunay"}, "eval": {"bootstrap": 200}},
    {"name": "ip_basic", "label": "IP-Basic", "kind": "baseline",
     "baseline": {"method": "ip_basic"}, "eval": {"bootstrap": 200}, "compare_to": "nearest"}
  ]})";

TEST(ExperimentKillResume, TheRerunAfterSigkillGivesTheSameTable) {
  if (!fs::exists(testing_dnd::DndBinary())) GTEST_SKIP() << "dnd is not built";
  const fs::path root = fs::temp_directory_path() / "experiment_kill_resume";
  fs::remove_all(root);
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 6; ++i) {
    const SyntheticEvalImage image = MakeSyntheticEvalImage(96, 64, 1, 0.0, i);
    SyntheticSplitFrame frame;
    frame.id = "f" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.sparse = SampleSparse(image.gt, 200, i);
    frames.push_back(frame);
  }
  WriteSyntheticSplit(root / "split", frames, {0.1, 100.0});
  WriteFileAtomic(root / "fills.json", kFills);
  const auto command = [&](const fs::path& out) {
    return std::vector<std::string>{"experiment", "run", (root / "fills.json").string(),
                                    "--budget", "smoke", "--out", out.string()};
  };
  const auto start = std::chrono::steady_clock::now();
  const RunResult reference = RunDnd(command(root / "ref"), root);
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const double reference_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string table = ReadFileToString(root / "ref" / "table.csv");
  ASSERT_NE(table.find("ip_basic"), std::string::npos) << table;
  const int cells = FinishedCells(root / "ref");
  ASSERT_GE(cells, 2) << "the reference run has too few cells to kill between";
  std::printf("experiment run: uninterrupted %.2f s, %d cells\n", reference_s, cells);

  std::mt19937 rng(1702);
  // After 0 .. cells-1 finished cells, then 0-100 ms into the next one.
  std::uniform_int_distribution<int> after_cells(0, cells - 1);
  std::uniform_real_distribution<double> into_next_s(0.0, 0.1);
  int killed = 0;
  for (int k = 0; k < 4; ++k) {
    const int after = after_cells(rng);
    const double delay_s = into_next_s(rng);
    SCOPED_TRACE("kill " + std::to_string(k) + " after " + std::to_string(after) + " cells + " +
                 std::to_string(delay_s) + " s");
    const fs::path out = root / ("out_" + std::to_string(k));
    const pid_t pid = testing_dnd::StartDnd(command(out), root, root / "log.txt");
    int status = 0;
    bool exited = false;
    while (!exited && FinishedCells(out) < after) {
      exited = ::waitpid(pid, &status, WNOHANG) == pid;
      if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!exited) {
      std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
    const bool was_killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    killed += was_killed ? 1 : 0;
    std::printf("  kill %d after %d cells + %.3f s: %s\n", k, after, delay_s,
                was_killed ? "killed" : "had finished");
    const RunResult rerun = RunDnd(command(out), root);
    ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
    EXPECT_EQ(ReadFileToString(out / "table.csv"), table) << "the resumed run's table differs";
    for (const fs::directory_entry& e : fs::directory_iterator(out / "cells")) {
      EXPECT_NE(e.path().extension(), ".lock") << e.path() << " is left after the rerun";
    }
  }
  std::printf("experiment run kill points: 4, killed before finishing: %d\n", killed);
  EXPECT_GE(killed, 3);  // a kill after the run finished tests nothing
  if (!::testing::Test::HasFailure()) fs::remove_all(root);
}

}  // namespace
}  // namespace dnd
