// Evaluation of a prediction against a split's ground truth, and RESULT.json.
//
// Only frames with `partition: test` and a ground-truth file are evaluated; predictions are
// matched by frame id. Per image, one fused pass gives the sums of the regions F (mask > 0),
// B (mask == 0) and F+B; images without a mask enter F+B only.
//
// The result and its RESULT.json format (schema "dnd.eval_result") are in
// metrics/eval_result.h, the text table and CSV in metrics/eval_table.h; both are included.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/split.h"
#include "metrics/bootstrap.h"
#include "metrics/eval_result.h"
#include "metrics/eval_timing.h"
#include "metrics/eval_table.h"
#include "metrics/prediction.h"
#include "metrics/protocol.h"

namespace dnd {

// Options of Evaluate().
struct EvaluateOptions {
  EvalProtocol protocol;
  // Row label; empty: pred.json's `method`, else the prediction's file or folder name.
  std::string method_name;
  // Evaluate the frames that have predictions and count the others instead of failing.
  bool allow_missing = false;
  // Score a metric prediction whose median is ~1000x the ground truth's instead of refusing it
  // as millimetres (metrics/prediction_checks.h).
  bool allow_scale = false;
  // Worker threads over images (0: hardware concurrency).
  int threads = 0;
  BootstrapOptions bootstrap;
  // Lower edges of the depth bins for per-bin metrics (metrics/depth_bins.h); empty: none.
  std::vector<double> depth_bin_edges_m = {0, 5, 10, 20};
  // Where Evaluate() writes the CPU seconds of its phases; null: nowhere. Results never
  // depend on it.
  EvalPhaseTimes* phase_times = nullptr;

  // Throws dnd::Error naming the first bad option.
  void Check() const;
};

// The decoded ground truth and instance masks of the frames Evaluate() scores (test partition,
// with a ground-truth file), read once so that repeated evaluations on the same split (every
// epoch of a training loop) do not read and decode the files again. Results are bit-identical
// to evaluating on the split's files.
struct EvalGroundTruth {
  Split split;
  // SplitHash of split.dir when the files were read ("" when the split has no frames.jsonl).
  std::string split_hash;
  // Per frame index of `split`: the ground truth (empty for frames Evaluate() skips) and the
  // instance mask (empty when the frame has none).
  std::vector<DepthMap> depth;
  std::vector<InstanceMask> mask;

  // Reads the ground truth and masks of `split`'s test frames on `threads` workers (0: all
  // cores); throws dnd::Error with Evaluate()'s message for unreadable or mis-sized files.
  static EvalGroundTruth Read(Split split, int threads);
  // Returns how many frames have their ground truth here.
  size_t NumFrames() const;
};

// Evaluates `pred` on the test frames of `split`. Throws dnd::Error for bad input: a missing
// prediction (unless allow_missing; the message lists them), unreadable files, size mismatches
// without resizing, invalid predictions under invalid_prediction = error, a prediction
// without one finite positive value, a metric prediction in millimetres (unless allow_scale).
EvaluationResult Evaluate(const Split& split, const PredictionSource& pred,
                          const EvaluateOptions& options);

// Evaluates `pred` on the test frames of `ground_truth.split`, taking their ground truth and
// masks from memory instead of the files; the same result as Evaluate(ground_truth.split, ...).
EvaluationResult Evaluate(const EvalGroundTruth& ground_truth, const PredictionSource& pred,
                          const EvaluateOptions& options);

// Reads the split and the prediction, then evaluates (the API behind `dnd eval`).
EvaluationResult Evaluate(const std::filesystem::path& split_dir,
                          const std::filesystem::path& pred_path, const EvaluateOptions& options);

// Computes the region summaries of `result` from its images (per-image mean, bootstrap
// interval, pooled); Evaluate() calls it.
void SummarizeRegions(EvaluationResult* result);

}  // namespace dnd
