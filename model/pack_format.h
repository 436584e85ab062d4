// The training-pack format: what `dnd pack` (ingest/pack/) writes and model/ reads.
//
// A pack holds a split's frames resized once to the training resolution, so that the trainer
// and predictor need nothing but LibTorch and util. It never holds ground truth: ReadPack()
// refuses a pack with any "gt" field or file (the trainer never sees gt or oracle depth).
//
// A pack is a folder with (N pack frames, S frames per shard, H x W the pack resolution):
//   manifest.json         PackManifest (below), written with util/json_writer.h; it also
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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "util/json_writer.h"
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

// Returns the statistics of `depths_m` (unsorted; count 0 and zeros when empty). Inline, like
// the manifest writer, so that the pack writer in ingest/ needs only util.
inline SparseDepthStats ComputeSparseDepthStats(std::vector<float> depths_m) {
  SparseDepthStats stats;
  stats.count = static_cast<int64_t>(depths_m.size());
  if (depths_m.empty()) return stats;
  std::sort(depths_m.begin(), depths_m.end());
  auto at = [&](double percent) {
    const double rank = percent / 100.0 * static_cast<double>(depths_m.size() - 1);
    const size_t below = static_cast<size_t>(std::floor(rank));
    const size_t above = std::min(below + 1, depths_m.size() - 1);
    const double t = rank - static_cast<double>(below);
    return (1.0 - t) * depths_m[below] + t * depths_m[above];
  };
  stats.p0 = at(0);
  stats.p1 = at(1);
  stats.p5 = at(5);
  stats.p50 = at(50);
  stats.p95 = at(95);
  stats.p99 = at(99);
  stats.p100 = at(100);
  return stats;
}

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
inline std::string PackShardFileName(const std::string& kind, int64_t shard) {
  char number[16];
  std::snprintf(number, sizeof(number), "%05lld", static_cast<long long>(shard));
  return kind + "_" + number + ".npy";
}

// Returns manifest.json's text (header-only so that the writer in ingest/ needs only util).
inline std::string PackManifestToJson(const PackManifest& manifest) {
  JsonWriter json;
  json.BeginObject();
  json.Key("format");
  json.String(manifest.format);
  json.Key("version");
  json.Int(manifest.version);
  json.Key("partition");
  json.String(manifest.partition);
  json.Key("width");
  json.Int(manifest.width);
  json.Key("height");
  json.Int(manifest.height);
  json.Key("dataset");
  json.String(manifest.dataset);
  json.Key("split_dir");
  json.String(manifest.split_dir);
  json.Key("split_sha256");
  json.String(manifest.split_sha256);
  json.Key("sparse_variant");
  json.String(manifest.sparse_variant);
  json.Key("sparse_scale");
  json.String(manifest.sparse_scale);
  json.Key("mask_kind");
  json.String(manifest.mask_kind);
  json.Key("mask_source");
  json.String(manifest.mask_source);
  json.Key("flow_method");
  json.String(manifest.flow_method);
  json.Key("world_up");
  if (manifest.world_up) {
    json.BeginArray();
    for (double v : *manifest.world_up) json.Double(v);
    json.EndArray();
  } else {
    json.Null();
  }
  if (manifest.depth_valid_range_m) {
    json.Key("depth_valid_range_m");
    json.BeginArray();
    for (double v : *manifest.depth_valid_range_m) json.Double(v);
    json.EndArray();
  }
  if (manifest.sparse_depth_m) {
    const SparseDepthStats& s = *manifest.sparse_depth_m;
    json.Key("sparse_depth_m");
    json.BeginObject();
    json.Key("count");
    json.Int(s.count);
    const std::pair<const char*, double> values[] = {{"p0", s.p0},   {"p1", s.p1},
                                                     {"p5", s.p5},   {"p50", s.p50},
                                                     {"p95", s.p95}, {"p99", s.p99},
                                                     {"p100", s.p100}};
    for (const auto& [key, value] : values) {
      json.Key(key);
      json.Double(value);
    }
    json.EndObject();
  }
  json.Key("frames_per_shard");
  json.Int(manifest.frames_per_shard);
  json.Key("frame_count");
  json.Int(static_cast<int64_t>(manifest.frame_ids.size()));
  json.Key("centre_count");
  json.Int(manifest.centre_count);
  json.Key("frame_ids");
  json.BeginArray();
  for (const std::string& id : manifest.frame_ids) json.String(id);
  json.EndArray();
  json.EndObject();
  return json.str() + "\n";
}

// A whole pack in memory, shards concatenated (defined in model/; the trainer's input).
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

// Parses manifest.json text; throws dnd::Error naming `source` for a missing or mistyped field,
// another format or version, or any field about ground truth.
PackManifest PackManifestFromJson(const std::string& text, const std::string& source);

// Reads a pack folder and checks every array's dtype and shape against the manifest. Throws
// dnd::Error naming the file for anything missing or inconsistent, and refuses a pack that holds
// any ground truth (a manifest field or a file whose name starts with "gt").
PackData ReadPack(const std::filesystem::path& dir);

}  // namespace dnd
