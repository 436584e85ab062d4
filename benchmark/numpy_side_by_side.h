// Running benchmark/numpy_metrics.py on the same images as the C++ kernel.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"

namespace dnd {

// What the NumPy script measured and computed.
struct NumpyMetricsRun {
  double seconds = 0;
  double mpixel_per_s = 0;
  std::string numpy_version;
  // Per region (FB, F, B as metrics/evaluate.h), per image: the metrics in MetricFields()
  // order (NaN where the region is empty).
  std::array<std::vector<std::vector<double>>, 3> metrics;
};

// Returns the script's path in the source tree.
std::filesystem::path DefaultNumpyScript();

// Returns true when `python` (a path: it is run with an argument vector, never through a shell)
// can import numpy.
bool HasNumpy(const std::string& python);

// Writes the images as (N, H, W) stacks into `work_dir`, runs `python script` on them
// (ground truth valid in (min_m, max_m), predictions clipped when `clip`), and reads its JSON.
// Throws dnd::Error with the script's exit status when it fails.
NumpyMetricsRun RunNumpyMetrics(const std::string& python, const std::filesystem::path& script,
                                const std::filesystem::path& work_dir,
                                const std::vector<DepthMap>& gt, const std::vector<DepthMap>& pred,
                                const std::vector<InstanceMask>& mask, double min_m, double max_m,
                                bool clip, int repeat);

}  // namespace dnd
