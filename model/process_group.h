// The process group of `dnd train --distributed`: c10d's TCPStore for the rendezvous and one
// collective backend behind a small adapter, so that the trainer never sees the differences
// between LibTorch versions (1.13's process groups derive from c10d::ProcessGroup, 2.x's from
// c10d::Backend) or backends:
//   gloo  CPU tensors; Debian's LibTorch 1.13 has its symbols (headers: libgloo-dev, built
//         with -DUSE_C10D_GLOO when model/CMakeLists.txt finds them)
//   nccl  CUDA tensors; only with a LibTorch built with NCCL and -DDND_WITH_NCCL=ON (Debian's
//         has none: --backend nccl is refused with a one-line error)
// Every failure of a collective (a peer that died, a rank that never arrived within the
// timeout) becomes one dnd::Error line naming the backend, the rank and the operation.
// BatchNorm statistics are not synchronised: LibTorch has no C++ SyncBatchNorm, so each rank
// normalises with its own batch, as PyTorch DDP does by default.
#pragma once

#include <ATen/core/Tensor.h>

#include <memory>
#include <string>
#include <vector>

#include "model/distributed_env.h"

namespace dnd {

// How to connect.
struct DistributedGroupOptions {
  // gloo | nccl.
  std::string backend = "gloo";
  // Seconds the rendezvous and every collective may wait for the other ranks.
  double timeout_s = 120;
  // Gradients are all-reduced in flat buckets of at most this many bytes (PyTorch DDP: 25 MiB).
  int64_t bucket_bytes = int64_t{25} << 20;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// True when this build of dnd and LibTorch can run `backend` ("gloo" or "nccl").
bool DistributedBackendAvailable(const std::string& backend);

// One rank's membership of a connected group.
class DistributedGroup {
 public:
  // Connects to the group `env` describes (rank 0 hosts the TCPStore at master_addr:port) and
  // returns once every rank has arrived. Throws dnd::Error when the backend is not built, or
  // when the other ranks do not arrive within the timeout.
  static std::unique_ptr<DistributedGroup> Connect(const DistributedEnv& env,
                                                   const DistributedGroupOptions& options);
  ~DistributedGroup();

  // This process's rank and the number of ranks.
  int rank() const;
  int world_size() const;
  // This process's rank on its node (LOCAL_RANK, SLURM_LOCALID): which GPU it drives.
  int local_rank() const;
  // "gloo, rank R of N": for messages.
  std::string Describe() const;

  // Overwrites `tensors` on every rank with rank 0's values (in place, flattened in buckets).
  void BroadcastFromRankZero(const std::vector<at::Tensor>& tensors);

  // Replaces every parameter's gradient by the mean of the ranks' gradients (all-reduced in
  // buckets). A parameter without a gradient counts as a zero gradient.
  void AverageGradients(const std::vector<at::Tensor>& parameters);

  // Returns the element-wise sum of `values` over the ranks.
  std::vector<double> SumAcrossRanks(const std::vector<double>& values);

  // Returns the largest |value - rank 0's value| over all elements of `tensors` and all ranks
  // (0 when the ranks hold the same weights).
  double MaxDifferenceFromRankZero(const std::vector<at::Tensor>& tensors);

  // Returns once every rank has called it.
  void Barrier();

  // The adapter over one c10d process group (process_group.cc).
  struct Impl;

 private:
  explicit DistributedGroup(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dnd
