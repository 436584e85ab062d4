#include "model/baseline_networks.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "util/error.h"

namespace dnd {
namespace nn = torch::nn;
namespace {

namespace F = torch::nn::functional;

// Pixels without input contribute nothing; this keeps x_out finite where none is in reach.
constexpr double kNormalizedConvEps = 1e-8;

nn::Sequential ConvBnRelu(int in, int out, int stride) {
  return nn::Sequential(
      nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)),
      nn::BatchNorm2d(out), nn::ReLU());
}

}  // namespace

NormalizedConvImpl::NormalizedConvImpl(int in, int out, int kernel) : padding(kernel / 2) {
  // softplus(0.5 + N(0, 0.1)) ~ 0.97: near-uniform positive weights at the start, as the
  // paper's initialisation, which the normalisation makes independent of their scale.
  weight = register_parameter("weight", 0.5 + 0.1 * torch::randn({out, in, kernel, kernel}));
  bias = register_parameter("bias", torch::zeros({out}));
}

std::pair<torch::Tensor, torch::Tensor> NormalizedConvImpl::forward(
    const torch::Tensor& x, const torch::Tensor& confidence) {
  const torch::Tensor w = torch::softplus(weight);
  const auto options = F::Conv2dFuncOptions().padding(padding);
  const torch::Tensor numerator = F::conv2d(x * confidence, w, options);
  const torch::Tensor denominator = F::conv2d(confidence, w, options);
  const torch::Tensor value =
      numerator / (denominator + kNormalizedConvEps) + bias.view({1, -1, 1, 1});
  const torch::Tensor out_confidence = denominator / w.sum({1, 2, 3}).view({1, -1, 1, 1});
  return {value, out_confidence};
}

CompletionNetImpl::CompletionNetImpl(const NetworkOptions& options) : options_(options) {
  options_.use_depth_encoder = true;
  options_.Check();
  const int base = options.base_channels;
  const int sparse_channels = std::max(4, base / 4);  // Ma et al.: 16 depth, 48 RGB channels
  rgb_stem = register_module("rgb_stem", ConvBnRelu(3, base, 1));
  nconv1 = register_module("nconv1", NormalizedConv(1, sparse_channels, 5));
  nconv2 = register_module("nconv2", NormalizedConv(sparse_channels, sparse_channels, 5));
  nconv3 = register_module("nconv3", NormalizedConv(sparse_channels, sparse_channels, 5));
  fuse = register_module("fuse", ConvBnRelu(base + 2 * sparse_channels, base, 2));
  const std::vector<int> blocks = options.resnet_layers == 18 ? std::vector<int>{2, 2, 2, 2}
                                                              : std::vector<int>{3, 4, 6, 3};
  layer1 = register_module("layer1", ResNetStage(base, base, blocks[0], 2));
  layer2 = register_module("layer2", ResNetStage(base, 2 * base, blocks[1], 2));
  layer3 = register_module("layer3", ResNetStage(2 * base, 4 * base, blocks[2], 2));
  layer4 = register_module("layer4", ResNetStage(4 * base, 8 * base, blocks[3], 2));
  decoder = register_module(
      "decoder", DepthDecoder(std::vector<int64_t>{base, base, 2 * base, 4 * base, 8 * base}, base));
  StartAtMidRange(decoder, options_);
}

std::vector<torch::Tensor> CompletionNetImpl::forward(const torch::Tensor& rgb,
                                                      const torch::Tensor& sparse) {
  dnd::Check(rgb.dim() == 4 && rgb.size(1) == 3 && rgb.size(2) % 32 == 0 && rgb.size(3) % 32 == 0,
             "the completion network takes RGB (B, 3, H, W) with H and W multiples of 32");
  dnd::Check(sparse.defined() && sparse.dim() == 4 && sparse.size(1) == 1 &&
                 sparse.size(0) == rgb.size(0) && sparse.size(2) == rgb.size(2) &&
                 sparse.size(3) == rgb.size(3),
             "the completion network takes sparse depth (B, 1, H, W) matching the RGB");
  const torch::Tensor valid = (sparse > 0).to(rgb.scalar_type());
  auto [x, c] = nconv1->forward(ScaleSparseDepth(sparse, options_), valid);
  std::tie(x, c) = nconv2->forward(x, c);
  std::tie(x, c) = nconv3->forward(x, c);
  const torch::Tensor fused = torch::cat({rgb_stem->forward(NormalizeRgb(rgb)), x, c}, 1);
  std::vector<torch::Tensor> features = {fuse->forward(fused)};
  features.push_back(layer1->forward(features.back()));
  features.push_back(layer2->forward(features.back()));
  features.push_back(layer3->forward(features.back()));
  features.push_back(layer4->forward(features.back()));
  return SigmoidsToInverseDepth(decoder->forward(features), options_);
}

DepthNetwork MakeDepthNetwork(const std::string& method, const NetworkOptions& options) {
  DepthNetwork network;
  if (method == "completion") {
    CompletionNet net(options);
    network.module = net.ptr();
    network.forward = [net](const torch::Tensor& rgb, const torch::Tensor& sparse) mutable {
      return net->forward(rgb, sparse);
    };
    return network;
  }
  Check(method == "dnd" || method == "supervised_mono",
        "--method must be dnd, completion or supervised_mono, got '", method, "'");
  NetworkOptions resolved = options;
  if (method == "supervised_mono") resolved.use_depth_encoder = false;
  DndNet net(resolved);
  network.module = net.ptr();
  network.rgb_encoder = net->rgb_encoder;
  network.forward = [net](const torch::Tensor& rgb, const torch::Tensor& sparse) mutable {
    return net->forward(rgb, sparse);
  };
  return network;
}

SparseHoldout HoldOutSparse(const torch::Tensor& sparse, double share,
                            const std::vector<uint64_t>& seeds) {
  Check(share >= 0 && share < 1, "the held-out share must be in [0, 1), got ", share);
  Check(sparse.dim() == 4 && sparse.size(1) == 1 &&
            static_cast<size_t>(sparse.size(0)) == seeds.size(),
        "HoldOutSparse takes sparse depth (B, 1, H, W) and B seeds");
  const torch::Tensor cpu = sparse.to(torch::kCPU, torch::kFloat).contiguous();
  torch::Tensor kept = cpu.clone();
  torch::Tensor held = torch::zeros_like(cpu);
  const int64_t pixels = cpu.size(2) * cpu.size(3);
  const float* in = cpu.data_ptr<float>();
  float* keep = kept.data_ptr<float>();
  float* out = held.data_ptr<float>();
  for (int64_t b = 0; b < cpu.size(0); ++b) {
    std::mt19937_64 rng(seeds[static_cast<size_t>(b)]);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int64_t i = b * pixels; i < (b + 1) * pixels; ++i) {
      if (in[i] <= 0 || uniform(rng) >= share) continue;
      out[i] = in[i];
      keep[i] = 0;
    }
  }
  return {kept.to(sparse.device(), sparse.scalar_type()),
          held.to(sparse.device(), sparse.scalar_type())};
}

}  // namespace dnd
