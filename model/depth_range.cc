#include "model/depth_range.h"

#include <algorithm>

#include "util/error.h"

namespace dnd {

DepthRange ChooseDepthRange(double flag_min_m, double flag_max_m, const PackManifest& manifest) {
  DepthRange range;
  const auto& valid = manifest.depth_valid_range_m;
  if (flag_max_m > 0) {
    range.max_depth_m = flag_max_m;
    range.max_source = "--max-depth";
  } else if (valid) {
    range.max_depth_m = (*valid)[1];
    range.max_source = "the split's gt_valid_range_m";
  } else {
    range.max_depth_m = kFallbackMaxDepthM;
    range.max_source = "fallback (the pack records no depth range)";
  }
  if (flag_min_m > 0) {
    range.min_depth_m = flag_min_m;
    range.min_source = "--min-depth";
  } else if (valid) {
    range.min_depth_m = (*valid)[0];
    range.min_source = "the split's gt_valid_range_m";
    const auto& sparse = manifest.sparse_depth_m;
    if (sparse && sparse->count > 0 && manifest.sparse_scale == "metric" &&
        kMinDepthShareOfSparseP1 * sparse->p1 > range.min_depth_m) {
      range.min_depth_m = kMinDepthShareOfSparseP1 * sparse->p1;
      range.min_source = StrCat(kMinDepthShareOfSparseP1, " x the sparse depths' p1 (",
                                sparse->p1, " m)");
    }
    range.min_depth_m = std::clamp(range.min_depth_m, kSmallestMinDepthM,
                                   std::max(kSmallestMinDepthM, range.max_depth_m / 10));
  } else {
    range.min_depth_m = kFallbackMinDepthM;
    range.min_source = "fallback (the pack records no depth range)";
  }
  Check(range.min_depth_m > 0 && range.max_depth_m > range.min_depth_m,
        "need 0 < --min-depth < --max-depth, got ", range.min_depth_m, " (", range.min_source,
        ") and ", range.max_depth_m, " (", range.max_source, ")");
  return range;
}

}  // namespace dnd
