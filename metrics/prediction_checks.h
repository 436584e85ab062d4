// Checks of a loaded prediction against its ground truth before it is scored (`dnd eval`):
// a prediction without one usable value, and a metric prediction in the wrong unit.
#pragma once

#include <string>

#include "core/image.h"

namespace dnd {

// Throws dnd::Error "frame <id>: prediction has no finite positive value (...)" when no pixel of
// `pred` is finite and > 0 (NaN-only, negative or all-zero predictions).
void CheckPredictionHasValues(const DepthMap& pred, const std::string& frame_id);

// Returns median(pred) / median(gt) over the pixels where both are finite and > 0 (0 when there
// is no such pixel). Sizes must agree.
double MedianPredictionOverGroundTruth(const DepthMap& pred, const DepthMap& gt);

// Throws dnd::Error naming the frame with a hint about units when a metric prediction's median
// is 300 to 3000 times the ground truth's (millimetres written as metres).
void CheckMetricPredictionUnits(const DepthMap& pred, const DepthMap& gt,
                                const std::string& frame_id);

}  // namespace dnd
