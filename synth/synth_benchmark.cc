// Speed of the synthetic generator: frames per second of rgb + depth + mask rendering at
// 640x480 and 1024x768, LiDAR points per second, and the cost of writing one frame's files.
//   build/bench/synth_benchmark [--benchmark_filter=...]
// Thread count: the `threads` argument of each benchmark (2 = the dev VM's cores).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "synth/lidar.h"
#include "synth/presets.h"
#include "synth/rig.h"
#include "synth/scene.h"
#include "util/file_util.h"

namespace dnd {
namespace {

struct Fixture {
  Fixture() : layout(MakePresetLayout("metro", 0, 12.0, 14)), scene(layout) {
    trajectory = RigTrajectory::Sample(PresetRigPath(scene.layout()), 13.0, 0.01);
  }
  SceneLayout layout;
  SynthScene scene;
  RigTrajectory trajectory;
};

Fixture& GetFixture() {
  static Fixture fixture;
  return fixture;
}

void RenderFrames(benchmark::State& state, int width, int height) {
  Fixture& f = GetFixture();
  const SynthRig rig = SynthRig::Default(2, width, height, 0.01);
  const int threads = static_cast<int>(state.range(0));
  int64_t frame = 0;
  for (auto _ : state) {
    const double t = 0.1 * (frame % 100);
    const RigCamera& camera = rig.cameras[frame % 2];
    const Rigid3d cam_from_world = camera.cam_from_rig * f.trajectory.WorldFromRig(t).Inverse();
    RenderSettings settings;
    settings.num_threads = threads;
    settings.noise_seed = static_cast<uint64_t>(frame);
    RenderOutput output;
    f.scene.Render(camera.camera, cam_from_world, t, settings, &output);
    benchmark::DoNotOptimize(output.rgb.data.data());
    ++frame;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frame), benchmark::Counter::kIsRate);
}

void BM_Render640x480(benchmark::State& state) { RenderFrames(state, 640, 480); }
void BM_Render1024x768(benchmark::State& state) { RenderFrames(state, 1024, 768); }
BENCHMARK(BM_Render640x480)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render1024x768)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderDepthOnly640x480(benchmark::State& state) {
  Fixture& f = GetFixture();
  const SynthRig rig = SynthRig::Default(2, 640, 480, 0.01);
  int64_t frame = 0;
  for (auto _ : state) {
    const double t = 0.1 * (frame % 100);
    const RigCamera& camera = rig.cameras[frame % 2];
    const DepthMap depth = f.scene.RenderDepth(
        camera.camera, camera.cam_from_rig * f.trajectory.WorldFromRig(t).Inverse(), t,
        state.range(1) != 0, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(depth.data.data());
    ++frame;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frame), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderDepthOnly640x480)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_LidarSweep(benchmark::State& state) {
  Fixture& f = GetFixture();
  const SynthRig rig = SynthRig::Default(2, 640, 480, 0.01);
  const int threads = static_cast<int>(state.range(0));
  int64_t points = 0, sweep = 0;
  for (auto _ : state) {
    const std::vector<LidarPoint> cloud =
        CastLidarSweep(f.scene, rig.lidars[sweep % 2], f.trajectory, 0.1 * (sweep % 100),
                       static_cast<uint64_t>(sweep), threads, state.range(1) != 0);
    points += static_cast<int64_t>(cloud.size());
    ++sweep;
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LidarSweep)
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_PeopleWindowBuild(benchmark::State& state) {
  Fixture& f = GetFixture();
  int64_t window = 1000;
  for (auto _ : state) {
    // A ray at a new 0.1 s window forces the motion-blurred people geometry to be built.
    const RayHit hit = f.scene.CastRay(Eigen::Vector3d(5, 0, 1), Eigen::Vector3d(1, 0, 0),
                                       0.1 * static_cast<double>(window++) + 0.05, false);
    benchmark::DoNotOptimize(hit.distance_m);
    f.scene.ReleaseWindowsBefore(0.1 * static_cast<double>(window - 1));
  }
}
BENCHMARK(BM_PeopleWindowBuild)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WriteFrameFiles(benchmark::State& state) {
  Fixture& f = GetFixture();
  const SynthRig rig = SynthRig::Default(2, 640, 480, 0.01);
  RenderSettings settings;
  settings.num_threads = 2;
  RenderOutput output;
  f.scene.Render(rig.cameras[0].camera,
                 rig.cameras[0].cam_from_rig * f.trajectory.WorldFromRig(1.0).Inverse(), 1.0,
                 settings, &output);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "dnd_synth_benchmark";
  CreateDirectories(dir);
  for (auto _ : state) {
    WriteRgb(dir / "rgb.png", output.rgb);
    WriteInstanceMask(dir / "mask.png", output.mask);
    WriteDepth(dir / "depth.tiff", output.depth, DefaultDepthEncoding());
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteFrameFiles)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace dnd

BENCHMARK_MAIN();
