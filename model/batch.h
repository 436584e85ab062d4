// Training and test batches made from an in-memory pack, and a threaded prefetching loader.
#pragma once

#include <torch/torch.h>

#include <array>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "pack/pack_format.h"

namespace dnd {

// The tensors of B centre frames and their neighbours k = 0 (t-1) and 1 (t+1). Missing
// neighbours have zero images and flow, identity poses and nb_valid false.
struct Batch {
  std::vector<int64_t> frames;  // pack indices of the centres
  torch::Tensor rgb;            // float (B, 3, H, W) in [0, 1]
  torch::Tensor sparse;         // float (B, 1, H, W) metres, 0 = none
  torch::Tensor instances;      // uint8 (B, 1, H, W), 0 = background
  torch::Tensor intrinsics;     // float (B, 4) fx, fy, cx, cy
  torch::Tensor cam_up;         // float (B, 3)
  std::array<torch::Tensor, 2> nb_rgb, nb_sparse, nb_instances;
  std::array<torch::Tensor, 2> tp_from_t;  // float (B, 4, 4)
  std::array<torch::Tensor, 2> flow;       // float (B, 2, H, W), t to the neighbour
  std::array<torch::Tensor, 2> nb_valid;   // bool (B)

  // Returns a copy with every tensor on `device`.
  Batch To(const torch::Device& device) const;
};

// Assembles the batch of the given pack frames (as centres).
Batch MakeBatch(const PackData& pack, const std::vector<int64_t>& frames);

// The (centre, neighbour) pairs of the flow-guided shape constraint in one step: for each
// neighbour k (0: t-1, 1: t+1), the rows of `batch` compared with it. With `both`, every valid
// neighbour; otherwise one per sample that has one, t+1 over t-1 when a coin says so, the coin
// drawn from SampleSeed(run_seed, step, frame) (model/losses.h), so a sample gets the same
// whatever batch or process it is in.
std::array<std::vector<int64_t>, 2> FlowShapePairs(const Batch& batch, bool both,
                                                   uint64_t run_seed, int64_t step);

// The SampleSeed stream of the flow-guided shape constraint's coin.
inline constexpr uint64_t kFlowShapeCoinStream = 1;

// Produces the batches of a list in order on `workers` threads, at most `prefetch` ahead.
class BatchLoader {
 public:
  // Starts the workers; `pack` must outlive the loader.
  BatchLoader(const PackData& pack, std::vector<std::vector<int64_t>> batches, int workers,
              int prefetch);
  // Stops and joins the workers.
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // Returns the next batch in list order, or false after the last; rethrows a worker's error.
  bool Next(Batch* batch);

 private:
  void Work();

  const PackData& pack_;
  std::vector<std::vector<int64_t>> batches_;
  size_t prefetch_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<size_t, Batch> ready_;
  size_t next_claim_ = 0;
  size_t next_out_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

}  // namespace dnd
