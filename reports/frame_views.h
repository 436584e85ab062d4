// What the report's figures show of one frame: rgb (person outlines in white), sparse input,
// ground truth and every method's prediction converted to metric depth and aligned as the
// evaluation did, with one depth range for the frame; and shrinking them to tiles.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/evaluate.h"

namespace dnd {

// One method of the figures: its result and its predictions (null: no figure).
struct FigureMethod {
  const EvaluationResult* result = nullptr;
  const PredictionSource* source = nullptr;
};

// The images of one frame at full size.
struct FrameFigures {
  RgbImage rgb;
  // Empty when the frame has none.
  DepthMap sparse;
  DepthMap gt;
  // One per method; empty where the method has no prediction of this frame.
  std::vector<DepthMap> predictions;
  // The colour range of every depth map of the frame (2nd and 98th percentile of the gt), m.
  std::array<double, 2> range_m = {0, 1};
};

// Loads the figures of `frame`. Throws dnd::Error naming the file when one cannot be read.
FrameFigures LoadFrameFigures(const Split& split, const FrameRecord& frame,
                              const std::vector<FigureMethod>& methods);

// Returns `depth` with every valid pixel spread over its 3x3 neighbourhood where that has no
// value, so that single-pixel samples are visible in a figure (display only).
DepthMap DilateForDisplay(const DepthMap& depth);

// Shrinks a depth map to width x height: each output pixel is the mean of the valid values of
// its block (0 when it has none), so that sparse points survive.
DepthMap ShrinkDepth(const DepthMap& depth, int width, int height);

// Shrinks an RGB image by area averaging.
RgbImage ShrinkRgb(const RgbImage& image, int width, int height);

// Returns the largest size within max_width x max_height with the aspect ratio of width x height.
std::array<int, 2> FitSize(int width, int height, int max_width, int max_height);

// Returns a file name for every id (letters, digits, '-', '_' and '.' kept, others '_'; an
// index is appended when two ids would collide), in the order of `ids`.
std::vector<std::string> SafeFileNames(const std::vector<std::string>& ids);

}  // namespace dnd
