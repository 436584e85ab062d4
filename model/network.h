// The DnD network: a U-Net with an RGB encoder (ResNet18/34), a depth encoder on
// [sparse depth, validity] and a decoder with inverse-depth outputs at 4 scales.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// Shape and output range of the network.
struct NetworkOptions {
  // ResNet depth of the RGB encoder: 18 or 34.
  int resnet_layers = 34;
  // Channels of the first ResNet stage (64 = the standard ResNet; smaller for tests).
  int base_channels = 64;
  // False for the `ph-only` variant (RGB only).
  bool use_depth_encoder = true;
  // Output depth range in metres: the sigmoid maps to inverse depth in [1/max, 1/min].
  double min_depth_m = 0.1;
  double max_depth_m = 20.0;
  // How the depth encoder sees a sparse depth d (metres): "range" (the paper's scaling,
  // d / max_depth_m, which changes with the range) or "log" (ln(d / 1 m) / ln(100), the same
  // for every range and as fine near as far).
  std::string sparse_input = "range";

  // Throws dnd::Error when a value is out of range.
  void Check() const;
};

// A ResNet basic block (two 3x3 convolutions and a shortcut), named as in torchvision.
struct BasicBlockImpl : torch::nn::Module {
  // Creates a block from `in` to `out` channels with the given stride.
  BasicBlockImpl(int in, int out, int stride);
  // Applies the block.
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};
};
TORCH_MODULE(BasicBlock);

// The RGB encoder: a ResNet18/34 without its classifier, parameters named as torchvision's.
struct ResNetEncoderImpl : torch::nn::Module {
  // Creates the encoder for `layers` (18 or 34) with first-stage width `base`.
  ResNetEncoderImpl(int layers, int base);
  // Returns features at 1/2, 1/4, 1/8, 1/16 and 1/32 of the input resolution.
  std::vector<torch::Tensor> forward(const torch::Tensor& rgb);
  // Returns the channels of each of the 5 features.
  std::vector<int64_t> channels() const { return channels_; }
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};

 private:
  std::vector<int64_t> channels_;
};
TORCH_MODULE(ResNetEncoder);

// The depth encoder: two conv blocks and three residual blocks on [sparse depth, validity].
struct DepthEncoderImpl : torch::nn::Module {
  // Creates the encoder with widths base/4, base/2, base, 2 base, 4 base.
  explicit DepthEncoderImpl(int base);
  // Returns features at 1/2 ... 1/32 of the input resolution.
  std::vector<torch::Tensor> forward(const torch::Tensor& input);
  // Returns the channels of each of the 5 features.
  std::vector<int64_t> channels() const { return channels_; }
  torch::nn::Sequential block1{nullptr}, block2{nullptr};
  BasicBlock res1{nullptr}, res2{nullptr}, res3{nullptr};

 private:
  std::vector<int64_t> channels_;
};
TORCH_MODULE(DepthEncoder);

// The decoder: upsampling stages with skip connections, sigmoid outputs at 4 scales.
struct DepthDecoderImpl : torch::nn::Module {
  // Creates the decoder for encoder features of `encoder_channels` (5 levels).
  DepthDecoderImpl(const std::vector<int64_t>& encoder_channels, int base);
  // Returns sigmoid maps at scales 1, 1/2, 1/4, 1/8 (index = scale exponent).
  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& features);
  std::vector<torch::nn::Sequential> upconv0, upconv1, dispconv;
};
TORCH_MODULE(DepthDecoder);

// The whole network.
struct DndNetImpl : torch::nn::Module {
  // Creates the network; throws dnd::Error for bad options.
  explicit DndNetImpl(const NetworkOptions& options);
  // Takes RGB in [0, 1] (B, 3, H, W) and sparse depth in metres, 0 = none (B, 1, H, W; ignored
  // without a depth encoder), H and W multiples of 32. Returns inverse depth (1/m) at scales
  // 1, 1/2, 1/4, 1/8 of the input (index = scale exponent), within [1/max, 1/min].
  std::vector<torch::Tensor> forward(const torch::Tensor& rgb, const torch::Tensor& sparse);
  // Returns the options it was made with.
  const NetworkOptions& options() const { return options_; }

  ResNetEncoder rgb_encoder{nullptr};
  DepthEncoder depth_encoder{nullptr};
  DepthDecoder decoder{nullptr};

 private:
  NetworkOptions options_;
};
TORCH_MODULE(DndNet);

// Returns RGB in [0, 1] (B, 3, H, W) normalised with ImageNet's mean and standard deviation.
torch::Tensor NormalizeRgb(const torch::Tensor& rgb);

// Returns sparse depth (metres, 0 = none) as a depth input sees it (options.sparse_input: range
// or log), 0 where there is no point.
torch::Tensor ScaleSparseDepth(const torch::Tensor& sparse, const NetworkOptions& options);

// Maps the decoder's sigmoids to inverse depth (1/m) in [1/max_depth_m, 1/min_depth_m].
std::vector<torch::Tensor> SigmoidsToInverseDepth(std::vector<torch::Tensor> sigmoids,
                                                  const NetworkOptions& options);

// Sets the decoder's output biases so that every output starts at the geometric mean of the
// depth range.
void StartAtMidRange(DepthDecoder& decoder, const NetworkOptions& options);

// Returns a ResNet stage: `blocks` basic blocks from `in` to `out` channels, the first strided.
torch::nn::Sequential ResNetStage(int in, int out, int blocks, int stride);

// Writes the RGB encoder's parameters and buffers to a LibTorch archive (keys are torchvision's
// names with "." replaced by "__"; model/bench/export_resnet_weights.py writes ImageNet weights
// in this form).
void SaveEncoderWeights(ResNetEncoder& encoder, const std::filesystem::path& path);

// Loads such an archive into the RGB encoder. Throws dnd::Error naming the file and the tensor
// for an unreadable archive, a missing tensor or any shape mismatch.
void LoadEncoderWeights(ResNetEncoder& encoder, const std::filesystem::path& path);

// Parses "cpu", "cuda" or "cuda:N"; throws dnd::Error for anything else or an absent GPU.
torch::Device ParseDevice(const std::string& text);

}  // namespace dnd
