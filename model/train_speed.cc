// `dnd train --speed-test` (declared in model/trainer.h): the network alone on random inputs.
#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <vector>

#include "model/losses.h"
#include "model/network.h"
#include "model/torch_setup.h"
#include "model/trainer.h"

namespace dnd {

std::pair<double, double> RunSpeedTest(const SpeedTestOptions& o) {
  const torch::Device device = ParseDevice(o.device);
  SetTorchThreads(o.threads);
  torch::manual_seed(0);
  NetworkOptions options;
  options.resnet_layers = o.resnet_layers;
  DndNet net(options);
  net->to(device);
  const at::MemoryFormat format =
      o.channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  if (o.channels_last) ToChannelsLast(*net);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-4));
  const torch::Tensor rgb =
      torch::rand({o.batch, 3, o.height, o.width}).to(device).contiguous(format);
  const torch::Tensor sparse =
      (torch::rand({o.batch, 1, o.height, o.width}) * 10 *
       (torch::rand({o.batch, 1, o.height, o.width}) < 0.01).to(torch::kFloat))
          .to(device)
          .contiguous(format);
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  auto sync = [&] {
    if (device.is_cuda()) torch::cuda::synchronize();
  };
  // One step; returns the seconds of forward + loss, backward and the Adam update.
  auto train_step = [&]() -> std::array<double, 3> {
    Clock::time_point t = Clock::now();
    optimizer.zero_grad();
    const std::vector<torch::Tensor> inv = net->forward(rgb, sparse);
    torch::Tensor loss = torch::zeros({}, rgb.options());
    for (const torch::Tensor& s : inv) {
      loss = loss + SparseDepthLoss(1.0 / UpsampleTo(s, o.height, o.width), sparse).Mean();
    }
    sync();
    const double forward_s = since(t);
    t = Clock::now();
    loss.backward();
    sync();
    const double backward_s = since(t);
    t = Clock::now();
    optimizer.step();
    sync();
    return {forward_s, backward_s, since(t)};
  };
  // The median step time (not the mean) so that a busy machine's occasional stalls do not
  // decide the figure; speed.py measures the same way.
  auto median_seconds = [](std::vector<double> seconds) {
    std::sort(seconds.begin(), seconds.end());
    const size_t n = seconds.size();
    return n % 2 == 1 ? seconds[n / 2] : 0.5 * (seconds[n / 2 - 1] + seconds[n / 2]);
  };
  net->train();
  train_step();  // warm-up
  std::vector<double> step_seconds;
  std::array<std::vector<double>, 3> phase_seconds;
  for (int i = 0; i < o.steps; ++i) {
    const std::array<double, 3> phases = train_step();
    step_seconds.push_back(phases[0] + phases[1] + phases[2]);
    for (int k = 0; k < 3; ++k) phase_seconds[k].push_back(phases[k]);
  }
  const double images_per_s = o.batch / median_seconds(step_seconds);

  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor rgb1 =
      torch::rand({1, 3, o.infer_height, o.infer_width}).to(device).contiguous(format);
  const torch::Tensor sparse1 =
      torch::zeros({1, 1, o.infer_height, o.infer_width}).to(device).contiguous(format);
  net->forward(rgb1, sparse1);
  if (device.is_cuda()) torch::cuda::synchronize();
  std::vector<double> infer_seconds;
  for (int i = 0; i < o.infer_runs; ++i) {
    const Clock::time_point start = Clock::now();
    const torch::Tensor depth = 1.0 / net->forward(rgb1, sparse1)[0];
    sync();
    infer_seconds.push_back(since(start));
  }
  const double infer_ms = 1000.0 * median_seconds(infer_seconds);
  int64_t parameters = 0;
  for (const torch::Tensor& p : net->parameters()) parameters += p.numel();
  std::printf(
      "speed (C++ LibTorch %s, %s, %d threads, %lld parameters, %s): ResNet%d train %dx%d batch "
      "%d: %.3f images/s (median of %d steps); inference %dx%d batch 1: %.1f ms/image (median of "
      "%d runs)\n",
      TORCH_VERSION, o.device.c_str(), torch::get_num_threads(), static_cast<long long>(parameters),
      o.channels_last ? "channels-last" : "contiguous", o.resnet_layers, o.width, o.height, o.batch,
      images_per_s, o.steps, o.infer_width, o.infer_height, infer_ms, o.infer_runs);
  std::printf("  median ms per train step: forward+loss %.1f, backward %.1f, adam %.1f\n",
              1000 * median_seconds(phase_seconds[0]), 1000 * median_seconds(phase_seconds[1]),
              1000 * median_seconds(phase_seconds[2]));
  return {images_per_s, infer_ms};
}

}  // namespace dnd
