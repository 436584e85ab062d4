// The test partitions "the last share of a capture's time", as the demo and `dnd experiment` cut
// their synthetic captures, and "every n-th image time" (queries inside the mapped walk).
#pragma once

#include <cstdint>
#include <filesystem>
#include <set>
#include <utility>
#include <vector>

namespace dnd {

// Returns the [first, last] raw timestamps of the last `share` (0 < share < 1) of the distinct
// image times in `kapture_dir`'s records_camera.txt; throws dnd::Error naming the folder when it
// has fewer than two image times or `share` is out of range.
std::pair<int64_t, int64_t> LastShareOfImageTimes(const std::filesystem::path& kapture_dir,
                                                  double share);

// Returns every `n`-th (n >= 2) of the distinct `times`, sorted: those of index k with
// k % n == n / 2, so the first and last times are never chosen (`--test-every`).
std::set<int64_t> EveryNthImageTime(std::vector<int64_t> times, int n);

}  // namespace dnd
