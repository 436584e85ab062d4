// `dnd ingest nyu`: NYU Depth v2 to a canonical split, from the labelled .mat or the raw dumps.
//
// Labelled (nyu_depth_v2_labeled.mat + splits.mat): 1449 frames of 640x480, partition from the
// official split (795 train / 654 test). Colour = `images` (already undistorted; camera = the
// toolbox's colour PINHOLE intrinsics, principal point converted from 1-based MATLAB pixels);
// ground truth = `depths` (in-painted, the benchmark's usual ground truth) or `rawDepths`
// (--gt raw); sparse = the raw depth at <= 200 SIFT keypoints (never the in-painted values);
// masks = pixels of the class named "person" (found in `names`), instance ids from
// `instances`. No poses; every frame is its own sequence (the labelled frames are not
// temporal neighbours).
//
// Raw dumps (a scene folder of r-*.ppm / d-*.pgm, or a folder of scene folders): each depth
// frame is paired with the colour frame nearest in time (the toolbox's get_synched_frames.m),
// every `step`-th pair is kept (default 10, as the paper; the count is printed), depth is
// registered into the undistorted colour camera, and poses are chained by SIFT + PnP RANSAC
// between consecutive kept frames of a scene (pose_source "pnp_chain", world_up null). A
// failed PnP starts a new sequence "<scene>_c<k>" whose first camera is its world.
// Ingest never crops (cropping is an evaluation option).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "ingest/nyu/pnp_chain.h"
#include "ingest/sparsify/sift_sparsify.h"

namespace dnd {

// Options of IngestNyuLabeled().
struct NyuLabeledIngestOptions {
  std::filesystem::path mat_file;
  // splits.mat ("" = splits.mat beside the .mat file).
  std::filesystem::path splits_file;
  std::filesystem::path out_dir;
  // "filled" (depths) or "raw" (rawDepths).
  std::string gt = "filled";
  // Stop after this many frames (0 = all), for quick looks.
  int64_t max_frames = 0;
  bool overwrite = false;
  SiftSparsifyOptions sift;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Counts printed by `dnd ingest nyu --labeled`.
struct NyuLabeledIngestSummary {
  int64_t frames_in_file = 0;
  int64_t train = 0;
  int64_t test = 0;
  // Frames in neither list of splits.mat (skipped).
  int64_t unlisted = 0;
  int64_t frames_written = 0;
  // 1-based label of "person" (-1 when the file has no such class: no masks).
  int person_label = -1;
  int64_t frames_with_people = 0;
  int64_t sparse_points = 0;
};

// Ingests the labelled set; throws dnd::Error on bad input.
NyuLabeledIngestSummary IngestNyuLabeled(const NyuLabeledIngestOptions& options);

// Options of IngestNyuRaw().
struct NyuRawIngestOptions {
  std::filesystem::path input_dir;
  std::filesystem::path out_dir;
  // Keep every step-th synchronised frame.
  int64_t step = 10;
  // Pairs further apart than this are skipped and counted.
  int64_t max_sync_difference_ns = 50'000'000;
  // Partition of every frame ("train" or "test").
  std::string partition = "train";
  // split.json max_neighbor_dt_ns (consecutive kept frames are about step / 30 s apart).
  int64_t max_neighbor_dt_ns = 1'000'000'000;
  int64_t max_frames = 0;
  bool overwrite = false;
  SiftSparsifyOptions sift;
  PnpChainOptions pnp;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Counts printed by `dnd ingest nyu --raw`.
struct NyuRawIngestSummary {
  int64_t scenes = 0;
  int64_t rgb_files = 0;
  int64_t depth_files = 0;
  int64_t other_files = 0;
  int64_t synced = 0;
  int64_t skipped_sync = 0;
  int64_t kept_after_step = 0;
  int64_t skipped_unreadable = 0;
  int64_t frames_written = 0;
  int64_t pnp_ok = 0;
  int64_t pnp_failed = 0;
  int64_t sequences = 0;
  int64_t inliers_min = 0;
  double inliers_mean = 0;
  int64_t sparse_points = 0;
};

// Ingests raw dumps; throws dnd::Error on bad input.
NyuRawIngestSummary IngestNyuRaw(const NyuRawIngestOptions& options);

}  // namespace dnd
