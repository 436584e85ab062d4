// The training-pack format: what `dnd pack` (ingest/pack/) writes and model/ reads. It is its
// own library, on util alone (util <- pack <- {ingest, model}), so that the model-only build
// reads packs without the ingest stack; pack/pack_shard_writer.h writes the arrays.
//
// A pack holds a split's frames resized once to the training resolution, so that the trainer
// and predictor need nothing but LibTorch and util. It never holds ground truth: ReadPack()
// refuses a pack with any "gt" field or file (the trainer never sees gt or oracle depth).
//
// A pack is a folder with (N pack frames, S frames per shard, H x W the pack resolution):
//   manifest.json         PackManifest (below), written by PackManifestToJson(); it also
//                         carries the depth range of the data (depth_valid_range_m,
//                         sparse_depth_m), from which `dnd train` derives its output range
//   provenance.json       how it was made (util/provenance.h)
//   Whole-pack arrays, indexed by pack frame:
//   is_centre.npy         uint8 (N): 1 for centre frames (train frames of a training pack, test
//                         frames of a test pack), 0 for context frames (neighbours only)
//   intrinsics.npy        float64 (N, 4): fx, fy, cx, cy at the pack resolution, COLMAP pixel
//                         convention (the centre of the top-left pixel is (0.5, 0.5)); the
//                         split's pinhole part rescaled per axis
//   source_size.npy       int32 (N, 2): width, height of the frame in the split (predictions are
//                         upsampled to it)
//   neighbors.npy         int32 (N, 2): pack indices of the temporal neighbours t-1 and t+1 of a
//                         centre, -1 when missing (always -1 for context frames and test packs)
//   tp_from_t.npy         float64 (N, 2, 4, 4): [R | t; 0 0 0 1] mapping points of camera t
//                         into the neighbour t' (metres); identity where the neighbour is missing
//   cam_up.npy            float64 (N, 3): split.json's world_up in the camera frame
//                         (R_cam_from_world * world_up); 0 when world_up or the pose is unknown
//   Per shard k = 0, 1, ... holding pack frames [k * S, min(N, (k + 1) * S)) (n frames), with
//   KKKKK the shard number in 5 digits:
//   rgb_KKKKK.npy         uint8 (n, H, W, 3): RGB, resized with area averaging (scaled to [0, 1]
//                         by the reader of the tensors)
//   mask_KKKKK.npy        uint8 (n, H, W): 0 = background, 1..255 = person instances of that
//                         frame, renumbered in ascending order of the split's ids; nearest
//                         resizing; all 0 for frames without a mask
//   sparse_points_KKKKK.npy  float32 (P, 3): the sparse input at the pack resolution as
//                         (column, row, depth_m) with integer pixel indices; resized validity-
//                         aware: each valid source sample goes to the pixel it falls in and,
//                         when several do, the one nearest the pixel centre wins (zeros are
//                         never averaged in)
//   sparse_offsets_KKKKK.npy int64 (n + 1): frame i of the shard owns points
//                         [offsets[i], offsets[i + 1])
//   flow_KKKKK.npy        float16 (n, 2, H, W, 2): optical flow from t to t-1 and to t+1 in pixels
//                         (dx, dy), so that I_t(p) ~ I_t'(p + flow); 0 where missing
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "util/npy.h"

namespace dnd {

// The pack format version this build writes and reads.
inline constexpr int kPackFormatVersion = 1;

// File names inside a pack.
inline constexpr const char* kPackManifestFileName = "manifest.json";

// The distribution of the sparse input depths of a pack (every point of every pack frame, at
// the pack resolution), in metres; percentiles by linear interpolation between order
// statistics (numpy's default). Written as "sparse_depth_m": {"count", "p0", "p1", "p5", "p50",
// "p95", "p99", "p100"}.
struct SparseDepthStats {
  int64_t count = 0;
  double p0 = 0, p1 = 0, p5 = 0, p50 = 0, p95 = 0, p99 = 0, p100 = 0;
};

// Returns the statistics of `depths_m` (unsorted; count 0 and zeros when empty).
SparseDepthStats ComputeSparseDepthStats(std::vector<float> depths_m);

// manifest.json, field by field.
struct PackManifest {
  // "dnd_pack".
  std::string format = "dnd_pack";
  // kPackFormatVersion.
  int version = kPackFormatVersion;
  // "train" (centres are train frames, neighbours train or train-context frames) or "test".
  std::string partition = "train";
  // Pack resolution in pixels.
  int width = 0;
  int height = 0;
  // split.json's dataset.
  std::string dataset;
  // The split folder as given to `dnd pack`.
  std::string split_dir;
  // SplitHash() of the split (SHA-256 of its frames.jsonl); predictions carry it.
  std::string split_sha256;
  // "" for the default sparse files, else the sparse variant's name.
  std::string sparse_variant;
  // "metric" or "relative".
  std::string sparse_scale = "metric";
  // split.json's mask_kind and mask_source.
  std::string mask_kind = "none";
  std::string mask_source = "none";
  // "dis_medium" (OpenCV DIS optical flow, PRESET_MEDIUM, on grey images at the pack
  // resolution), "flo_import" (Middlebury .flo files of another method, `dnd pack --flow-dir`;
  // the folder is in provenance.json, option flow_dir; see ingest/pack/pack_writer.h) or "none".
  std::string flow_method = "none";
  // split.json's world_up, when known.
  std::optional<std::array<double, 3>> world_up;
  // split.json's gt_valid_range_m, [min, max] in metres: the range in which the ground-truth
  // sensor measures and predictions are scored (a property of the dataset; no gt value). Named
  // without "gt" because a pack refuses every gt field. Absent in packs written before it
  // existed (then `dnd train` falls back to 0.1..20 m).
  std::optional<std::array<double, 2>> depth_valid_range_m;
  // The pack's sparse input depths (absent in older packs).
  std::optional<SparseDepthStats> sparse_depth_m;
  // Frames per shard (S).
  int64_t frames_per_shard = 256;
  // Number of centre frames (is_centre = 1).
  int64_t centre_count = 0;
  // Pack frame ids in pack order (N = frame_ids.size()).
  std::vector<std::string> frame_ids;

  // Returns the number of shards.
  int64_t NumShards() const {
    const int64_t n = static_cast<int64_t>(frame_ids.size());
    return frames_per_shard <= 0 ? 0 : (n + frames_per_shard - 1) / frames_per_shard;
  }
};

// Returns the file name of shard `shard` of array `kind` ("rgb", "mask", ...), e.g.
// "rgb_00003.npy".
std::string PackShardFileName(const std::string& kind, int64_t shard);

// Returns manifest.json's text: one line of compact JSON, keys in the order above, and a newline.
std::string PackManifestToJson(const PackManifest& manifest);

// A whole pack in memory, shards concatenated (the trainer's and the predictor's input).
struct PackData {
  std::filesystem::path dir;
  PackManifest manifest;
  NpyArray is_centre;    // uint8 (N)
  NpyArray intrinsics;   // float64 (N, 4)
  NpyArray source_size;  // int32 (N, 2)
  NpyArray neighbors;    // int32 (N, 2)
  NpyArray tp_from_t;    // float64 (N, 2, 4, 4)
  NpyArray cam_up;       // float64 (N, 3)
  NpyArray rgb;          // uint8 (N, H, W, 3)
  NpyArray mask;         // uint8 (N, H, W)
  NpyArray sparse;       // float32 (N, H, W), expanded from the sparse points
  NpyArray flow;         // float16 (N, 2, H, W, 2)

  // Returns the number of pack frames.
  int64_t NumFrames() const { return static_cast<int64_t>(manifest.frame_ids.size()); }
  // Returns the pack indices of the centre frames in pack order.
  std::vector<int64_t> CentreIndices() const;
};

// Returns true when a manifest key or a file name refers to ground truth ("gt", "gt_*",
// "gt.*", "gt-*", any case); a pack never holds one.
bool PackNameMentionsGt(const std::string& name);

// Parses manifest.json text; throws dnd::Error naming `source` for a missing or mistyped field,
// another format or version, or any field about ground truth.
PackManifest PackManifestFromJson(const std::string& text, const std::string& source);

// Reads a pack folder and checks every array's dtype and shape against the manifest. Throws
// dnd::Error naming the file for anything missing or inconsistent, and refuses a pack that holds
// any ground truth (a manifest field or a file whose name starts with "gt").
PackData ReadPack(const std::filesystem::path& dir);

}  // namespace dnd
