// Speed of the per-frame steps of the Kinect ingesters (TUM RGB-D, NYUv2) on the real fixture
// frames: SIFT sparsification, uniform subsampling, NYU depth registration and PnP.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core_io/image_io.h"
#include "ingest/nyu/nyu_raw.h"
#include "ingest/nyu/pnp_chain.h"
#include "ingest/sparsify/sift_sparsify.h"
#include "ingest/sparsify/uniform_subsample.h"
#include "ingest/tum/tum_reader.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path Data() { return fs::path(DND_SHARED_DATA_DIR); }

void BM_SiftSparsifyTum640x480(benchmark::State& state) {
  if (!fs::exists(Data() / "tum" / "TUM_color.png")) {
    state.SkipWithError("real TUM fixture absent");
    return;
  }
  const RgbImage rgb = ReadRgb(Data() / "tum" / "TUM_color.png");
  const DepthMap depth = ReadTumDepth(Data() / "tum" / "TUM_depth.png");
  SiftSparsifyOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SparsifyAtSiftKeypoints(rgb, depth, nullptr, options));
  }
}
BENCHMARK(BM_SiftSparsifyTum640x480)->Unit(benchmark::kMillisecond);

void BM_SubsampleUniform200(benchmark::State& state) {
  if (!fs::exists(Data() / "tum" / "TUM_depth.png")) {
    state.SkipWithError("real TUM fixture absent");
    return;
  }
  const DepthMap depth = ReadTumDepth(Data() / "tum" / "TUM_depth.png");
  uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SubsampleUniform(depth, 200, seed++, "frame"));
  }
}
BENCHMARK(BM_SubsampleUniform200)->Unit(benchmark::kMillisecond);

void BM_NyuRegisterDepth640x480(benchmark::State& state) {
  if (!fs::exists(Data() / "nyuv2" / "NYU_depth.pgm")) {
    state.SkipWithError("real NYU fixture absent");
    return;
  }
  const NyuDepthRegistration registration(NyuToolboxCalibration());
  const DepthMap raw = ReadNyuRawDepth(Data() / "nyuv2" / "NYU_depth.pgm");
  for (auto _ : state) benchmark::DoNotOptimize(registration.Register(raw));
}
BENCHMARK(BM_NyuRegisterDepth640x480)->Unit(benchmark::kMillisecond);

void BM_NyuPnpSameFrame(benchmark::State& state) {
  if (!fs::exists(Data() / "nyuv2" / "NYU_depth.pgm")) {
    state.SkipWithError("real NYU fixture absent");
    return;
  }
  const NyuDepthRegistration registration(NyuToolboxCalibration());
  const RgbImage rgb = registration.UndistortRgb(ReadRgb(Data() / "nyuv2" / "NYU_color.ppm"));
  const DepthMap depth = registration.Register(ReadNyuRawDepth(Data() / "nyuv2" / "NYU_depth.pgm"));
  PnpChainOptions options;
  const PnpFeatures previous = ExtractPnpFeatures(rgb, options);
  for (auto _ : state) {
    const PnpFeatures current = ExtractPnpFeatures(rgb, options);
    benchmark::DoNotOptimize(EstimatePoseFromPrevious(
        previous, depth, current, registration.calibration().rgb_camera, options));
  }
}
BENCHMARK(BM_NyuPnpSameFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dnd

BENCHMARK_MAIN();
