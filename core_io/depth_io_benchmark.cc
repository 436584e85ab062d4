// Read and write speed of every depth format on a 1024x768 map (the paper's resolution).
// Run: build/bench/depth_io_benchmark
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "core_io/depth_io.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

DepthMap MakeDepth() {
  DepthMap depth(1024, 768, 1, 0.0f);
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      // A smooth scene with 10 % holes, as a LiDAR ground-truth map roughly looks.
      depth.at(x, y) =
          ((x * 7 + y * 13) % 10 == 0) ? 0.0f : 2.0f + 3.0f * std::sin(x * 0.01f) + y * 0.004f;
    }
  }
  return depth;
}

DepthEncoding EncodingFor(int index) {
  static const DepthEncoding kEncodings[] = {
      {"tiff", 0}, {"exr", 0}, {"png16", 1000}, {"npy", 0}, {"kapture_depth", 0}};
  return kEncodings[index];
}

fs::path PathFor(const DepthEncoding& encoding) {
  return fs::temp_directory_path() / ("dnd_depth_bench" + DepthFormatExtension(encoding.format));
}

void BM_WriteDepth(benchmark::State& state) {
  const DepthMap depth = MakeDepth();
  const DepthEncoding encoding = EncodingFor(static_cast<int>(state.range(0)));
  state.SetLabel(encoding.format);
  for (auto _ : state) WriteDepth(PathFor(encoding), depth, encoding);
  state.counters["bytes"] = static_cast<double>(fs::file_size(PathFor(encoding)));
}

void BM_ReadDepth(benchmark::State& state) {
  const DepthMap depth = MakeDepth();
  const DepthEncoding encoding = EncodingFor(static_cast<int>(state.range(0)));
  state.SetLabel(encoding.format);
  WriteDepth(PathFor(encoding), depth, encoding);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ReadDepth(PathFor(encoding), encoding, 1024, 768));
  }
}

BENCHMARK(BM_WriteDepth)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadDepth)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dnd

BENCHMARK_MAIN();
