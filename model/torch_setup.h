// LibTorch settings that `dnd train` and its speed test share.
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <thread>

namespace dnd {

// Puts a network's 4-D weights (the convolutions') in channels-last memory format, in place.
inline void ToChannelsLast(torch::nn::Module& net) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor& p : net.parameters()) {
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
  }
}

// Sets Torch's intra-op threads (0: the number of hardware threads).
inline void SetTorchThreads(int threads) {
  const int n =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
}

}  // namespace dnd
