#include "model/network.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "model/losses.h"
#include "util/error.h"

namespace dnd {
namespace {

NetworkOptions Tiny() {
  NetworkOptions options;
  options.resnet_layers = 18;
  options.base_channels = 8;
  options.min_depth_m = 0.5;
  options.max_depth_m = 10.0;
  return options;
}

TEST(NetworkTest, OutputsFourScalesWithinTheDepthRange) {
  torch::manual_seed(0);
  DndNet net(Tiny());
  const std::vector<torch::Tensor> inv =
      net->forward(torch::rand({2, 3, 64, 96}), torch::rand({2, 1, 64, 96}) * 5);
  ASSERT_EQ(inv.size(), 4u);
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(inv[s].sizes(), (std::vector<int64_t>{2, 1, 64 >> s, 96 >> s}));
    EXPECT_GE(inv[s].min().item<double>(), 1.0 / 10.0 - 1e-6);
    EXPECT_LE(inv[s].max().item<double>(), 1.0 / 0.5 + 1e-6);
  }
  EXPECT_THROW(net->forward(torch::rand({1, 3, 60, 96}), torch::rand({1, 1, 60, 96})), Error);
}

TEST(NetworkTest, ResNet34HasTheTorchvisionLayout) {
  NetworkOptions options;
  options.use_depth_encoder = false;
  DndNet net(options);
  int64_t encoder_parameters = 0;
  for (const auto& p : net->rgb_encoder->parameters()) encoder_parameters += p.numel();
  // torchvision's resnet34 without its fc layer (21,797,672 - 513,000).
  EXPECT_EQ(encoder_parameters, 21284672);
  EXPECT_TRUE(net->rgb_encoder->named_parameters().contains("layer3.5.conv2.weight"));
  EXPECT_TRUE(net->rgb_encoder->named_parameters().contains("layer2.0.downsample.0.weight"));
  EXPECT_FALSE(net->depth_encoder);
}

TEST(NetworkTest, GradientsReachBothEncoders) {
  torch::manual_seed(0);
  DndNet net(Tiny());
  torch::Tensor sparse = torch::zeros({2, 1, 64, 64});
  sparse.index_put_({torch::indexing::Slice(), 0,
                     torch::indexing::Slice(torch::indexing::None, torch::indexing::None, 4),
                     torch::indexing::Slice(torch::indexing::None, torch::indexing::None, 4)},
                    3.0);
  const std::vector<torch::Tensor> inv = net->forward(torch::rand({2, 3, 64, 64}), sparse);
  SparseDepthLoss(1.0 / inv[0], sparse).Mean().backward();
  const torch::Tensor rgb_grad = net->rgb_encoder->conv1->weight.grad();
  const torch::Tensor depth_grad =
      net->depth_encoder->block1->ptr<torch::nn::Conv2dImpl>(0)->weight.grad();
  ASSERT_TRUE(rgb_grad.defined());
  ASSERT_TRUE(depth_grad.defined());
  EXPECT_GT(rgb_grad.abs().sum().item<double>(), 0);
  EXPECT_GT(depth_grad.abs().sum().item<double>(), 0);
}

// --sparse-input log: the depth encoder sees ln(d) / ln(100), the same whatever the depth
// range, so two networks with the same weights but ranges up to 20 m and 80 m map a sparse
// input to the same sigmoid (the range scaling gives different ones); a bad name is refused.
TEST(NetworkTest, LogSparseInputDoesNotDependOnTheRange) {
  auto sigmoid_of = [](const std::string& sparse_input, double max_depth_m) {
    NetworkOptions options = Tiny();
    options.sparse_input = sparse_input;
    options.max_depth_m = max_depth_m;
    torch::manual_seed(0);
    DndNet net(options);
    net->eval();
    torch::manual_seed(1);
    const torch::Tensor rgb = torch::rand({1, 3, 64, 64});
    const torch::Tensor sparse =
        torch::rand({1, 1, 64, 64}) * 10 * (torch::rand({1, 1, 64, 64}) < 0.1).to(torch::kFloat);
    const double min_inv = 1.0 / max_depth_m, max_inv = 1.0 / options.min_depth_m;
    return (net->forward(rgb, sparse)[0] - min_inv) / (max_inv - min_inv);
  };
  // The bias start differs with the range; compare the maps after removing their means.
  auto centred = [](const torch::Tensor& t) { return t - t.mean(); };
  const torch::Tensor log20 = sigmoid_of("log", 20), log80 = sigmoid_of("log", 80);
  const torch::Tensor range20 = sigmoid_of("range", 20), range80 = sigmoid_of("range", 80);
  EXPECT_LT((centred(torch::logit(log20)) - centred(torch::logit(log80))).abs().max().item<double>(),
            1e-5);
  EXPECT_GT(
      (centred(torch::logit(range20)) - centred(torch::logit(range80))).abs().max().item<double>(),
      1e-3);
  NetworkOptions bad = Tiny();
  bad.sparse_input = "linear";
  EXPECT_THROW(DndNet{bad}, Error);
}

TEST(NetworkTest, OverfitsOneBatch) {
  torch::manual_seed(3);
  DndNet net(Tiny());
  // Target: a ramp in depth (1.5 m to 6 m) that the image shows as brightness (plus noise),
  // sparse input on a grid, dense supervision.
  const torch::Tensor ramp =
      torch::linspace(1.5, 6.0, 64).view({1, 1, 1, 64}).expand({2, 1, 64, 64}).contiguous();
  const torch::Tensor rgb = (ramp / 6.0).expand({2, 3, 64, 64}) + 0.1 * torch::rand({2, 3, 64, 64});
  torch::Tensor sparse = torch::zeros_like(ramp);
  using torch::indexing::Slice;
  sparse.index_put_(
      {Slice(), Slice(), Slice(torch::indexing::None, torch::indexing::None, 8),
       Slice(torch::indexing::None, torch::indexing::None, 8)},
      ramp.index({Slice(), Slice(), Slice(torch::indexing::None, torch::indexing::None, 8),
                  Slice(torch::indexing::None, torch::indexing::None, 8)}));
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(2e-3));
  double first = 0, last = 0;
  for (int step = 0; step < 100; ++step) {
    adam.zero_grad();
    const std::vector<torch::Tensor> inv = net->forward(rgb, sparse);
    const torch::Tensor loss = SparseDepthLoss(1.0 / inv[0], ramp).Mean();
    loss.backward();
    adam.step();
    if (step == 0) first = loss.item<double>();
    last = loss.item<double>();
  }
  std::printf("overfit one batch: L1 %.4f m -> %.4f m in 100 steps\n", first, last);
  EXPECT_LT(last, 0.2 * first);
  EXPECT_LT(last, 0.3);
}

TEST(NetworkTest, EncoderWeightsRoundTripAndRejectShapeMismatches) {
  const std::filesystem::path dir = std::filesystem::path(DND_BINARY_DIR) / "model_network_test";
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "encoder.pt";
  torch::manual_seed(4);
  ResNetEncoder a(18, 8);
  SaveEncoderWeights(a, path);
  torch::manual_seed(5);
  ResNetEncoder b(18, 8);
  EXPECT_FALSE(torch::equal(a->conv1->weight, b->conv1->weight));
  LoadEncoderWeights(b, path);
  EXPECT_TRUE(torch::equal(a->conv1->weight, b->conv1->weight));
  EXPECT_TRUE(torch::equal(a->layer4->named_parameters()["1.bn2.bias"],
                           b->layer4->named_parameters()["1.bn2.bias"]));
  ResNetEncoder wider(18, 16);
  try {
    LoadEncoderWeights(wider, path);
    FAIL() << "a shape mismatch must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has shape"), std::string::npos) << e.what();
  }
  ResNetEncoder deeper(34, 8);
  EXPECT_THROW(LoadEncoderWeights(deeper, path), Error);  // layer1.2.* missing
  EXPECT_THROW(LoadEncoderWeights(b, dir / "missing.pt"), Error);
}

TEST(NetworkTest, ParsesDevices) {
  EXPECT_TRUE(ParseDevice("cpu").is_cpu());
  EXPECT_THROW(ParseDevice("gpu"), Error);
  if (!torch::cuda::is_available()) {
    EXPECT_THROW(ParseDevice("cuda:0"), Error);
  }
}

}  // namespace
}  // namespace dnd
