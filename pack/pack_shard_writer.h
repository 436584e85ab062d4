// Writes the arrays of a training pack (pack/pack_format.h) frame by frame: the per-shard
// arrays as each shard fills, the whole-pack arrays at the end. It does no resizing: callers
// hand it frames already at the pack resolution (`dnd pack` in ingest/pack/, tests that build
// packs with known contents). The manifest and provenance are the caller's.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "pack/pack_format.h"
#include "util/npy.h"

namespace dnd {

// The whole-pack fields of one pack frame (the rows of is_centre.npy ... cam_up.npy).
struct PackFrameInfo {
  bool is_centre = false;
  // fx, fy, cx, cy at the pack resolution.
  std::array<double, 4> intrinsics = {0, 0, 0, 0};
  // Width, height of the frame in the split.
  std::array<int32_t, 2> source_size = {0, 0};
  // Pack indices of the neighbours t-1, t+1 (-1: none).
  std::array<int32_t, 2> neighbors = {-1, -1};
  // [R | t; 0 0 0 1] row-major per neighbour, camera t into t'; identity where missing.
  std::array<std::array<double, 16>, 2> tp_from_t = {
      std::array<double, 16>{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1},
      std::array<double, 16>{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
  // world_up in the camera frame (0 when unknown).
  std::array<double, 3> cam_up = {0, 0, 0};
};

// The per-shard arrays of one pack frame at the pack resolution W x H (views, not copies).
struct PackFrameArrays {
  // H * W * 3 RGB bytes, row-major.
  const uint8_t* rgb = nullptr;
  // H * W person ids (0 background), or nullptr for a frame without a mask (all 0).
  const uint8_t* mask = nullptr;
  // (column, row, depth_m) triples with integer pixel indices.
  const std::vector<float>* sparse_points = nullptr;
  // 2 * H * W * 2 floats, flow to t-1 then to t+1 as (dx, dy), or nullptr for zero flow.
  const float* flow = nullptr;
};

// Writes the arrays of a pack of `frame_count` frames into `dir` (which must exist).
class PackShardWriter {
 public:
  // Prepares a pack of W x H frames, `frames_per_shard` per shard.
  PackShardWriter(std::filesystem::path dir, int width, int height, int64_t frame_count,
                  int64_t frames_per_shard);

  // Sets the whole-pack fields of pack frame `index` (any order, before Finish()).
  void SetFrameInfo(int64_t index, const PackFrameInfo& info);
  // Appends the next pack frame's arrays (frames in pack order); writes the shard it completes.
  // Throws dnd::Error for a sparse point outside the frame or with a depth that is not > 0.
  void AddFrame(const PackFrameArrays& arrays);
  // Writes the whole-pack arrays; throws dnd::Error unless every frame was added. Returns the
  // statistics of every added sparse depth (the manifest's sparse_depth_m).
  SparseDepthStats Finish();

 private:
  void FlushShard();

  std::filesystem::path dir_;
  int width_ = 0;
  int height_ = 0;
  int64_t frame_count_ = 0;
  int64_t frames_per_shard_ = 0;
  int64_t added_ = 0;
  int64_t shard_ = 0;
  int64_t in_shard_ = 0;
  NpyArray is_centre_, intrinsics_, source_size_, neighbors_, tp_from_t_, cam_up_;
  NpyArray rgb_, mask_, flow_, offsets_;
  std::vector<float> points_;
  std::vector<float> sparse_depths_m_;
};

}  // namespace dnd
