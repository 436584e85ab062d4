#include "pack/pack_shard_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "util/error.h"

namespace dnd {

PackShardWriter::PackShardWriter(std::filesystem::path dir, int width, int height,
                                 int64_t frame_count, int64_t frames_per_shard)
    : dir_(std::move(dir)),
      width_(width),
      height_(height),
      frame_count_(frame_count),
      frames_per_shard_(frames_per_shard) {
  Check(width > 0 && height > 0 && frame_count > 0 && frames_per_shard > 0, dir_.string(),
        ": a pack needs a size, frames and frames per shard > 0");
  const int64_t n = frame_count;
  is_centre_ = MakeNpyArray(NpyDtype::kUint8, {n});
  intrinsics_ = MakeNpyArray(NpyDtype::kFloat64, {n, 4});
  source_size_ = MakeNpyArray(NpyDtype::kInt32, {n, 2});
  neighbors_ = MakeNpyArray(NpyDtype::kInt32, {n, 2});
  tp_from_t_ = MakeNpyArray(NpyDtype::kFloat64, {n, 2, 4, 4});
  cam_up_ = MakeNpyArray(NpyDtype::kFloat64, {n, 3});
  const PackFrameInfo unset;
  for (int64_t p = 0; p < n; ++p) SetFrameInfo(p, unset);
}

void PackShardWriter::SetFrameInfo(int64_t index, const PackFrameInfo& info) {
  Check(index >= 0 && index < frame_count_, dir_.string(), ": pack frame ", index,
        " outside [0, ", frame_count_, ")");
  is_centre_.MutableAs<uint8_t>()[index] = info.is_centre ? 1 : 0;
  std::copy(info.intrinsics.begin(), info.intrinsics.end(),
            intrinsics_.MutableAs<double>() + 4 * index);
  std::copy(info.source_size.begin(), info.source_size.end(),
            source_size_.MutableAs<int32_t>() + 2 * index);
  std::copy(info.neighbors.begin(), info.neighbors.end(),
            neighbors_.MutableAs<int32_t>() + 2 * index);
  for (int s = 0; s < 2; ++s) {
    std::copy(info.tp_from_t[s].begin(), info.tp_from_t[s].end(),
              tp_from_t_.MutableAs<double>() + (index * 2 + s) * 16);
  }
  std::copy(info.cam_up.begin(), info.cam_up.end(), cam_up_.MutableAs<double>() + 3 * index);
}

void PackShardWriter::AddFrame(const PackFrameArrays& arrays) {
  Check(added_ < frame_count_, dir_.string(), ": more than ", frame_count_, " pack frames added");
  Check(arrays.rgb != nullptr, dir_.string(), ": pack frame ", added_, " has no RGB");
  const int64_t h = height_;
  const int64_t w = width_;
  if (in_shard_ == 0) {
    const int64_t count = std::min(frames_per_shard_, frame_count_ - shard_ * frames_per_shard_);
    rgb_ = MakeNpyArray(NpyDtype::kUint8, {count, h, w, 3});
    mask_ = MakeNpyArray(NpyDtype::kUint8, {count, h, w});
    flow_ = MakeNpyArray(NpyDtype::kFloat16, {count, 2, h, w, 2});
    offsets_ = MakeNpyArray(NpyDtype::kInt64, {count + 1});
    points_.clear();
  }
  const int64_t c = in_shard_;
  std::memcpy(rgb_.MutableAs<uint8_t>() + c * h * w * 3, arrays.rgb, static_cast<size_t>(h * w * 3));
  if (arrays.mask != nullptr) {
    std::memcpy(mask_.MutableAs<uint8_t>() + c * h * w, arrays.mask, static_cast<size_t>(h * w));
  }
  if (arrays.sparse_points != nullptr) {
    const std::vector<float>& p = *arrays.sparse_points;
    Check(p.size() % 3 == 0, dir_.string(), ": pack frame ", added_,
          ": sparse points must be (column, row, depth) triples");
    for (size_t k = 0; k < p.size(); k += 3) {
      Check(p[k] >= 0 && p[k] < w && p[k + 1] >= 0 && p[k + 1] < h &&
                std::floor(p[k]) == p[k] && std::floor(p[k + 1]) == p[k + 1] &&
                std::isfinite(p[k + 2]) && p[k + 2] > 0,
            dir_.string(), ": pack frame ", added_, ": sparse point (", p[k], ", ", p[k + 1], ", ",
            p[k + 2], ") is not a pixel with a positive depth");
      sparse_depths_m_.push_back(p[k + 2]);
    }
    points_.insert(points_.end(), p.begin(), p.end());
  }
  offsets_.MutableAs<int64_t>()[c + 1] = static_cast<int64_t>(points_.size() / 3);
  if (arrays.flow != nullptr) {
    uint16_t* dst = flow_.MutableAs<uint16_t>() + c * 2 * h * w * 2;
    for (int64_t i = 0; i < 2 * h * w * 2; ++i) dst[i] = FloatToHalf(arrays.flow[i]);
  }
  ++added_;
  ++in_shard_;
  if (in_shard_ == rgb_.shape[0]) FlushShard();
}

void PackShardWriter::FlushShard() {
  NpyArray sparse_points =
      MakeNpyArray(NpyDtype::kFloat32, {static_cast<int64_t>(points_.size() / 3), 3});
  std::copy(points_.begin(), points_.end(), sparse_points.MutableAs<float>());
  WriteNpy(dir_ / PackShardFileName("rgb", shard_), rgb_);
  WriteNpy(dir_ / PackShardFileName("mask", shard_), mask_);
  WriteNpy(dir_ / PackShardFileName("flow", shard_), flow_);
  WriteNpy(dir_ / PackShardFileName("sparse_offsets", shard_), offsets_);
  WriteNpy(dir_ / PackShardFileName("sparse_points", shard_), sparse_points);
  ++shard_;
  in_shard_ = 0;
}

SparseDepthStats PackShardWriter::Finish() {
  Check(added_ == frame_count_, dir_.string(), ": ", added_, " of ", frame_count_,
        " pack frames added");
  WriteNpy(dir_ / "is_centre.npy", is_centre_);
  WriteNpy(dir_ / "intrinsics.npy", intrinsics_);
  WriteNpy(dir_ / "source_size.npy", source_size_);
  WriteNpy(dir_ / "neighbors.npy", neighbors_);
  WriteNpy(dir_ / "tp_from_t.npy", tp_from_t_);
  WriteNpy(dir_ / "cam_up.npy", cam_up_);
  return ComputeSparseDepthStats(std::move(sparse_depths_m_));
}

}  // namespace dnd
