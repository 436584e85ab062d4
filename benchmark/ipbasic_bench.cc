// `dnd bench ipbasic`: ms/image of IP-Basic (and optionally every baseline) at 640x480 and
// 1024x768, on synthetic sparse inputs.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include <time.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "benchmark/baselines/completion.h"
#include "benchmark/bench_registry.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"

namespace dnd {

namespace {

struct IpBasicBenchOptions {
  int repeat = 5;
  int points = 1000;
  double density = 0.05;
  bool all_methods = false;
  std::string out;

  void Check() const {
    dnd::Check(repeat >= 1, "--repeat must be >= 1");
    dnd::Check(points >= 1, "--points must be >= 1");
    dnd::Check(density > 0 && density <= 1, "--density must be in (0, 1]");
  }
};

double ProcessCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int RunIpBasicBench(const std::vector<std::string>& args) {
  IpBasicBenchOptions options;
  OptionParser parser("dnd bench ipbasic [options]",
                      "Measure IP-Basic's ms/image at 640x480 and 1024x768 on a sparse "
                      "SfM-like input (--points) and a LiDAR-like input (--density).");
  parser.AddInt("repeat", &options.repeat, "Runs per case; the median is reported.");
  parser.AddInt("points", &options.points, "Points of the SfM-like input.");
  parser.AddDouble("density", &options.density, "Share of pixels of the LiDAR-like input.");
  parser.AddFlag("all-methods", &options.all_methods, "Measure every baseline, not only IP-Basic.");
  parser.AddString("out", &options.out, "Also write the numbers as JSON to this file.");
  if (!parser.Parse(args)) return 0;
  options.Check();
  const int sizes[2][2] = {{640, 480}, {1024, 768}};
  nlohmann::json j = nlohmann::json::array();
  const int opencv_threads = cv::getNumThreads();
  cv::setNumThreads(1);  // one thread, OpenCV's internal parallel loops included
  std::printf("%-10s %-10s %-22s %12s %14s\n", "method", "size", "input", "ms/image",
              "CPU ms/image");
  for (const BaselineMethod& method : BaselineMethods()) {
    if (!options.all_methods && method.name != "ip_basic") continue;
    for (const auto& size : sizes) {
      const SyntheticEvalImage image = MakeSyntheticEvalImage(size[0], size[1], 6, 0.0, 5);
      const int lidar_points = static_cast<int>(options.density * size[0] * size[1]);
      const std::pair<std::string, int> inputs[2] = {
          {"sfm " + std::to_string(options.points) + " points", options.points},
          {"lidar " + std::to_string(lidar_points) + " points", lidar_points}};
      for (const auto& [label, count] : inputs) {
        const DepthMap sparse = SampleSparse(image.gt, count, 9);
        std::vector<double> ms, cpu_ms;
        for (int r = 0; r < options.repeat; ++r) {
          const double cpu_start = ProcessCpuSeconds();
          const auto start = std::chrono::steady_clock::now();
          const DepthMap dense = method.run(sparse, &image.rgb);
          ms.push_back(
              1e3 *
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
          cpu_ms.push_back(1e3 * (ProcessCpuSeconds() - cpu_start));
          Check(dense.width == size[0], "baseline returned a wrong size");
        }
        std::sort(ms.begin(), ms.end());
        std::sort(cpu_ms.begin(), cpu_ms.end());
        const double median = ms[ms.size() / 2];
        const double cpu_median = cpu_ms[cpu_ms.size() / 2];
        char size_text[32];
        std::snprintf(size_text, sizeof(size_text), "%dx%d", size[0], size[1]);
        std::printf("%-10s %-10s %-22s %12.2f %14.2f\n", method.name.c_str(), size_text,
                    label.c_str(), median, cpu_median);
        j.push_back({{"method", method.name},
                     {"width", size[0]},
                     {"height", size[1]},
                     {"points", count},
                     {"ms_per_image", median},
                     {"cpu_ms_per_image", cpu_median}});
      }
    }
  }
  cv::setNumThreads(opencv_threads);
  std::printf("(1 thread, median of %d runs; CPU ms is not inflated by other load)\n",
              options.repeat);
  if (!options.out.empty()) WriteFileAtomic(options.out, j.dump(2) + "\n");
  return 0;
}

}  // namespace dnd
