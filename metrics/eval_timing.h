// Where the time of Evaluate() goes: CPU seconds per phase, summed over its threads.
#pragma once

#include <cstdint>
#include <string>

namespace dnd {

// CPU seconds (CLOCK_THREAD_CPUTIME_ID, which other processes on a busy machine do not
// distort) per phase of Evaluate(), summed over the worker threads, and its wall time.
struct EvalPhaseTimes {
  // ReadSplit, PredictionSource::Open and the split hash.
  double open_s = 0;
  // Ground-truth depth files (reading and decoding).
  double read_gt_s = 0;
  // Instance-mask PNGs (reading and decoding).
  double read_mask_s = 0;
  // Prediction files (reading and decoding; resizing when the protocol resizes).
  double read_pred_s = 0;
  // The fused metric pass over every image (alignment included), with the depth-bin sums.
  double kernel_s = 0;
  // Depth-bin metrics computed apart from the fused pass (more bins than it holds).
  double depth_bins_s = 0;
  // Region summaries: per-image means and the bootstrap intervals.
  double summarize_s = 0;
  // Provenance of the result.
  double provenance_s = 0;
  // Wall seconds of the whole Evaluate() call.
  double wall_s = 0;
  int64_t images = 0;
  int64_t pixels = 0;

  // Adds the per-image phases of `other` (read_*, kernel, depth_bins, images, pixels).
  void AddImagePhases(const EvalPhaseTimes& other);
  // Returns the CPU seconds of all phases together.
  double TotalCpuSeconds() const;
  // Returns a few lines: each phase in CPU seconds and its share, and Mpixel per CPU-second.
  std::string ToText() const;
};

// CPU seconds of the calling thread so far.
double ThreadCpuSeconds();

}  // namespace dnd
