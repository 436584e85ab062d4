// Small order statistics shared by the metrics and the baselines.
#pragma once

#include <algorithm>
#include <vector>

namespace dnd {

// Returns the median of `values` (the mean of the two middle values when the count is even),
// reordering them; `values` must not be empty.
inline double Median(std::vector<double>* values) {
  const size_t n = values->size();
  const size_t mid = n / 2;
  std::nth_element(values->begin(), values->begin() + static_cast<std::ptrdiff_t>(mid),
                   values->end());
  double median = (*values)[mid];
  if (n % 2 == 0) {
    const double below =
        *std::max_element(values->begin(), values->begin() + static_cast<std::ptrdiff_t>(mid));
    median = 0.5 * (median + below);
  }
  return median;
}

}  // namespace dnd
