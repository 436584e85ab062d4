// `dnd pack`: resizes a split's frames once into a training or test pack (the format is defined
// and documented in model/pack_format.h; this writer needs OpenCV, the reader does not).
#pragma once

#include <cstdint>
#include <string>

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
  // "train": train frames as centres with train-derived neighbours; "test": test frames only.
  std::string partition = "train";
  // Frames per .npy shard.
  int64_t frames_per_shard = 256;
  // Compute DIS optical flow to the neighbours (training packs); false writes zero flow.
  bool flow = true;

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
  int64_t frames_without_mask = 0;
  int64_t sparse_points = 0;
  // Source samples that fell into an already-taken pixel and were farther from its centre.
  int64_t sparse_points_merged = 0;
};

// Writes the pack into options.out_dir (via a temporary sibling folder renamed at the end, so
// a failed run leaves no half-written pack). Never opens ground-truth files.
PackSummary WritePack(const PackOptions& options);

}  // namespace dnd
