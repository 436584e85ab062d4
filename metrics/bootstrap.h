// Seeded percentile bootstrap over images (reproducible across platforms: std::mt19937_64 and
// a fixed index mapping, no std::uniform_int_distribution).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace dnd {

// Parameters of a bootstrap.
struct BootstrapOptions {
  // Resamples drawn (0 disables intervals).
  int samples = 1000;
  uint64_t seed = 0;
  // Two-sided coverage, e.g. 0.95.
  double confidence = 0.95;
};

// Percentile intervals of the mean of each row of `values` (rows: metrics, columns: images),
// all rows resampled with the same image indices. NaN entries of a resample are skipped.
// Returns (low, high) per row; (NaN, NaN) for rows without values or with samples == 0.
std::vector<std::pair<double, double>> BootstrapMeanIntervals(
    const std::vector<std::vector<double>>& values, const BootstrapOptions& options);

// Returns the mean of the non-NaN entries (NaN when there are none).
double MeanIgnoringNaN(const std::vector<double>& values);

}  // namespace dnd
