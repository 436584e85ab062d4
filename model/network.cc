#include "model/network.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {
namespace nn = torch::nn;
namespace {

nn::Conv2d Conv(int in, int out, int kernel, int stride, int padding, bool bias) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(bias));
}

// Reflection-padded 3x3 convolution followed by ELU (the decoder's block).
nn::Sequential ConvElu(int in, int out) {
  return nn::Sequential(nn::ReflectionPad2d(1), Conv(in, out, 3, 1, 0, true), nn::ELU());
}

nn::Sequential ResLayer(int in, int out, int blocks, int stride) {
  nn::Sequential layer;
  layer->push_back(BasicBlock(in, out, stride));
  for (int i = 1; i < blocks; ++i) layer->push_back(BasicBlock(out, out, 1));
  return layer;
}

std::string ArchiveKey(const std::string& name) {
  std::string key;
  for (char c : name) {
    if (c == '.') {
      key += "__";
    } else {
      key += c;
    }
  }
  return key;
}

std::string ShapeText(const torch::Tensor& t) {
  std::vector<std::string> parts;
  for (int64_t s : t.sizes()) parts.push_back(std::to_string(s));
  return "(" + Join(parts, ", ") + ")";
}

}  // namespace

void NetworkOptions::Check() const {
  dnd::Check(resnet_layers == 18 || resnet_layers == 34, "--resnet must be 18 or 34, got ",
             resnet_layers);
  dnd::Check(base_channels >= 4 && base_channels % 4 == 0,
             "base channels must be a positive multiple of 4, got ", base_channels);
  dnd::Check(min_depth_m > 0 && max_depth_m > min_depth_m,
             "need 0 < --min-depth < --max-depth, got ", min_depth_m, " and ", max_depth_m);
  dnd::Check(sparse_input == "range" || sparse_input == "log",
             "--sparse-input must be range or log, got '", sparse_input, "'");
}

BasicBlockImpl::BasicBlockImpl(int in, int out, int stride) {
  conv1 = register_module("conv1", Conv(in, out, 3, stride, 1, false));
  bn1 = register_module("bn1", nn::BatchNorm2d(out));
  conv2 = register_module("conv2", Conv(out, out, 3, 1, 1, false));
  bn2 = register_module("bn2", nn::BatchNorm2d(out));
  if (stride != 1 || in != out) {
    downsample = register_module(
        "downsample", nn::Sequential(Conv(in, out, 1, stride, 0, false), nn::BatchNorm2d(out)));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = torch::relu(bn1(conv1(x)));
  y = bn2(conv2(y));
  const torch::Tensor shortcut = downsample ? downsample->forward(x) : x;
  return torch::relu(y + shortcut);
}

ResNetEncoderImpl::ResNetEncoderImpl(int layers, int base) {
  const std::vector<int> blocks =
      layers == 18 ? std::vector<int>{2, 2, 2, 2} : std::vector<int>{3, 4, 6, 3};
  conv1 = register_module("conv1", Conv(3, base, 7, 2, 3, false));
  bn1 = register_module("bn1", nn::BatchNorm2d(base));
  layer1 = register_module("layer1", ResLayer(base, base, blocks[0], 1));
  layer2 = register_module("layer2", ResLayer(base, 2 * base, blocks[1], 2));
  layer3 = register_module("layer3", ResLayer(2 * base, 4 * base, blocks[2], 2));
  layer4 = register_module("layer4", ResLayer(4 * base, 8 * base, blocks[3], 2));
  channels_ = {base, base, 2 * base, 4 * base, 8 * base};
}

std::vector<torch::Tensor> ResNetEncoderImpl::forward(const torch::Tensor& rgb) {
  std::vector<torch::Tensor> features;
  features.push_back(torch::relu(bn1(conv1(rgb))));
  torch::Tensor x = torch::max_pool2d(features.back(), 3, 2, 1);
  features.push_back(layer1->forward(x));
  features.push_back(layer2->forward(features.back()));
  features.push_back(layer3->forward(features.back()));
  features.push_back(layer4->forward(features.back()));
  return features;
}

DepthEncoderImpl::DepthEncoderImpl(int base) {
  const int c0 = base / 4;
  const int c1 = base / 2;
  block1 = register_module(
      "block1", nn::Sequential(Conv(2, c0, 3, 2, 1, false), nn::BatchNorm2d(c0), nn::ReLU()));
  block2 = register_module(
      "block2", nn::Sequential(Conv(c0, c1, 3, 2, 1, false), nn::BatchNorm2d(c1), nn::ReLU()));
  res1 = register_module("res1", BasicBlock(c1, base, 2));
  res2 = register_module("res2", BasicBlock(base, 2 * base, 2));
  res3 = register_module("res3", BasicBlock(2 * base, 4 * base, 2));
  channels_ = {c0, c1, base, 2 * base, 4 * base};
}

std::vector<torch::Tensor> DepthEncoderImpl::forward(const torch::Tensor& input) {
  std::vector<torch::Tensor> features;
  features.push_back(block1->forward(input));
  features.push_back(block2->forward(features.back()));
  features.push_back(res1->forward(features.back()));
  features.push_back(res2->forward(features.back()));
  features.push_back(res3->forward(features.back()));
  return features;
}

DepthDecoderImpl::DepthDecoderImpl(const std::vector<int64_t>& encoder_channels, int base) {
  // Monodepth2's widths (16, 32, 64, 128, 256) for base 64; never under 8 channels, which
  // would let the full-resolution stage collapse to a constant in small test networks.
  const std::vector<int> dec = {std::max(8, base / 4), std::max(8, base / 2), base, 2 * base,
                                4 * base};
  upconv0.resize(5);
  upconv1.resize(5);
  for (int i = 4; i >= 0; --i) {
    const int in0 = i == 4 ? static_cast<int>(encoder_channels[4]) : dec[i + 1];
    upconv0[i] = register_module("upconv" + std::to_string(i) + "_0", ConvElu(in0, dec[i]));
    const int in1 = dec[i] + (i > 0 ? static_cast<int>(encoder_channels[i - 1]) : 0);
    upconv1[i] = register_module("upconv" + std::to_string(i) + "_1", ConvElu(in1, dec[i]));
  }
  for (int s = 0; s < 4; ++s) {
    dispconv.push_back(
        register_module("dispconv" + std::to_string(s),
                        nn::Sequential(nn::ReflectionPad2d(1), Conv(dec[s], 1, 3, 1, 0, true))));
  }
}

std::vector<torch::Tensor> DepthDecoderImpl::forward(const std::vector<torch::Tensor>& features) {
  std::vector<torch::Tensor> outputs(4);
  torch::Tensor x = features[4];
  for (int i = 4; i >= 0; --i) {
    x = upconv0[i]->forward(x);
    x = torch::upsample_nearest2d(x, {x.size(2) * 2, x.size(3) * 2});
    if (i > 0) x = torch::cat({x, features[i - 1]}, 1);
    x = upconv1[i]->forward(x);
    if (i < 4) outputs[i] = torch::sigmoid(dispconv[i]->forward(x));
  }
  return outputs;
}

DndNetImpl::DndNetImpl(const NetworkOptions& options) : options_(options) {
  options_.Check();
  rgb_encoder =
      register_module("rgb_encoder", ResNetEncoder(options.resnet_layers, options.base_channels));
  std::vector<int64_t> channels = rgb_encoder->channels();
  if (options.use_depth_encoder) {
    depth_encoder = register_module("depth_encoder", DepthEncoder(options.base_channels));
    const std::vector<int64_t> depth_channels = depth_encoder->channels();
    for (size_t i = 0; i < channels.size(); ++i) channels[i] += depth_channels[i];
  }
  decoder = register_module("decoder", DepthDecoder(channels, options.base_channels));
  StartAtMidRange(decoder, options);
}

std::vector<torch::Tensor> DndNetImpl::forward(const torch::Tensor& rgb,
                                               const torch::Tensor& sparse) {
  dnd::Check(rgb.dim() == 4 && rgb.size(1) == 3 && rgb.size(2) % 32 == 0 && rgb.size(3) % 32 == 0 &&
                 rgb.size(2) >= 64 && rgb.size(3) >= 64,
             "the network takes RGB (B, 3, H, W) with H and W multiples of 32, at least 64, got ",
             ShapeText(rgb));
  std::vector<torch::Tensor> features = rgb_encoder->forward(NormalizeRgb(rgb));
  if (depth_encoder) {
    dnd::Check(sparse.defined() && sparse.dim() == 4 && sparse.size(1) == 1 &&
                   sparse.size(0) == rgb.size(0) && sparse.size(2) == rgb.size(2) &&
                   sparse.size(3) == rgb.size(3),
               "the depth encoder takes sparse depth (B, 1, H, W) matching the RGB ",
               ShapeText(rgb));
    const torch::Tensor valid = (sparse > 0).to(rgb.scalar_type());
    const torch::Tensor input = torch::cat({ScaleSparseDepth(sparse, options_), valid}, 1);
    const std::vector<torch::Tensor> depth_features = depth_encoder->forward(input);
    for (size_t i = 0; i < features.size(); ++i) {
      features[i] = torch::cat({features[i], depth_features[i]}, 1);
    }
  }
  return SigmoidsToInverseDepth(decoder->forward(features), options_);
}

torch::Tensor NormalizeRgb(const torch::Tensor& rgb) {
  static const float kMean[3] = {0.485f, 0.456f, 0.406f};
  static const float kStd[3] = {0.229f, 0.224f, 0.225f};
  const torch::Tensor mean =
      torch::from_blob(const_cast<float*>(kMean), {1, 3, 1, 1}).to(rgb.device(), rgb.scalar_type());
  const torch::Tensor std =
      torch::from_blob(const_cast<float*>(kStd), {1, 3, 1, 1}).to(rgb.device(), rgb.scalar_type());
  return (rgb - mean) / std;
}

torch::Tensor ScaleSparseDepth(const torch::Tensor& sparse, const NetworkOptions& options) {
  const torch::Tensor valid = (sparse > 0).to(sparse.scalar_type());
  if (options.sparse_input == "log") {
    return torch::log(torch::clamp_min(sparse, 1e-3)) * valid / std::log(100.0);
  }
  return sparse * valid / static_cast<float>(options.max_depth_m);
}

std::vector<torch::Tensor> SigmoidsToInverseDepth(std::vector<torch::Tensor> sigmoids,
                                                  const NetworkOptions& options) {
  const double min_inv = 1.0 / options.max_depth_m;
  const double max_inv = 1.0 / options.min_depth_m;
  for (torch::Tensor& s : sigmoids) s = min_inv + (max_inv - min_inv) * s;
  return sigmoids;
}

void StartAtMidRange(DepthDecoder& decoder, const NetworkOptions& options) {
  // The geometric mean of the depth range (1.41 m for 0.1 .. 20 m) instead of sigmoid(0) = 0.5,
  // which is 0.2 m: with Adam's bounded steps the full-resolution output, whose stage has the
  // fewest channels, otherwise needs thousands of steps to leave it.
  const double min_inv = 1.0 / options.max_depth_m;
  const double max_inv = 1.0 / options.min_depth_m;
  const double start =
      (1.0 / std::sqrt(options.min_depth_m * options.max_depth_m) - min_inv) / (max_inv - min_inv);
  torch::NoGradGuard no_grad;
  for (auto& disp : decoder->dispconv) {
    disp->ptr<nn::Conv2dImpl>(1)->bias.fill_(std::log(start / (1.0 - start)));
  }
}

nn::Sequential ResNetStage(int in, int out, int blocks, int stride) {
  return ResLayer(in, out, blocks, stride);
}

void SaveEncoderWeights(ResNetEncoder& encoder, const std::filesystem::path& path) {
  torch::serialize::OutputArchive archive;
  for (const auto& item : encoder->named_parameters()) {
    archive.write(ArchiveKey(item.key()), item.value().detach().cpu());
  }
  for (const auto& item : encoder->named_buffers()) {
    archive.write(ArchiveKey(item.key()), item.value().detach().cpu(), /*is_buffer=*/true);
  }
  archive.save_to(path.string());
}

void LoadEncoderWeights(ResNetEncoder& encoder, const std::filesystem::path& path) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error& e) {
    Fail(path.string(), ": cannot read the weights archive (", e.what_without_backtrace(), ")");
  }
  torch::NoGradGuard no_grad;
  auto load = [&](const std::string& name, torch::Tensor target, bool is_buffer) {
    torch::Tensor value;
    bool found = false;
    try {
      found = archive.try_read(ArchiveKey(name), value, is_buffer);
    } catch (const c10::Error&) {
      found = false;
    }
    Check(found && value.defined(), path.string(), ": tensor '", name,
          "' is missing (expected shape ", ShapeText(target), ")");
    Check(value.sizes() == target.sizes(), path.string(), ": tensor '", name, "' has shape ",
          ShapeText(value), ", the encoder needs ", ShapeText(target));
    target.copy_(value.to(target.device(), target.scalar_type()));
  };
  for (const auto& item : encoder->named_parameters()) load(item.key(), item.value(), false);
  for (const auto& item : encoder->named_buffers()) load(item.key(), item.value(), true);
}

torch::Device ParseDevice(const std::string& text) {
  if (text == "cpu") return torch::Device(torch::kCPU);
  if (text == "cuda" || StartsWith(text, "cuda:")) {
    Check(torch::cuda::is_available(), "--device ", text,
          ": this LibTorch build has no usable CUDA device");
    int index = 0;
    if (text.size() > 5) {
      const std::optional<int64_t> parsed = ParseInt64(text.substr(5));
      Check(parsed.has_value() && *parsed >= 0 &&
                *parsed < static_cast<int64_t>(torch::cuda::device_count()),
            "--device ", text, ": no such CUDA device (", torch::cuda::device_count(),
            " available)");
      index = static_cast<int>(*parsed);
    }
    return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(index));
  }
  Fail("--device must be cpu, cuda or cuda:N, got '", text, "'");
}

}  // namespace dnd
