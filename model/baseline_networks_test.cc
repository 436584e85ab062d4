#include "model/baseline_networks.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "model/testing/test_helpers.h"
#include "model/testing/tiny_pack.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/npy.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJsonFile(const fs::path& path) {
  return ParseJsonText(ReadFileToString(path), path.string());
}

// The "depth" column (L_d) of every line of RUN/log.csv.
std::vector<double> DepthLosses(const fs::path& run) {
  std::ifstream log(run / "log.csv");
  std::string line;
  std::getline(log, line);
  std::vector<double> losses;
  while (std::getline(log, line)) {
    std::stringstream row(line);
    std::string field;
    for (int i = 0; i <= 4; ++i) std::getline(row, field, ',');
    losses.push_back(std::stod(field));
  }
  return losses;
}

NetworkOptions TinyNetwork() {
  NetworkOptions n;
  std::tie(n.resnet_layers, n.base_channels, n.max_depth_m) = std::make_tuple(18, 8, 10.0);
  return n;
}

// Sparse depth (2, 1, h, w) with 300 points per sample at depths 1 .. 9 m.
torch::Tensor RandomSparse(int64_t h = 32, int64_t w = 48) {
  torch::manual_seed(3);
  torch::Tensor sparse = torch::zeros({2, 1, h, w});
  for (int b = 0; b < 2; ++b) {
    const torch::Tensor index = torch::randperm(h * w).narrow(0, 0, 300);
    sparse[b].view({-1}).index_put_({index}, 1 + 8 * torch::rand({300}));
  }
  return sparse;
}

class BaselineNetworksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::SetQuiet(true);
    torch::set_num_threads(1);
  }
};

// The completion's input never holds a held-out point; kept and held-out points make up the
// sparse input exactly; the draw depends on the seed alone.
TEST_F(BaselineNetworksTest, HeldOutPointsAreNotInTheCompletionInput) {
  const torch::Tensor sparse = RandomSparse();
  const SparseHoldout split = HoldOutSparse(sparse, 0.5, {11, 12});
  const torch::Tensor held = split.held_out > 0;
  const torch::Tensor kept = split.input > 0;
  EXPECT_EQ(torch::logical_and(held, kept).sum().item<int64_t>(), 0);
  EXPECT_TRUE(torch::equal(split.input + split.held_out, sparse));
  for (int b = 0; b < 2; ++b) {
    const int64_t n = held[b].sum().item<int64_t>();
    EXPECT_GT(n, 100) << b;  // 150 expected of 300
    EXPECT_LT(n, 200) << b;
  }
  EXPECT_TRUE(torch::equal(HoldOutSparse(sparse, 0.5, {11, 12}).input, split.input));
  EXPECT_FALSE(torch::equal(HoldOutSparse(sparse, 0.5, {11, 13}).input, split.input));
  // A sample's draw does not depend on the other samples of its batch.
  const SparseHoldout alone = HoldOutSparse(sparse.narrow(0, 1, 1), 0.5, {12});
  EXPECT_TRUE(torch::equal(alone.input[0], split.input[1]));
  EXPECT_TRUE(torch::equal(HoldOutSparse(sparse, 0.0, {11, 12}).input, sparse));
  EXPECT_THROW(HoldOutSparse(sparse, 1.0, {11, 12}), Error);
  EXPECT_THROW(HoldOutSparse(sparse, 0.5, {11}), Error);
}

// Normalized convolution: values where the confidence is 0 change nothing, a constant input
// comes out as that constant (plus the bias), and the confidence falls away from the points.
TEST_F(BaselineNetworksTest, NormalizedConvolutionIgnoresPixelsWithoutConfidence) {
  torch::manual_seed(0);
  NormalizedConv conv(1, 3, 5);
  const torch::Tensor sparse = RandomSparse();
  const torch::Tensor c = (sparse > 0).to(torch::kFloat);
  const auto [x, out_c] = conv->forward(sparse, c);
  const torch::Tensor noisy = sparse + (1 - c) * 100 * torch::rand_like(sparse);
  EXPECT_TRUE(torch::allclose(conv->forward(noisy, c).first, x, 1e-5, 1e-5));
  const torch::Tensor constant = conv->forward(torch::full_like(sparse, 2.5), c).first;
  const torch::Tensor seen = out_c > 0;
  EXPECT_NEAR(constant.masked_select(seen).min().item<double>(), 2.5, 1e-4);
  EXPECT_NEAR(constant.masked_select(seen).max().item<double>(), 2.5, 1e-4);
  EXPECT_GE(out_c.min().item<double>(), 0.0);
  EXPECT_LE(out_c.max().item<double>(), 1.0 + 1e-6);
  // One point: the confidence reaches its 5x5 window and no further.
  torch::Tensor one = torch::zeros({1, 1, 16, 16});
  one[0][0][8][8] = 1;
  const torch::Tensor reach = conv->forward(one * 3, one).second > 0;
  EXPECT_EQ(reach.sum().item<int64_t>(), 3 * 25);
  EXPECT_TRUE(reach.index({0, torch::indexing::Slice(), torch::indexing::Slice(6, 11),
                           torch::indexing::Slice(6, 11)})
                  .all()
                  .item<bool>());
}

// supervised_mono ignores the sparse input; completion and dnd use it.
TEST_F(BaselineNetworksTest, OnlyTheMonocularNetworkIgnoresTheSparseInput) {
  const torch::Tensor rgb = torch::rand({2, 3, 64, 64});
  const torch::Tensor sparse = RandomSparse(64, 64);
  for (const std::string method : {"supervised_mono", "completion", "dnd"}) {
    torch::manual_seed(1);
    DepthNetwork net = MakeDepthNetwork(method, TinyNetwork());
    net.module->eval();
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> with = net.forward(rgb, sparse);
    ASSERT_EQ(with.size(), 4u) << method;
    EXPECT_EQ(with[0].sizes(), (std::vector<int64_t>{2, 1, 64, 64})) << method;
    EXPECT_EQ(with[3].sizes(), (std::vector<int64_t>{2, 1, 8, 8})) << method;
    const bool same = torch::equal(net.forward(rgb, torch::zeros_like(sparse))[0], with[0]);
    EXPECT_EQ(same, method == "supervised_mono") << method;
    EXPECT_EQ(net.rgb_encoder.is_empty(), method == "completion") << method;
  }
  EXPECT_THROW(MakeDepthNetwork("bts", TinyNetwork()), Error);
}

// Each baseline trains in the same trainer (log.csv, checkpoints, --max-steps, --resume), its
// L_d falls on a fixed batch of two frames, and `dnd predict` rebuilds its network from
// config.json and names the method in pred.json.
TEST_F(BaselineNetworksTest, EachBaselineTrainsResumesAndPredicts) {
  for (const std::string method : {"completion", "supervised_mono"}) {
    const fs::path dir = FreshTestDir("model_baseline_networks_test", method);
    WriteTinyPack(dir / "pack", "train", 2, 64, 64, 64, 64);
    TrainOptions o;
    o.method = method;
    o.pack_dir = (dir / "pack").string();
    o.run_dir = (dir / "run").string();
    std::tie(o.resnet_layers, o.base_channels, o.batch, o.threads, o.epochs) =
        std::make_tuple(18, 8, 2, 1, 100);
    std::tie(o.max_depth_m, o.learning_rate, o.max_steps) = std::make_tuple(10.0, 1e-3, 12);
    EXPECT_EQ(RunTraining(o).steps, 12) << method;
    const nlohmann::json config = ReadJsonFile(dir / "run" / "config.json");
    EXPECT_EQ(config["method"].get<std::string>(), method);
    EXPECT_EQ(config["kind"].get<std::string>(), "metric_depth");
    EXPECT_EQ(config["network"]["use_depth_encoder"].get<bool>(), method == "completion");
    EXPECT_EQ(config.contains("holdout_share"), method == "completion");
    EXPECT_EQ(config["weights"]["photometric"].get<double>(), 0.0);
    const std::vector<double> losses = DepthLosses(dir / "run");
    ASSERT_EQ(losses.size(), 12u) << method;
    EXPECT_GT(losses.front(), 0.0) << method;
    EXPECT_LT(losses.back(), 0.75 * losses.front()) << method << ": " << losses.back();
    o.max_steps = 14;
    o.resume = true;
    EXPECT_EQ(RunTraining(o).steps, 14) << method;
    EXPECT_EQ(CountLines(dir / "run" / "log.csv"), 15) << method;

    WriteTinyPack(dir / "test_pack", "test", 2, 64, 64, 80, 60);
    PredictOptions p;
    p.threads = 1;
    p.model_dir = (dir / "run").string();
    p.pack_dir = (dir / "test_pack").string();
    p.out_dir = (dir / "pred").string();
    EXPECT_EQ(RunPrediction(p).frames, 2);
    const NpyArray depth = ReadNpy(dir / "pred" / "depth.npy");
    EXPECT_EQ(depth.shape, (std::vector<int64_t>{2, 60, 80}));
    const nlohmann::json pred = ReadJsonFile(dir / "pred" / "pred.json");
    EXPECT_EQ(pred["method"].get<std::string>(), method);
    EXPECT_EQ(pred["training_method"].get<std::string>(), method);
    EXPECT_EQ(pred["kind"].get<std::string>(), "metric_depth");
  }
}

TEST_F(BaselineNetworksTest, RefusesDndOnlyOptionsForTheBaselines) {
  TrainOptions o;
  o.pack_dir = "p";
  o.run_dir = "r";
  o.method = "bts";
  EXPECT_THROW(o.Check(), Error);
  o.method = "completion";
  o.Check();
  o.variant = "ph-only";
  EXPECT_THROW(o.Check(), Error);
  o.variant = "full";
  o.preset = "paper";
  EXPECT_THROW(o.Check(), Error);
  o.preset = "none";
  o.init_weights = "resnet18.pt";
  EXPECT_THROW(o.Check(), Error);
  o.init_weights.clear();
  o.holdout_share = 1.0;
  EXPECT_THROW(o.Check(), Error);
  o.method = "supervised_mono";
  o.holdout_share = 0.5;
  o.init_weights = "resnet18.pt";  // its RGB encoder is DnD's
  o.Check();
}

}  // namespace
}  // namespace dnd
