// `dnd pack`: resizes a split's frames once into a training or test pack (the format is defined
// and documented in pack/pack_format.h; this writer resizes with OpenCV and hands the frames to
// pack/pack_shard_writer.h, which, like the reader, needs util alone).
//
// Optical flow of a training pack: by default OpenCV DIS (PRESET_MEDIUM) on grey images at the
// pack resolution (manifest flow_method "dis_medium"). With PackOptions::flow_dir it is imported
// from Middlebury .flo files instead (ingest/pack/flo_io.h; flow_method "flo_import", the folder
// recorded in provenance.json as option flow_dir), one file per centre frame t and neighbour t'
// that the pack uses:
//   FLOW_DIR/<t id>_to_<t' id>.flo   (PackFloFileName; ids as in frames.jsonl)
// holding the flow from t to t' (I_t(p) ~ I_t'(p + flow)) in pixels at the .flo's own
// resolution (any size; usually the split's image size). It is resized to the pack resolution
// (area averaging when shrinking both axes, else bilinear, like the images) and its vectors are
// scaled per axis: u * W_pack / W_flo, v * H_pack / H_flo. Unknown vectors (not finite or above
// 1e9, the Middlebury convention) become 0 before resizing and are counted in the summary. A
// missing file is an error naming it (all files are checked before anything is written), and so
// is a bad tag, a bad size or a truncated file. Centres without a neighbour need no file.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "pack/pack_format.h"

namespace dnd {

// What `dnd pack` takes.
struct PackOptions {
  std::string split_dir;
  std::string out_dir;
  // Pack resolution (multiples of 32; 256x192 and 384x288 keep 4:3).
  int width = 256;
  int height = 192;
  // "" for the default sparse files, else a sparse variant name from split.json.
  std::string sparse_variant;
  // Centre frames to keep, evenly spaced over the split's order (-1: all).
  int64_t max_frames = -1;
  // Leave out the centre frames without the sparse input (a query that failed to localize has
  // no --sparse-variant file: no prediction, so `dnd eval --allow-missing` counts it as missing);
  // false packs them with no points.
  bool skip_without_sparse = false;
  // "train": train frames as centres with train-derived neighbours; "test": test frames only.
  std::string partition = "train";
  // Frames per .npy shard.
  int64_t frames_per_shard = 256;
  // Compute DIS optical flow to the neighbours (training packs); false writes zero flow.
  bool flow = true;
  // Import the flow from .flo files in this folder instead of DIS (see above; "" for DIS).
  std::string flow_dir;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// Counts of what was packed and skipped (printed by the command).
struct PackSummary {
  int64_t centres = 0;
  int64_t context_frames = 0;
  int64_t neighbours_used = 0;
  // Neighbours that are test frames or test-derived context (never in a training pack).
  int64_t neighbours_refused_test = 0;
  // Neighbours dropped because a pose is missing.
  int64_t neighbours_without_pose = 0;
  int64_t frames_without_sparse = 0;
  // Centre frames left out for want of sparse input (skip_without_sparse).
  int64_t centres_skipped_without_sparse = 0;
  int64_t frames_without_mask = 0;
  int64_t sparse_points = 0;
  // Source samples that fell into an already-taken pixel and were farther from its centre.
  int64_t sparse_points_merged = 0;
  // .flo files imported (flow_dir) and their unknown vectors (set to 0).
  int64_t flo_files = 0;
  int64_t flo_unknown_vectors = 0;
  // The depth range recorded in the manifest: split.json's gt_valid_range_m and the packed
  // sparse depths (pack/pack_format.h).
  std::array<double, 2> depth_valid_range_m = {0, 0};
  SparseDepthStats sparse_depth_m;
};

// Returns the .flo file name of the flow from centre frame `centre_id` to its neighbour
// `neighbour_id`: "<centre_id>_to_<neighbour_id>.flo".
std::string PackFloFileName(const std::string& centre_id, const std::string& neighbour_id);

// Writes the pack into options.out_dir (via a temporary sibling folder renamed at the end, so
// a failed run leaves no half-written pack). Holds the UnitLock
// <out_dir>.lock while writing (a second `dnd pack` into the same folder refuses) and removes
// the temporary folders of killed runs into it. Never opens ground-truth files.
PackSummary WritePack(const PackOptions& options);

}  // namespace dnd
