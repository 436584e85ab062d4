#include "metrics/eval_timing.h"

#include <time.h>

#include <cstdio>
#include <utility>
#include <vector>

namespace dnd {

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void EvalPhaseTimes::AddImagePhases(const EvalPhaseTimes& other) {
  read_gt_s += other.read_gt_s;
  read_mask_s += other.read_mask_s;
  read_pred_s += other.read_pred_s;
  kernel_s += other.kernel_s;
  depth_bins_s += other.depth_bins_s;
  images += other.images;
  pixels += other.pixels;
}

double EvalPhaseTimes::TotalCpuSeconds() const {
  return open_s + read_gt_s + read_mask_s + read_pred_s + kernel_s + depth_bins_s + summarize_s +
         provenance_s;
}

std::string EvalPhaseTimes::ToText() const {
  const double total = TotalCpuSeconds();
  const std::vector<std::pair<const char*, double>> phases = {
      {"open split + prediction", open_s},
      {"read ground truth", read_gt_s},
      {"read masks", read_mask_s},
      {"read predictions", read_pred_s},
      {"metric kernel", kernel_s},
      {"depth bins (apart)", depth_bins_s},
      {"summaries + bootstrap", summarize_s},
      {"provenance", provenance_s}};
  std::string out;
  char line[160];
  std::snprintf(line, sizeof(line),
                "eval phases (CPU seconds over all threads; %lld images, %.1f Mpixel, %.3f s "
                "wall):\n",
                static_cast<long long>(images), pixels * 1e-6, wall_s);
  out += line;
  for (const auto& [name, seconds] : phases) {
    std::snprintf(line, sizeof(line), "  %-26s %8.4f s  %5.1f %%\n", name, seconds,
                  total > 0 ? 100.0 * seconds / total : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof(line),
                "  %-26s %8.4f s  (%.1f Mpixel/CPU-s end to end, kernel alone %.1f)\n", "total",
                total, total > 0 ? pixels * 1e-6 / total : 0.0,
                kernel_s > 0 ? pixels * 1e-6 / kernel_s : 0.0);
  out += line;
  return out;
}

}  // namespace dnd
