// The output depth range of the DnD network, from the flags or from the data (no Torch here).
//
// The network maps its sigmoid to inverse depth in [1 / max_depth_m, 1 / min_depth_m], so the
// range bounds every prediction. When `dnd train` is not given --min-depth / --max-depth, it
// derives them from the training pack's manifest (pack/pack_format.h):
//   max_depth_m = depth_valid_range_m[1], split.json's gt_valid_range_m: the range in which the
//                 dataset's depth sensor measures and `dnd eval` scores predictions;
//   min_depth_m = max(depth_valid_range_m[0], kMinDepthShareOfSparseP1 x the sparse depths' p1)
//                 for metric sparse input with points, else depth_valid_range_m[0]; never below
//                 kSmallestMinDepthM and at most max_depth_m / 10.
// A pack written before these fields existed falls back to 0.1 .. 20 m, the earlier defaults.
#pragma once

#include <string>

#include "pack/pack_format.h"

namespace dnd {

// The fraction of the sparse depths' 1st percentile used as the smallest depth: people stand
// closer than the static points COLMAP triangulates, so the range reaches below them.
inline constexpr double kMinDepthShareOfSparseP1 = 0.25;
// The smallest min_depth_m the derivation picks (a split may declare 0).
inline constexpr double kSmallestMinDepthM = 0.05;
// The range of packs without depth fields (the defaults before the range came from the data).
inline constexpr double kFallbackMinDepthM = 0.1;
inline constexpr double kFallbackMaxDepthM = 20.0;

// The chosen range and a sentence on where each end came from (printed and recorded).
struct DepthRange {
  double min_depth_m = 0;
  double max_depth_m = 0;
  std::string min_source;
  std::string max_source;
};

// Returns the range: `flag_min_m` / `flag_max_m` where > 0 (given on the command line), else
// derived from `manifest` as above. Throws dnd::Error when the result is not 0 < min < max.
DepthRange ChooseDepthRange(double flag_min_m, double flag_max_m, const PackManifest& manifest);

}  // namespace dnd
