// `dnd experiment run` of mask_noise, tum and nyu at --budget smoke through the built binary:
// each finishes from a fresh --out with every method in table.csv (nyu: skipped without its
// NYU files, exit 0), and a rerun recomputes no cell.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "benchmark/experiment_spec.h"
#include "cli/dnd_process_testing.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;
using testing_dnd::RunDnd;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("experiment_inputs_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

size_t ComputedCells(const fs::path& out) {
  return nlohmann::json::parse(ReadFileToString(out / "run_summary.json")).at("computed").size();
}

// The method column of table.csv (the fields before it hold no comma).
std::set<std::string> TableMethods(const fs::path& out) {
  std::set<std::string> methods;
  const std::vector<std::string> lines = ReadLines(out / "table.csv");
  for (size_t i = 1; i < lines.size(); ++i) {
    if (!lines[i].empty()) methods.insert(SplitAndTrim(lines[i], ',').at(4));
  }
  return methods;
}

// Runs `experiment` at smoke into `dir`/out twice; checks the methods and the rerun.
void RunTwiceAndCheck(const std::string& experiment, const fs::path& dir,
                      const std::set<std::string>& methods) {
  const fs::path out = dir / "out";
  const testing_dnd::RunResult first =
      RunDnd({"experiment", "run", experiment, "--out", out.string(), "--budget", "smoke"}, dir);
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  EXPECT_GT(ComputedCells(out), 0u);
  EXPECT_EQ(TableMethods(out), methods);
  const testing_dnd::RunResult second =
      RunDnd({"experiment", "run", experiment, "--out", out.string(), "--budget", "smoke"}, dir);
  ASSERT_EQ(second.exit_code, 0) << second.out << second.err;
  EXPECT_EQ(ComputedCells(out), 0u) << second.out;
  EXPECT_EQ(TableMethods(out), methods);
}

std::set<std::string> MethodNames(const ExperimentSpec& spec) {
  std::set<std::string> names;
  for (const ExperimentMethod& method : spec.methods) names.insert(method.name);
  return names;
}

TEST(ExperimentInputsSmoke, MaskNoiseHasEveryMethodAtEveryPoint) {
  const fs::path dir = FreshDir("mask_noise");
  nlohmann::json file =
      nlohmann::json::parse(ReadFileToString(ResolveExperimentFile("mask_noise")));
  // The shipped file cut to two fills and three points (eroded, exact, dilated), so that the
  // test's cells stay few for CI (the whole file at smoke took 250 s on the loaded VM): the
  // shared prediction and the eval flags are the same machinery for every method and point.
  nlohmann::json methods = nlohmann::json::array();
  for (const nlohmann::json& method : file.at("methods")) {
    if (method.at("name") == "nearest" || method.at("name") == "ip_basic") methods.push_back(method);
  }
  file["methods"] = methods;
  nlohmann::json points = nlohmann::json::array();
  for (const nlohmann::json& point : file.at("sweep").at("points")) {
    const std::string name = point.at("name");
    if (name == "erode2" || name == "exact" || name == "dilate4") points.push_back(point);
  }
  file["sweep"]["points"] = points;
  WriteFileAtomic(dir / "mask_noise.json", file.dump(2));
  const ExperimentSpec spec = ReadExperimentSpec(dir / "mask_noise.json");
  EXPECT_EQ(MethodNames(spec).size(), 2u * 3u);
  RunTwiceAndCheck((dir / "mask_noise.json").string(), dir, MethodNames(spec));
  // F changes with the masks, F+B does not (one prediction, every pixel either way).
  const auto fb = [&](const std::string& cell, const char* region) {
    return nlohmann::json::parse(ReadFileToString(dir / "out" / "cells" / cell / "RESULT.json"))
        .at("regions")
        .at(region)
        .at("mean")
        .at("rmse_m")
        .get<double>();
  };
  // (F+B sums the regions' sums: the order of the additions changes with the masks.)
  EXPECT_NEAR(fb("metro.s1.nearest-exact", "FB"), fb("metro.s1.nearest-dilate4", "FB"), 1e-9);
  EXPECT_NE(fb("metro.s1.nearest-exact", "F"), fb("metro.s1.nearest-dilate4", "F"));
}

TEST(ExperimentInputsSmoke, TumRunsTheGeneratedSequenceAndSkipsTheRealOnes) {
  const fs::path dir = FreshDir("tum");
  RunTwiceAndCheck("tum", dir, MethodNames(ReadExperimentSpec(ResolveExperimentFile("tum"))));
  const std::string table = ReadFileToString(dir / "out" / "table.md");
  EXPECT_NE(table.find("Skipped dataset walking_xyz: path (a TUM RGB-D sequence folder) not "
                       "given (dnd experiment run tum --data walking_xyz.path=PATH)"),
            std::string::npos)
      << table;
  EXPECT_EQ(table.find("### fr3/walking_xyz"), std::string::npos);
  // DnD trained on the train seed's sequence (every frame of it a train frame), not on the
  // test sequence, and was evaluated on the test sequence.
  const fs::path cells = dir / "out" / "cells";
  const nlohmann::json manifest =
      nlohmann::json::parse(ReadFileToString(cells / "pack.metro_tum.s1/train/manifest.json"));
  EXPECT_EQ(fs::path(manifest.at("split_dir").get<std::string>()),
            cells / "data.metro_tum.s1/train_split");
  EXPECT_GT(manifest.at("centre_count").get<int64_t>(), 0);
  const nlohmann::json test_manifest =
      nlohmann::json::parse(ReadFileToString(cells / "pack.metro_tum.s1/test/manifest.json"));
  EXPECT_NE(manifest.at("split_sha256"), test_manifest.at("split_sha256"));
  const nlohmann::json config =
      nlohmann::json::parse(ReadFileToString(cells / "metro_tum.s1.dnd_full.t1/run/config.json"));
  EXPECT_EQ(config.at("split_sha256"), manifest.at("split_sha256"));
  for (const char* method : {"dnd_full", "dnd_ph_only"}) {
    const fs::path result = cells / (std::string("metro_tum.s1.") + method + ".t1") / "RESULT.json";
    EXPECT_TRUE(fs::is_regular_file(result)) << result;
  }
}

// The ablation's NSC sampling-ratio cells, listed with their `dnd train --nsc-sample-ratio`.
TEST(ExperimentInputsSmoke, AblationListsTheNscRatioCellsWithTheirFlag) {
  const fs::path dir = FreshDir("ablation_list");
  const testing_dnd::RunResult list =
      RunDnd({"experiment", "run", "ablation", "--out", (dir / "out").string(), "--budget", "smoke",
              "--list"},
             dir);
  ASSERT_EQ(list.exit_code, 0) << list.out << list.err;
  for (const std::string ratio : {"10", "50"}) {
    for (const char* seed : {"1", "2", "3"}) {
      EXPECT_NE(list.out.find("metro.s1.nsc_" + ratio + ".t" + seed + " (method)"),
                std::string::npos)
          << list.out;
    }
    EXPECT_NE(list.out.find("--nsc-sample-ratio 0." + ratio.substr(0, 1)), std::string::npos)
        << list.out;
  }
}

TEST(ExperimentInputsSmoke, NyuWithoutItsFilesIsSkippedWithExitZero) {
  const fs::path dir = FreshDir("nyu");
  const testing_dnd::RunResult run =
      RunDnd({"experiment", "run", "nyu", "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("nyu: skipped dataset nyu: labelled (nyu_depth_v2_labeled.mat) not "
                         "given; splits (the official splits.mat) not given; raw (a raw dump "
                         "scene folder) not given (dnd experiment run nyu --data "
                         "nyu.labelled=PATH,nyu.splits=PATH,nyu.raw=PATH)\n"),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("nyu: skipped (no dataset has its inputs)"), std::string::npos);
  EXPECT_NE(ReadFileToString(dir / "out" / "table.md").find("The experiment was skipped"),
            std::string::npos);
  EXPECT_EQ(ComputedCells(dir / "out"), 0u);
}

}  // namespace
}  // namespace dnd
