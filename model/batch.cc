#include "model/batch.h"

#include <algorithm>

#include "model/losses.h"
#include "util/error.h"

namespace dnd {
namespace {

torch::Tensor FrameRgb(const PackData& pack, int64_t i) {
  const int64_t h = pack.manifest.height;
  const int64_t w = pack.manifest.width;
  const uint8_t* data = pack.rgb.As<uint8_t>() + i * h * w * 3;
  return torch::from_blob(const_cast<uint8_t*>(data), {h, w, 3}, torch::kUInt8)
             .permute({2, 0, 1})
             .to(torch::kFloat) /
         255.0;
}

torch::Tensor FrameSparse(const PackData& pack, int64_t i) {
  const int64_t h = pack.manifest.height;
  const int64_t w = pack.manifest.width;
  const float* data = pack.sparse.As<float>() + i * h * w;
  return torch::from_blob(const_cast<float*>(data), {1, h, w}, torch::kFloat).clone();
}

torch::Tensor FrameMask(const PackData& pack, int64_t i) {
  const int64_t h = pack.manifest.height;
  const int64_t w = pack.manifest.width;
  const uint8_t* data = pack.mask.As<uint8_t>() + i * h * w;
  return torch::from_blob(const_cast<uint8_t*>(data), {1, h, w}, torch::kUInt8).clone();
}

// Flow of centre i to neighbour k: (2, H, W).
torch::Tensor FrameFlow(const PackData& pack, int64_t i, int k) {
  const int64_t h = pack.manifest.height;
  const int64_t w = pack.manifest.width;
  const uint16_t* data = pack.flow.As<uint16_t>() + ((i * 2 + k) * h * w * 2);
  return torch::from_blob(const_cast<uint16_t*>(data), {h, w, 2}, torch::kHalf)
      .to(torch::kFloat)
      .permute({2, 0, 1})
      .contiguous();
}

torch::Tensor Pose(const PackData& pack, int64_t i, int k) {
  const double* data = pack.tp_from_t.As<double>() + (i * 2 + k) * 16;
  return torch::from_blob(const_cast<double*>(data), {4, 4}, torch::kDouble).to(torch::kFloat);
}

}  // namespace

Batch Batch::To(const torch::Device& device) const {
  Batch out;
  out.frames = frames;
  out.rgb = rgb.to(device);
  out.sparse = sparse.to(device);
  out.instances = instances.to(device);
  out.intrinsics = intrinsics.to(device);
  out.cam_up = cam_up.to(device);
  for (int k = 0; k < 2; ++k) {
    out.nb_rgb[k] = nb_rgb[k].to(device);
    out.nb_sparse[k] = nb_sparse[k].to(device);
    out.nb_instances[k] = nb_instances[k].to(device);
    out.tp_from_t[k] = tp_from_t[k].to(device);
    out.flow[k] = flow[k].to(device);
    out.nb_valid[k] = nb_valid[k].to(device);
  }
  return out;
}

Batch MakeBatch(const PackData& pack, const std::vector<int64_t>& frames) {
  Check(!frames.empty(), "MakeBatch: no frames");
  const int64_t h = pack.manifest.height;
  const int64_t w = pack.manifest.width;
  std::vector<torch::Tensor> rgb, sparse, mask, intrinsics, up;
  std::array<std::vector<torch::Tensor>, 2> nb_rgb, nb_sparse, nb_mask, pose, flow;
  std::array<std::vector<uint8_t>, 2> valid;
  const int32_t* neighbors = pack.neighbors.As<int32_t>();
  for (int64_t i : frames) {
    Check(i >= 0 && i < pack.NumFrames(), "MakeBatch: frame index ", i, " outside the pack");
    rgb.push_back(FrameRgb(pack, i));
    sparse.push_back(FrameSparse(pack, i));
    mask.push_back(FrameMask(pack, i));
    intrinsics.push_back(torch::from_blob(const_cast<double*>(pack.intrinsics.As<double>() + 4 * i),
                                          {4}, torch::kDouble)
                             .to(torch::kFloat));
    up.push_back(
        torch::from_blob(const_cast<double*>(pack.cam_up.As<double>() + 3 * i), {3}, torch::kDouble)
            .to(torch::kFloat));
    for (int k = 0; k < 2; ++k) {
      const int32_t j = neighbors[2 * i + k];
      valid[k].push_back(j >= 0 ? 1 : 0);
      if (j >= 0) {
        nb_rgb[k].push_back(FrameRgb(pack, j));
        nb_sparse[k].push_back(FrameSparse(pack, j));
        nb_mask[k].push_back(FrameMask(pack, j));
        pose[k].push_back(Pose(pack, i, k));
        flow[k].push_back(FrameFlow(pack, i, k));
      } else {
        nb_rgb[k].push_back(torch::zeros({3, h, w}));
        nb_sparse[k].push_back(torch::zeros({1, h, w}));
        nb_mask[k].push_back(torch::zeros({1, h, w}, torch::kUInt8));
        pose[k].push_back(torch::eye(4));
        flow[k].push_back(torch::zeros({2, h, w}));
      }
    }
  }
  Batch batch;
  batch.frames = frames;
  batch.rgb = torch::stack(rgb);
  batch.sparse = torch::stack(sparse);
  batch.instances = torch::stack(mask);
  batch.intrinsics = torch::stack(intrinsics);
  batch.cam_up = torch::stack(up);
  for (int k = 0; k < 2; ++k) {
    batch.nb_rgb[k] = torch::stack(nb_rgb[k]);
    batch.nb_sparse[k] = torch::stack(nb_sparse[k]);
    batch.nb_instances[k] = torch::stack(nb_mask[k]);
    batch.tp_from_t[k] = torch::stack(pose[k]);
    batch.flow[k] = torch::stack(flow[k]);
    batch.nb_valid[k] =
        torch::from_blob(valid[k].data(), {static_cast<int64_t>(valid[k].size())}, torch::kUInt8)
            .to(torch::kBool);
  }
  return batch;
}

BatchLoader::BatchLoader(const PackData& pack, std::vector<std::vector<int64_t>> batches,
                         int workers, int prefetch)
    : pack_(pack),
      batches_(std::move(batches)),
      prefetch_(static_cast<size_t>(std::max(1, prefetch))) {
  for (int i = 0; i < std::max(1, workers); ++i) threads_.emplace_back([this] { Work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  for (std::thread& thread : threads_) thread.join();
}

void BatchLoader::Work() {
  while (true) {
    size_t index = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] {
        return stop_ || next_claim_ >= batches_.size() || next_claim_ < next_out_ + prefetch_;
      });
      if (stop_ || next_claim_ >= batches_.size()) return;
      index = next_claim_++;
    }
    try {
      Batch batch = MakeBatch(pack_, batches_[index]);
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.emplace(index, std::move(batch));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    changed_.notify_all();
  }
}

bool BatchLoader::Next(Batch* batch) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] {
    return error_ || next_out_ >= batches_.size() || ready_.count(next_out_) > 0;
  });
  if (error_) std::rethrow_exception(error_);
  if (next_out_ >= batches_.size()) return false;
  auto it = ready_.find(next_out_);
  *batch = std::move(it->second);
  ready_.erase(it);
  ++next_out_;
  lock.unlock();
  changed_.notify_all();
  return true;
}

std::array<std::vector<int64_t>, 2> FlowShapePairs(const Batch& batch, bool both,
                                                   uint64_t run_seed, int64_t step) {
  const torch::Tensor valid0 = batch.nb_valid[0].to(torch::kCPU).to(torch::kBool).contiguous();
  const torch::Tensor valid1 = batch.nb_valid[1].to(torch::kCPU).to(torch::kBool).contiguous();
  Check(valid0.numel() == static_cast<int64_t>(batch.frames.size()) &&
            valid1.numel() == valid0.numel(),
        "FlowShapePairs: ", batch.frames.size(), " frames but ", valid0.numel(), " and ",
        valid1.numel(), " neighbour flags");
  const bool* v0 = valid0.data_ptr<bool>();
  const bool* v1 = valid1.data_ptr<bool>();
  std::array<std::vector<int64_t>, 2> rows;
  for (int64_t i = 0; i < valid0.numel(); ++i) {
    if (both) {
      if (v0[i]) rows[0].push_back(i);
      if (v1[i]) rows[1].push_back(i);
      continue;
    }
    const bool coin =
        (SampleSeed(run_seed, step, batch.frames[i], kFlowShapeCoinStream) >> 63) != 0;
    if (v1[i] && (!v0[i] || coin)) {
      rows[1].push_back(i);
    } else if (v0[i]) {
      rows[0].push_back(i);
    }
  }
  return rows;
}

}  // namespace dnd
