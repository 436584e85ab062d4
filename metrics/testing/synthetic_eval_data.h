// Small synthetic evaluation data with known answers, for tests and the workloads of `dnd
// bench` (library dnd_metrics_testing, not part of dnd_metrics): a depth field with closer
// "people", their mask, and writing it all as a split.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/split.h"

namespace dnd {

// Ground truth, person mask and colour of one synthetic image.
struct SyntheticEvalImage {
  DepthMap gt;
  InstanceMask mask;
  RgbImage rgb;
};

// Makes a deterministic image: a room (floor, walls, 2..8 m) with `num_people` box-shaped
// people 1..4 m away, and a share `hole_fraction` of ground-truth pixels set to 0 (no value).
SyntheticEvalImage MakeSyntheticEvalImage(int width, int height, int num_people,
                                          double hole_fraction, uint64_t seed);

// Returns `gt` with multiplicative log-normal noise of standard deviation `log_sigma` (and the
// given seed); pixels without ground truth get the nearest valid value of their row (or 1 m).
DepthMap MakeNoisyPrediction(const DepthMap& gt, double log_sigma, uint64_t seed);

// One frame of a test split.
struct SyntheticSplitFrame {
  std::string id;
  Partition partition = Partition::kTest;
  DepthMap gt;
  // Empty: the frame has no mask.
  InstanceMask mask;
  // Empty: no sparse file.
  DepthMap sparse;
  // Empty: a grey image of the ground truth's size is written.
  RgbImage rgb;
};

// Writes a split folder (rgb/, gt/ as float TIFF, mask/, sparse/ as float TIFF, split.json,
// frames.jsonl) with PINHOLE cameras of the images' size and `gt_valid_range_m`; stats carry
// num_gt, num_sparse and crowd_density (share of mask pixels).
void WriteSyntheticSplit(const std::filesystem::path& dir,
                         const std::vector<SyntheticSplitFrame>& frames,
                         const std::array<double, 2>& gt_valid_range_m);

// Writes one frame's files into a split folder (rgb/, gt/, mask/, sparse/; depth in
// `encoding`) and returns its record; WriteSyntheticSplitInfo() then writes split.json and
// frames.jsonl. For splits too large to hold in memory.
FrameRecord WriteSyntheticSplitFrame(const std::filesystem::path& dir,
                                     const SyntheticSplitFrame& frame, int64_t index,
                                     const DepthEncoding& encoding);
void WriteSyntheticSplitInfo(const std::filesystem::path& dir,
                             const std::vector<FrameRecord>& records,
                             const std::array<double, 2>& gt_valid_range_m,
                             const DepthEncoding& encoding);

// Returns a sparse map that keeps `num_points` randomly chosen valid pixels of `gt`.
DepthMap SampleSparse(const DepthMap& gt, int num_points, uint64_t seed);

}  // namespace dnd
