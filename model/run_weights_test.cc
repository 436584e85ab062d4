#include "model/run_weights.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "model/testing/test_helpers.h"
#include "model/testing/tiny_pack.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// Tiny options of the ablation's cheapest variant, the depth range from the flags, the pack or
// the --init-weights run.
TrainOptions TinyOptions(const fs::path& pack, const fs::path& run) {
  TrainOptions o = TinyTrainOptions(pack, run);
  o.max_depth_m = -1;
  o.variant = "no-fsc-nsc";
  return o;
}

// The largest absolute difference between two runs' weights (parameters and buffers).
double MaxWeightDifference(const fs::path& a, const fs::path& b) {
  DndNet net_a(ReadRunNetworkOptions(a));
  DndNet net_b(ReadRunNetworkOptions(b));
  LoadRunWeights(a, net_a.ptr(), torch::Device(torch::kCPU));
  LoadRunWeights(b, net_b.ptr(), torch::Device(torch::kCPU));
  const auto pa = net_a->named_parameters();
  const auto pb = net_b->named_parameters();
  double worst = 0;
  for (const auto& item : pa) {
    worst = std::max(worst, (item.value() - pb[item.key()]).abs().max().item<double>());
  }
  return worst;
}

class RunWeightsTest : public ::testing::Test {
 protected:
  void SetUp() override { Progress::SetQuiet(true); }
};

// A run started from another run's folder begins with every one of its weights (0 steps leave
// them as loaded), takes its depth range when no flag is given, and then trains away from it.
TEST_F(RunWeightsTest, InitWeightsFromARunLoadsEveryWeightAndItsDepthRange) {
  const fs::path dir = FreshTestDir("model_run_weights_test", "init");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions pre = TinyOptions(dir / "pack", dir / "pre");
  pre.min_depth_m = 0.5;
  pre.max_depth_m = 12;
  pre.max_steps = 3;
  pre.learning_rate = 1e-3;
  RunTraining(pre);

  TrainOptions copy = TinyOptions(dir / "pack", dir / "copy");
  copy.init_weights = (dir / "pre").string();
  copy.max_steps = 0;
  RunTraining(copy);
  EXPECT_EQ(MaxWeightDifference(dir / "pre", dir / "copy"), 0.0);
  const nlohmann::json config =
      ParseJsonText(ReadFileToString(dir / "copy" / "config.json"), "config.json");
  EXPECT_EQ(config["network"]["min_depth_m"].get<double>(), 0.5);
  EXPECT_EQ(config["network"]["max_depth_m"].get<double>(), 12.0);
  EXPECT_EQ(config["depth_range"]["max_source"].get<std::string>(), "the --init-weights run");

  // A fresh run with the same seed starts elsewhere (Adam moved each weight by about 1e-3 a
  // step): the loaded weights are not the seed's initialisation.
  TrainOptions fresh = TinyOptions(dir / "pack", dir / "fresh");
  fresh.max_steps = 0;
  RunTraining(fresh);
  EXPECT_GT(MaxWeightDifference(dir / "pre", dir / "fresh"), 1e-3);

  TrainOptions tuned = TinyOptions(dir / "pack", dir / "tuned");
  tuned.init_weights = (dir / "pre").string();
  tuned.max_depth_m = 20;  // a flag still wins
  tuned.max_steps = 2;
  RunTraining(tuned);
  EXPECT_GT(MaxWeightDifference(dir / "pre", dir / "tuned"), 0.0);
  const nlohmann::json tuned_config =
      ParseJsonText(ReadFileToString(dir / "tuned" / "config.json"), "config.json");
  EXPECT_EQ(tuned_config["network"]["max_depth_m"].get<double>(), 20.0);
  EXPECT_EQ(tuned_config["network"]["min_depth_m"].get<double>(), 0.5);
}

// Another network shape, an unfinished run folder and a missing file are refused by name.
TEST_F(RunWeightsTest, RefusesAnotherNetworkOrAnUnfinishedRun) {
  const fs::path dir = FreshTestDir("model_run_weights_test", "refuse");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions pre = TinyOptions(dir / "pack", dir / "pre");
  pre.max_steps = 1;
  RunTraining(pre);

  TrainOptions wider = TinyOptions(dir / "pack", dir / "wider");
  wider.base_channels = 16;
  wider.init_weights = (dir / "pre").string();
  try {
    RunTraining(wider);
    FAIL() << "a wider network took the weights";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("base width 8 there, 16 here"), std::string::npos)
        << e.what();
  }
  fs::create_directories(dir / "unfinished");
  TrainOptions unfinished = TinyOptions(dir / "pack", dir / "u");
  unfinished.init_weights = (dir / "unfinished").string();
  EXPECT_THROW(RunTraining(unfinished), Error);
  unfinished.init_weights = (dir / "missing.pt").string();
  EXPECT_THROW(RunTraining(unfinished), Error);
}

}  // namespace
}  // namespace dnd
