// `dnd bench eval`: speed of the metric kernel and of `dnd eval`, with NumPy side by side.
#include <unistd.h>

#include <time.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "benchmark/bench_registry.h"
#include "benchmark/numpy_side_by_side.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/parallel_for.h"
#include "util/progress.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

struct EvalBenchOptions {
  int width = 640;
  int height = 480;
  int images = 32;
  int threads = 2;
  int repeat = 5;
  std::string work_dir;
  std::string python = "/usr/bin/python3";
  std::string script;
  bool no_numpy = false;
  std::string out;

  void Check() const {
    dnd::Check(width >= 8 && height >= 8, "--width and --height must be >= 8");
    dnd::Check(images >= 1, "--images must be >= 1");
    dnd::Check(threads >= 1, "--threads must be >= 1");
    dnd::Check(repeat >= 1, "--repeat must be >= 1");
  }
};

// CPU seconds of the whole process (all threads) so far.
double ProcessCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Runs the kernel over all images with `threads` threads; returns the best wall time of
// `repeat` and sets `cpu_seconds` to the CPU time of that run (all threads together).
double TimeKernel(const std::vector<DepthMap>& gt, const std::vector<DepthMap>& pred,
                  const std::vector<InstanceMask>& mask, const KernelOptions& kernel, int threads,
                  int repeat, std::vector<ImageSums>* sums, double* cpu_seconds) {
  double best = 1e30;
  sums->assign(gt.size(), ImageSums());
  for (int r = 0; r < repeat; ++r) {
    const double cpu_start = ProcessCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    ParallelFor(gt.size(), threads, [&](size_t i) {
      (*sums)[i] = AccumulateImage(pred[i].data.data(), gt[i].data.data(), mask[i].data.data(),
                                   gt[i].width, gt[i].height, kernel);
    });
    const double wall = Seconds(start);
    if (wall < best) {
      best = wall;
      *cpu_seconds = ProcessCpuSeconds() - cpu_start;
    }
  }
  return best;
}

// Writes a split and TIFF predictions of the images into `work` and returns the best of up
// to three wall times of Evaluate() on them (seconds); `times` gets that run's phases.
double TimeEndToEnd(const fs::path& work, const std::vector<DepthMap>& gt,
                    const std::vector<DepthMap>& pred, const std::vector<InstanceMask>& mask,
                    EvaluateOptions eval_options, int repeat, EvalPhaseTimes* times) {
  std::vector<SyntheticSplitFrame> frames;
  CreateDirectories(work / "pred");
  for (size_t i = 0; i < gt.size(); ++i) {
    SyntheticSplitFrame frame;
    frame.id = "bench" + std::to_string(i);
    frame.gt = gt[i];
    frame.mask = mask[i];
    frames.push_back(std::move(frame));
    WriteDepth(work / "pred" / ("bench" + std::to_string(i) + ".tiff"), pred[i],
               DefaultDepthEncoding());
  }
  WriteSyntheticSplit(work / "split", frames, {0.1, 100.0});
  PredictionInfo info;
  info.method = "bench";
  WritePredictionInfo(work / "pred", info);
  Progress::SetQuiet(true);
  double best_e2e = 1e30;
  for (int r = 0; r < std::min(3, repeat); ++r) {
    EvalPhaseTimes run_times;
    eval_options.phase_times = &run_times;
    const auto start = std::chrono::steady_clock::now();
    Evaluate(work / "split", work / "pred", eval_options);
    const double seconds = Seconds(start);
    if (seconds < best_e2e) {
      best_e2e = seconds;
      *times = run_times;
    }
  }
  Progress::SetQuiet(false);
  return best_e2e;
}

// The largest relative difference between the kernel's and NumPy's metrics over every metric,
// region (F+B, F, B) and image.
double MaxRelativeDifference(const std::vector<ImageSums>& sums, const NumpyMetricsRun& numpy) {
  double worst = 0;
  const SqRelVariant variant = SqRelVariant::kOverGt;
  const std::vector<MetricField>& fields = MetricFields();
  for (size_t i = 0; i < sums.size(); ++i) {
    MetricSums fb = sums[i].f;
    fb.Add(sums[i].b);
    const MetricSums* region[3] = {&fb, &sums[i].f, &sums[i].b};
    for (int r = 0; r < 3; ++r) {
      const DepthMetrics m = FinalizeMetrics(*region[r], variant);
      for (size_t f = 0; f < fields.size(); ++f) {
        const double a = m.*fields[f].member, b = numpy.metrics[r][i][f];
        if (std::isnan(a) && std::isnan(b)) continue;
        worst = std::max(worst, std::abs(a - b) / std::max(1e-3, std::abs(b)));
      }
    }
  }
  return worst;
}

}  // namespace

int RunEvalBench(const std::vector<std::string>& args) {
  EvalBenchOptions options;
  OptionParser parser("dnd bench eval [options]",
                      "Measure the metric kernel (Mpixel/s over all pixels), dnd eval end to end "
                      "(images/s incl. reading TIFFs) and a NumPy implementation side by side.");
  parser.AddInt("width", &options.width, "Image width.");
  parser.AddInt("height", &options.height, "Image height.");
  parser.AddInt("images", &options.images, "Number of synthetic images.");
  parser.AddInt("threads", &options.threads, "Threads over images.");
  parser.AddInt("repeat", &options.repeat, "Repetitions; the best time is reported.");
  parser.AddString("work", &options.work_dir,
                   "Scratch folder for the split and stacks (empty: a temporary folder).");
  parser.AddString("python", &options.python, "Python with NumPy.");
  parser.AddString("script", &options.script,
                   "The NumPy script (empty: benchmark/numpy_metrics.py of the source tree).");
  parser.AddFlag("no-numpy", &options.no_numpy, "Skip the NumPy side by side.");
  parser.AddString("out", &options.out, "Also write the numbers as JSON to this file.");
  if (!parser.Parse(args)) return 0;
  options.Check();
  const bool own_work_dir = options.work_dir.empty();
  const fs::path work =
      own_work_dir ? fs::temp_directory_path() / ("dnd_bench_eval_" + std::to_string(getpid()))
                   : fs::path(options.work_dir);
  CreateDirectories(work);

  std::vector<DepthMap> gt, pred;
  std::vector<InstanceMask> mask;
  for (int i = 0; i < options.images; ++i) {
    SyntheticEvalImage image =
        MakeSyntheticEvalImage(options.width, options.height, 6, 0.1, 1000 + i);
    pred.push_back(MakeNoisyPrediction(image.gt, 0.15, 2000 + i));
    gt.push_back(std::move(image.gt));
    mask.push_back(std::move(image.mask));
  }
  const ResolvedProtocol protocol = ResolveProtocol(ProtocolByName("dnd"), {0.1, 100.0});
  const KernelOptions kernel = MakeKernelOptions(protocol, options.width, options.height);
  const double pixels = static_cast<double>(options.width) * options.height * options.images;

  std::vector<ImageSums> sums;
  double cpu1 = 0, cpun = 0;
  const double t1 = TimeKernel(gt, pred, mask, kernel, 1, options.repeat, &sums, &cpu1);
  double cpu_portable = 0;
  ForceBaselineKernel(true);
  const double t_portable =
      TimeKernel(gt, pred, mask, kernel, 1, options.repeat, &sums, &cpu_portable);
  ForceBaselineKernel(false);
  const double tn =
      TimeKernel(gt, pred, mask, kernel, options.threads, options.repeat, &sums, &cpun);
  const double kernel1 = pixels / t1 / 1e6, kernel_n = pixels / tn / 1e6;
  std::printf(
      "eval kernel [%s], %dx%d, %d images, fused pass (Mpixel/s over all pixels, best "
      "of %d; per CPU-second in brackets, which a busy machine does not distort):\n",
      KernelInstructionSet(), options.width, options.height, options.images, options.repeat);
  std::printf("  1 thread, portable 4-lane kernel: %8.1f Mpixel/s  [%8.1f Mpixel/CPU-s]\n",
              pixels / t_portable / 1e6, pixels / cpu_portable / 1e6);
  std::printf("  1 thread:   %8.1f Mpixel/s  [%8.1f Mpixel/CPU-s]\n", kernel1, pixels / cpu1 / 1e6);
  std::printf("  %d threads: %8.1f Mpixel/s  [%8.1f Mpixel/CPU-s]\n", options.threads, kernel_n,
              pixels / cpun / 1e6);

  // End to end: a split on disk, Evaluate() with the default protocol and bootstrap.
  EvaluateOptions eval_options;
  eval_options.threads = options.threads;
  EvalPhaseTimes times;
  const double best_e2e = TimeEndToEnd(work, gt, pred, mask, eval_options, options.repeat, &times);
  const double images_per_s = options.images / best_e2e;
  const double e2e_mpixel_per_s = images_per_s * options.width * options.height / 1e6;
  const double e2e_mpixel_per_cpu_s = pixels / 1e6 / times.TotalCpuSeconds();
  std::printf(
      "dnd eval end to end (read split, TIFF prediction + ground truth, PNG mask, kernel, "
      "depth bins, %d-sample bootstrap), %d threads: %.1f images/s (%.1f Mpixel/s, %.2f of "
      "the kernel's %d-thread Mpixel/s; per CPU-second %.1f Mpixel, %.2f of the kernel's)\n",
      eval_options.bootstrap.samples, options.threads, images_per_s, e2e_mpixel_per_s,
      e2e_mpixel_per_s / kernel_n, options.threads, e2e_mpixel_per_cpu_s,
      e2e_mpixel_per_cpu_s / (pixels / cpun / 1e6));
  std::printf("%s", times.ToText().c_str());

  nlohmann::json j;
  j["machine_threads"] = std::thread::hardware_concurrency();
  j["width"] = options.width;
  j["height"] = options.height;
  j["images"] = options.images;
  j["threads"] = options.threads;
  j["kernel_instruction_set"] = KernelInstructionSet();
  j["kernel_mpixel_per_s_1_thread"] = kernel1;
  j["portable_kernel_mpixel_per_s_1_thread"] = pixels / t_portable / 1e6;
  j["kernel_mpixel_per_s"] = kernel_n;
  j["kernel_mpixel_per_cpu_s_1_thread"] = pixels / cpu1 / 1e6;
  j["kernel_mpixel_per_cpu_s"] = pixels / cpun / 1e6;
  j["end_to_end_images_per_s"] = images_per_s;
  j["end_to_end_over_kernel"] = e2e_mpixel_per_s / kernel_n;
  j["end_to_end_mpixel_per_cpu_s"] = e2e_mpixel_per_cpu_s;
  j["end_to_end_over_kernel_per_cpu_s"] = e2e_mpixel_per_cpu_s / (pixels / cpun / 1e6);
  j["end_to_end_phase_cpu_s"] = {
      {"open", times.open_s},           {"read_gt", times.read_gt_s},
      {"read_mask", times.read_mask_s}, {"read_pred", times.read_pred_s},
      {"kernel", times.kernel_s},       {"depth_bins", times.depth_bins_s},
      {"summarize", times.summarize_s}, {"provenance", times.provenance_s}};

  int status = 0;
  if (!options.no_numpy) {
    if (!HasNumpy(options.python)) {
      std::printf("numpy: %s cannot import numpy; side by side skipped\n", options.python.c_str());
    } else {
      const fs::path script =
          options.script.empty() ? DefaultNumpyScript() : fs::path(options.script);
      const NumpyMetricsRun numpy =
          RunNumpyMetrics(options.python, script, work / "numpy", gt, pred, mask, protocol.gt_min_m,
                          protocol.gt_max_m, true, std::min(3, options.repeat));
      const double worst = MaxRelativeDifference(sums, numpy);
      std::printf("numpy %s (same formulas in float64, 1 thread): %.1f Mpixel/s\n",
                  numpy.numpy_version.c_str(), numpy.mpixel_per_s);
      std::printf("ratio C++ / numpy: %.1fx (1 thread), %.1fx (%d threads)\n",
                  kernel1 / numpy.mpixel_per_s, kernel_n / numpy.mpixel_per_s, options.threads);
      std::printf(
          "largest relative difference C++ vs numpy over all metrics, regions and images: "
          "%.2g\n",
          worst);
      j["numpy_mpixel_per_s"] = numpy.mpixel_per_s;
      j["numpy_version"] = numpy.numpy_version;
      j["ratio_1_thread"] = kernel1 / numpy.mpixel_per_s;
      j["ratio"] = kernel_n / numpy.mpixel_per_s;
      j["max_relative_difference"] = worst;
      if (worst > 1e-4) {
        std::fprintf(stderr, "error: C++ and numpy metrics differ by %.3g (relative)\n", worst);
        status = 1;
      }
    }
  }
  if (!options.out.empty()) WriteFileAtomic(options.out, j.dump(2) + "\n");
  if (own_work_dir) fs::remove_all(work);
  return status;
}

}  // namespace dnd
