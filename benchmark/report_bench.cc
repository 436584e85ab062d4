// `dnd bench report`: the time and folder size of `dnd report` for a generated split (synthetic
// rooms with people, sparse points) and the classical fills as methods: the four baselines on
// the split's sparse input and on a denser sample (N methods, 8 by default).
#include <stdlib.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "benchmark/baselines/completion.h"
#include "benchmark/bench_registry.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "reports/eval_report.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/parallel_for.h"
#include "util/progress.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double LoadAverage() {
  double load[1] = {-1};
  return getloadavg(load, 1) == 1 ? load[0] : -1;
}

uint64_t FolderBytes(const fs::path& dir) {
  uint64_t bytes = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) bytes += entry.file_size();
  }
  return bytes;
}

}  // namespace

int RunReportBench(const std::vector<std::string>& args) {
  int frames = 835, methods = 8, width = 1024, height = 768, threads = 2, points = 1000;
  std::string work;
  bool reuse = false, no_frame_pages = false, no_3d = false;
  OptionParser parser("dnd bench report --work DIR [options]",
                      "Generate a split and the classical fills as methods, evaluate them, then "
                      "time `dnd report` and measure its folder.");
  parser.AddString("work", &work, "Scratch folder (split, predictions, results, report).", true);
  parser.AddInt("frames", &frames, "Test frames.");
  parser.AddInt("methods", &methods, "Methods (the 4 fills on the sparse input, then on 4x it).");
  parser.AddInt("width", &width, "Image width.");
  parser.AddInt("height", &height, "Image height.");
  parser.AddInt("points", &points, "Sparse points per frame.");
  parser.AddInt("threads", &threads, "Threads for every stage.");
  parser.AddFlag("reuse", &reuse, "Reuse the split, predictions and results already in --work.");
  parser.AddFlag("no-frame-pages", &no_frame_pages,
                 "Report without drill-down pages (to time them by difference).");
  parser.AddFlag("no-3d", &no_3d, "Report without 3D views (to time them by difference).");
  if (!parser.Parse(args)) return 0;
  Check(frames >= 1 && methods >= 1 && methods <= 8 && width >= 16 && height >= 16 && points >= 1 &&
            threads >= 1,
        "bench report: need frames >= 1, methods in [1, 8], size >= 16x16, points >= 1, "
        "threads >= 1");
  const fs::path dir = work;
  const std::vector<BaselineMethod>& fills = BaselineMethods();
  std::vector<std::string> names;
  for (int m = 0; m < methods; ++m) {
    names.push_back(fills[m % 4].name + "@" + std::to_string(m < 4 ? points : 4 * points));
  }
  DepthEncoding encoding{"png16", 1000};
  if (!reuse) {
    // Split and predictions, one frame at a time (PNG16 in mm, to keep the disk use small).
    const auto start = std::chrono::steady_clock::now();
    fs::remove_all(dir);
    std::vector<FrameRecord> records(static_cast<size_t>(frames));
    Progress progress("generate", frames);
    ParallelFor(static_cast<size_t>(frames), threads, [&](size_t i) {
      SyntheticEvalImage image =
          MakeSyntheticEvalImage(width, height, 2 + static_cast<int>(i % 7), 0.1, 5000 + i);
      SyntheticSplitFrame frame;
      frame.id = "frame" + std::to_string(100000 + i).substr(1);
      frame.gt = image.gt;
      frame.mask = image.mask;
      frame.rgb = image.rgb;
      frame.sparse = SampleSparse(image.gt, points, 7000 + i);
      const DepthMap dense = SampleSparse(image.gt, 4 * points, 9000 + i);
      records[i] =
          WriteSyntheticSplitFrame(dir / "split", frame, static_cast<int64_t>(i), encoding);
      for (int m = 0; m < methods; ++m) {
        const DepthMap pred = fills[m % 4].run(m < 4 ? frame.sparse : dense, &frame.rgb);
        WriteDepth(dir / ("pred" + std::to_string(m)) / (frame.id + ".png"), pred, encoding);
      }
      progress.Advance();
    });
    progress.Finish();
    WriteSyntheticSplitInfo(dir / "split", records, {0.1, 100.0}, encoding);
    for (int m = 0; m < methods; ++m) {
      PredictionInfo info;
      info.method = names[m];
      info.format = "png16";
      info.scale = 1000;
      WritePredictionInfo(dir / ("pred" + std::to_string(m)), info);
    }
    std::printf("generate: %d frames, %d methods, %dx%d: %.1f s\n", frames, methods, width, height,
                Since(start));
    const auto eval_start = std::chrono::steady_clock::now();
    for (int m = 0; m < methods; ++m) {
      EvaluateOptions options;
      options.threads = threads;
      const fs::path pred = dir / ("pred" + std::to_string(m));
      WriteResult(dir / ("result" + std::to_string(m) + ".json"),
                  Evaluate(dir / "split", pred, options));
    }
    std::printf("dnd eval: %d methods: %.1f s\n", methods, Since(eval_start));
  }
  std::vector<ReportMethod> report_methods;
  for (int m = 0; m < methods; ++m) {
    report_methods.push_back(
        {dir / ("result" + std::to_string(m) + ".json"), dir / ("pred" + std::to_string(m))});
  }
  EvaluationReportOptions options;
  options.threads = threads;
  options.title = "dnd bench report";
  options.frame_pages = !no_frame_pages;
  options.views_3d = !no_3d;
  fs::remove_all(dir / "report");
  const double load_start = LoadAverage();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  const Split split = ReadSplit(dir / "split");
  WriteEvaluationReport(split, report_methods, options, dir / "report");
  const double wall = Since(start), cpu = ProcessCpuSeconds() - cpu_start;
  // With --reuse, the split's size.
  frames = static_cast<int>(split.frames.size());
  if (!split.frames.empty()) {
    width = split.frames[0].camera.width;
    height = split.frames[0].camera.height;
  }
  const uint64_t bytes = FolderBytes(dir / "report");
  std::printf(
      "dnd report: %d frames x %d methods at %dx%d, %d threads: %.1f s wall, %.1f CPU-s; "
      "folder %.1f MB; load average %.1f -> %.1f\n",
      frames, methods, width, height, threads, wall, cpu, bytes / 1e6, load_start, LoadAverage());
  return 0;
}

}  // namespace dnd
