// Running a baseline over a split's frames (`dnd baseline`).
//
// Output folder: <id>.tiff per frame (float32 z-depth in metres, the canonical depth format),
// pred.json {kind: metric_depth, format: tiff, method, split_hash} and provenance.json, so
// `dnd eval --pred OUT` reads it like any other method's predictions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// Options of RunBaselineOnSplit.
struct BaselineRunOptions {
  // nearest | delaunay | ip_basic | bilateral.
  std::string method;
  std::filesystem::path split_dir;
  std::filesystem::path out_dir;
  // test | train | all (context frames are never predicted).
  std::string partition = "test";
  // Name of a sparse variant of split.json; empty for the default `sparse` files.
  std::string sparse_variant;
  // Worker threads over frames (0: hardware concurrency).
  int threads = 0;

  // Throws dnd::Error naming the first bad option.
  void Check() const;
};

// What a run did.
struct BaselineRunSummary {
  int64_t frames = 0;
  int64_t written = 0;
  // Frames without a sparse file, or whose sparse map has no point (nothing written).
  int64_t no_sparse = 0;
  int64_t empty_sparse = 0;
  std::vector<std::string> skipped_ids;
  double seconds = 0;
};

// Runs the baseline on every selected frame and writes the prediction folder. Throws
// dnd::Error for bad input (unreadable files, unknown method, no frame selected).
BaselineRunSummary RunBaselineOnSplit(const BaselineRunOptions& options);

}  // namespace dnd
