// `dnd bench chain` end to end on the smallest capture, through the built dnd binary: every
// stage of the chain is in chain.json, and ran or says why not. Asserts no timing.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "benchmark/child_process.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(ChainBenchSlowTest, EveryStageRanOrSaysWhyNot) {
  const fs::path dnd = fs::path(DND_BINARY_DIR) / "bin" / "dnd";
  if (!fs::exists(dnd)) GTEST_SKIP() << dnd << " is not built";
  const fs::path dir = fs::temp_directory_path() / "dnd_chain_bench_slow_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const ChildUsage bad = RunChildProcess(
      {dnd.string(), "bench", "chain", "--out", (dir / "bad").string(), "--seed", "20"},
      dir / "bad.log");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(ReadFileToString(dir / "bad.log").find("reserved"), std::string::npos);

  const ChildUsage usage =
      RunChildProcess({dnd.string(), "bench", "chain", "--frames", "10", "--train-steps", "2",
                       "--out", (dir / "chain").string()},
                      dir / "chain.log");
  ASSERT_EQ(usage.exit_code, 0) << ReadFileToString(dir / "chain.log");
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir / "chain" / "chain.json"));
  EXPECT_EQ(j["schema"], "dnd.bench_chain");
  std::set<std::string> names;
  for (const nlohmann::json& stage : j["stages"]) {
    const std::string name = stage["name"];
    names.insert(name);
    if (stage["ran"].get<bool>()) {
      EXPECT_GT(stage["work"].get<double>(), 0) << name;
      EXPECT_GT(stage["per_s"].get<double>(), 0) << name;
      EXPECT_GE(stage["wall_s"].get<double>(), 0) << name;
      EXPECT_FALSE(stage["unit"].get<std::string>().empty()) << name;
    } else {
      EXPECT_FALSE(stage["skipped"].get<std::string>().empty()) << name;
    }
    for (const nlohmann::json& peer : stage["peers"]) {
      if (peer["ran"].get<bool>()) {
        EXPECT_GT(peer["ratio"].get<double>(), 0) << name << " " << peer["name"];
      } else {
        EXPECT_FALSE(peer["skipped"].get<std::string>().empty()) << name << " " << peer["name"];
      }
    }
  }
  for (const char* stage : {"synth", "ingest", "ingest.colmap", "ingest.frames", "ingest.lidar_gt",
                            "fill.nearest", "fill.delaunay", "fill.ip_basic", "fill.bilateral",
                            "pack", "train", "predict", "eval", "report"}) {
    EXPECT_EQ(names.count(stage), 1u) << stage;
  }
  for (const nlohmann::json& stage : j["stages"]) {
    if (stage["name"] != "eval") continue;
    ASSERT_FALSE(stage["peers"].empty());
    EXPECT_EQ(stage["peers"][0]["name"], "own_kernel");
    EXPECT_TRUE(stage["peers"][0]["ran"].get<bool>()) << stage["peers"][0].dump();
  }
  EXPECT_TRUE(fs::exists(dir / "chain" / "chain.md"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd
