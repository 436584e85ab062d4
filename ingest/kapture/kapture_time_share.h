// The test partition "the last share of a capture's time", as the demo and `dnd experiment` cut
// their synthetic captures.
#pragma once

#include <cstdint>
#include <filesystem>
#include <utility>

namespace dnd {

// Returns the [first, last] raw timestamps of the last `share` (0 < share < 1) of the distinct
// image times in `kapture_dir`'s records_camera.txt; throws dnd::Error naming the folder when it
// has fewer than two image times or `share` is out of range.
std::pair<int64_t, int64_t> LastShareOfImageTimes(const std::filesystem::path& kapture_dir,
                                                  double share);

}  // namespace dnd
