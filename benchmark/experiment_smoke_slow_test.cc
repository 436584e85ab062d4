// `dnd experiment run table1 --budget smoke` through the built binary: a fresh run finishes, a
// rerun recomputes nothing, table.csv holds every method with the values of each RESULT.json,
// changing one method's option reruns that method's cells alone, and a run killed mid-cell
// resumes to the same table.csv.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include "benchmark/experiment_spec.h"
#include "metrics/eval_result.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// Starts `dnd ARGS` in its own process group with output to `log`; returns its pid.
pid_t Start(const fs::path& dnd, const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    FILE* out = std::freopen(log.c_str(), "a", stdout);
    FILE* err = std::freopen(log.c_str(), "a", stderr);
    (void)out;
    (void)err;
    std::vector<char*> argv = {const_cast<char*>(dnd.c_str())};
    for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  setpgid(pid, pid);
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

nlohmann::json Summary(const fs::path& out) {
  return nlohmann::json::parse(ReadFileToString(out / "run_summary.json"));
}

std::set<std::string> Computed(const fs::path& out) {
  const auto names = Summary(out).at("computed").get<std::vector<std::string>>();
  return {names.begin(), names.end()};
}

// Splits a CSV line without quoted commas (the smoke table's labels have none).
std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (size_t at = line.find(','); at != std::string::npos; at = line.find(',', start)) {
    fields.push_back(line.substr(start, at - start));
    start = at + 1;
  }
  fields.push_back(line.substr(start));
  return fields;
}

TEST(ExperimentSmoke, Table1RunsRerunsResumesAndMatchesItsResults) {
  const fs::path dnd = fs::path(DND_BINARY_DIR) / "bin" / "dnd";
  if (!fs::exists(dnd)) GTEST_SKIP() << dnd << " is not built";
  // table1 trains DnD: a build without Torch has no `dnd train`.
  if (Wait(Start(dnd, {"train", "--help"}, "/dev/null")) != 0) {
    GTEST_SKIP() << "dnd train is not in this build";
  }
  const fs::path dir = fs::temp_directory_path() / "experiment_smoke";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "out";
  const fs::path log = dir / "log.txt";
  const ExperimentSpec spec = ReadExperimentSpec(ResolveExperimentFile("table1"));
  const size_t method_cells = spec.methods.size() * spec.datasets.size();

  // 1. A fresh run finishes; every cell is computed once.
  ASSERT_EQ(
      Wait(Start(dnd, {"experiment", "run", "table1", "--budget", "smoke", "--out", out.string()},
                 log)),
      0)
      << ReadFileToString(log);
  const size_t all_cells = Computed(out).size();
  EXPECT_EQ(all_cells, method_cells + 2 * spec.datasets.size());  // + data and pack cells

  // 2. A rerun recomputes 0 cells.
  ASSERT_EQ(Wait(Start(dnd, {"experiment", "run", "table1", "--out", out.string()}, log)), 0);
  EXPECT_EQ(Computed(out).size(), 0u);
  EXPECT_EQ(Summary(out).at("reused").size(), all_cells);

  // 3. table.csv has every method of every dataset, each value that of its RESULT.json.
  const std::string csv = ReadFileToString(out / "table.csv");
  const std::vector<std::string> lines = SplitAndTrim(csv, '\n');
  const std::vector<std::string> header = Fields(lines[0]);
  std::set<std::string> seen;
  size_t compared = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string> row = Fields(lines[i]);
    ASSERT_EQ(row.size(), header.size()) << lines[i];
    std::map<std::string, std::string> value;
    for (size_t c = 0; c < header.size(); ++c) value[header[c]] = row[c];
    seen.insert(value["dataset"] + "/" + value["method"]);
    const EvaluationResult result = ReadResult(out / "cells" / value["cell"] / "RESULT.json");
    for (int region = 0; region < kNumRegions; ++region) {
      for (const MetricField& field : MetricFields()) {
        const std::string column = std::string(RegionName(region)) + "_" + field.name;
        const RegionSummary& summary = result.regions[region];
        for (const auto& [suffix, expected] :
             {std::pair<std::string, double>{"", summary.mean.*field.member},
              {"_ci_low", summary.ci_low.*field.member},
              {"_ci_high", summary.ci_high.*field.member}}) {
          const std::string& text = value[column + suffix];
          if (!std::isfinite(expected)) {
            EXPECT_EQ(text, "") << value["cell"] << " " << column << suffix;
            continue;
          }
          ASSERT_FALSE(text.empty()) << value["cell"] << " " << column << suffix;
          EXPECT_EQ(std::stod(text), expected) << value["cell"] << " " << column << suffix;
          ++compared;
        }
      }
    }
  }
  EXPECT_EQ(seen.size(), method_cells);
  for (const ExperimentDataset& dataset : spec.datasets) {
    for (const ExperimentMethod& method : spec.methods) {
      EXPECT_EQ(seen.count(dataset.name + "/" + method.name), 1u) << dataset.name << method.name;
    }
  }
  EXPECT_GT(compared, method_cells * 3 * 7);
  for (const char* table : {"table.md", "table.tex"}) {
    for (const ExperimentMethod& method : spec.methods) {
      EXPECT_NE(ReadFileToString(out / table).find(method.label), std::string::npos)
          << table << " lacks " << method.label;
    }
  }

  // The paper's values (paper_values/table1_ms.json, DnD) stand beside the suite's rows.
  EXPECT_NE(ReadFileToString(out / "table.md").find("| DnD (paper, real data) | 0.189 / 0.240 |"),
            std::string::npos);
  EXPECT_NE(ReadFileToString(out / "table.tex").find("DnD (paper, real data) & 0.189 / 0.240"),
            std::string::npos);

  // 4. Changing one method's option reruns that method's cells (one per dataset) alone.
  nlohmann::json changed = nlohmann::json::parse(ReadFileToString(spec.path));
  for (nlohmann::json& method : changed["methods"]) {
    if (method["name"] == "ip_basic") method["eval"] = {{"bootstrap", 200}};
  }
  const fs::path file = dir / "table1.json";
  WriteFileAtomic(file, changed.dump(2));
  ASSERT_EQ(Wait(Start(dnd, {"experiment", "run", file.string(), "--out", out.string()}, log)), 0);
  std::set<std::string> expected;
  for (const ExperimentDataset& dataset : spec.datasets) {
    expected.insert(dataset.name + ".s" + std::to_string(dataset.seeds[0]) + ".ip_basic");
  }
  EXPECT_EQ(Computed(out), expected);
  const std::string table_before = ReadFileToString(out / "table.csv");

  // 5. Kill a run mid-cell (a DnD training cell, forced), then rerun: the same table.csv.
  const std::string cell = spec.datasets[0].name + ".s1.dnd_full.t1";
  const fs::path cell_dir = out / "cells" / cell;
  const pid_t runner =
      Start(dnd, {"experiment", "run", file.string(), "--out", out.string(), "--force", cell}, log);
  // Wait until the runner holds the cell, has cleared it and its training has begun (a new run
  // folder), then kill the runner and its children.
  const fs::path lock = out / "cells" / (cell + ".lock");
  bool started = false;
  for (int i = 0; i < 3000 && !started; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    started =
        fs::exists(lock) && !fs::exists(cell_dir / "cell.json") && fs::exists(cell_dir / "run");
  }
  ASSERT_TRUE(started) << ReadFileToString(log);
  kill(-runner, SIGKILL);
  Wait(runner);
  EXPECT_FALSE(fs::exists(cell_dir / "cell.json"));  // cleared when the forced cell started
  EXPECT_TRUE(fs::exists(lock));  // left by the killed runner: stale, taken over below
  ASSERT_EQ(Wait(Start(dnd, {"experiment", "run", file.string(), "--out", out.string()}, log)), 0)
      << ReadFileToString(log);
  EXPECT_EQ(Computed(out), std::set<std::string>{cell});
  EXPECT_EQ(ReadFileToString(out / "table.csv"), table_before);
}

}  // namespace
}  // namespace dnd
