// The learned baselines of Table 1 that `dnd train --method` trains beside DnD (README, "The
// DnD reference method", "Learned baselines"), and the network handle the trainer and the
// predictor drive whatever the method:
//   completion       the paper's DepthComple stand-in: an early-fusion encoder-decoder (Ma et
//                    al. 2019) whose sparse branch is normalized convolutions that propagate a
//                    confidence (Eldesokey et al. 2019), trained with L1 on the pack's sparse
//                    depth (the model's projected points), a seeded share of each sample's
//                    points held out of its input
//   supervised_mono  the BTS stand-in: DnD's RGB encoder and decoder without the depth encoder,
//                    metric, trained with L1 on the pack's sparse depth only
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/network.h"

namespace dnd {

// A normalized convolution with confidence propagation (Eldesokey et al. 2019): with W+ =
// softplus(weight) >= 0, x_out = conv(x c, W+) / (conv(c, W+) + eps) + bias and
// c_out = conv(c, W+) / sum(W+) (per output channel), so pixels without input (c = 0) neither
// count as depth 0 nor lower the output's scale, and c_out says how much input each output saw.
struct NormalizedConvImpl : torch::nn::Module {
  // Creates a `kernel` x `kernel` layer from `in` to `out` channels (stride 1, same size).
  NormalizedConvImpl(int in, int out, int kernel);
  // Returns (x_out, c_out) for values `x` and confidences `confidence` in [0, 1], both
  // (B, in, H, W).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                  const torch::Tensor& confidence);
  torch::Tensor weight, bias;
  int padding = 0;
};
TORCH_MODULE(NormalizedConv);

// The completion network: RGB (3x3 conv) and sparse depth (3 normalized 5x5 convolutions on
// [scaled depth, validity], their values and confidences) fused at full resolution, then a
// strided convolution and the ResNet stages (features at 1/2 ... 1/32) and DnD's decoder
// (inverse depth at 4 scales within the depth range).
struct CompletionNetImpl : torch::nn::Module {
  // Creates the network; throws dnd::Error for bad options (use_depth_encoder is ignored).
  explicit CompletionNetImpl(const NetworkOptions& options);
  // Same contract as DndNetImpl::forward: RGB in [0, 1] (B, 3, H, W), sparse depth in metres
  // (B, 1, H, W; 0 = none); returns inverse depth (1/m) at scales 1, 1/2, 1/4, 1/8.
  std::vector<torch::Tensor> forward(const torch::Tensor& rgb, const torch::Tensor& sparse);

  torch::nn::Sequential rgb_stem{nullptr}, fuse{nullptr};
  NormalizedConv nconv1{nullptr}, nconv2{nullptr}, nconv3{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
  DepthDecoder decoder{nullptr};

 private:
  NetworkOptions options_;
};
TORCH_MODULE(CompletionNet);

// A network of any method: the module (weights, checkpoints, train / eval) and its forward
// (rgb, sparse) -> inverse depth at 4 scales.
struct DepthNetwork {
  std::shared_ptr<torch::nn::Module> module;
  std::function<std::vector<torch::Tensor>(const torch::Tensor&, const torch::Tensor&)> forward;
  // The ImageNet-shaped RGB encoder that --init-weights loads (null for completion).
  ResNetEncoder rgb_encoder{nullptr};
};

// Builds the network of `method` (dnd | completion | supervised_mono); `options` as resolved by
// the trainer (supervised_mono: use_depth_encoder false). Throws dnd::Error for another method.
DepthNetwork MakeDepthNetwork(const std::string& method, const NetworkOptions& options);

// The SampleSeed stream of the completion's held-out points (FSC's coin: 1, NSC: 2).
inline constexpr uint64_t kHoldoutStream = 3;

// The completion's input and what it is not shown.
struct SparseHoldout {
  torch::Tensor input;     // (B, 1, H, W): the sparse points kept, 0 elsewhere
  torch::Tensor held_out;  // (B, 1, H, W): the points held out, 0 elsewhere
};

// Splits each sample's sparse points (B, 1, H, W; metres, 0 = none): every point is held out
// with probability `share`, drawn in raster order from a generator seeded with `seeds[b]`
// (SampleSeed(run seed, step, frame, kHoldoutStream)), so the same sample at the same step
// holds out the same points on any device and in any batch.
SparseHoldout HoldOutSparse(const torch::Tensor& sparse, double share,
                            const std::vector<uint64_t>& seeds);

}  // namespace dnd
