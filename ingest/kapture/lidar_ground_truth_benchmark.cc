// Throughput of the LiDAR ground-truth steps of `dnd ingest kapture` on sweeps shaped like the
// synthetic metro capture's (32 rings x 900 columns = 28,800 points, binary PCD with
// x y z intensity ring t): PCD reading, de-skew (the exact pose table against KapturePoses per
// point), and projection of 6 sweeps (a 0.3 s window of two LiDARs) into a 640x480 image.
// Run: build/bench/lidar_ground_truth_benchmark
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "ingest/kapture/ground_truth_source.h"
#include "ingest/kapture/lidar_ground_truth.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

constexpr int kRings = 32;
constexpr int kColumns = 900;

// A sweep inside a 20 x 20 x 4 m box around the sensor, fired column by column over 0.1 s.
LidarSweep MakeSweep() {
  LidarSweep sweep;
  for (int c = 0; c < kColumns; ++c) {
    const double azimuth = 2 * M_PI * c / kColumns;
    for (int r = 0; r < kRings; ++r) {
      const double elevation = (-15.0 + 30.0 * r / (kRings - 1)) * M_PI / 180.0;
      const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth),
                              std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      const double range =
          std::min({10.0 / std::max(1e-6, std::abs(d.x())), 10.0 / std::max(1e-6, std::abs(d.y())),
                    2.0 / std::max(1e-6, std::abs(d.z()))});
      sweep.points.push_back((range * d).cast<float>());
      sweep.time_offset_ns.push_back(std::llround(
          static_cast<double>(static_cast<float>(c * (0.1 / kColumns) + r * 1e-6)) * 1e9));
    }
  }
  return sweep;
}

fs::path WriteSweepPcd(const LidarSweep& sweep) {
  const fs::path path = fs::temp_directory_path() / "dnd_lidar_bench.pcd";
  std::ofstream out(path, std::ios::binary);
  const size_t n = sweep.points.size();
  out << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity ring t\nSIZE 4 4 4 4 2 4\n"
         "TYPE F F F F U F\nCOUNT 1 1 1 1 1 1\nWIDTH "
      << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
  for (size_t i = 0; i < n; ++i) {
    char bytes[22];
    const float intensity = 0.5f;
    const uint16_t ring = static_cast<uint16_t>(i % kRings);
    const float t = static_cast<float>(sweep.time_offset_ns[i] * 1e-9);
    std::memcpy(bytes, sweep.points[i].data(), 12);
    std::memcpy(bytes + 12, &intensity, 4);
    std::memcpy(bytes + 16, &ring, 2);
    std::memcpy(bytes + 18, &t, 4);
    out.write(bytes, 22);
  }
  return path;
}

// A rig moving at 1 m/s and turning at 0.3 rad/s, trajectory rows at 100 Hz for 2 s.
KaptureCapture MakeCapture() {
  KaptureCapture capture;
  for (int k = 0; k <= 200; ++k) {
    const double s = k * 0.01;
    Rigid3d world_from_rig;
    world_from_rig.rotation = Eigen::AngleAxisd(0.3 * s, Eigen::Vector3d::UnitZ());
    world_from_rig.translation = Eigen::Vector3d(s, 0.2 * s, 0);
    capture.trajectories["rig"][1'000'000 + k * 10'000] = world_from_rig.Inverse();
  }
  Rigid3d lidar_from_rig;
  lidar_from_rig.translation = Eigen::Vector3d(0, 0, -0.3);
  capture.rigs["rig"]["lidar"] = lidar_from_rig;
  return capture;
}

void BM_ReadPcdSweep(benchmark::State& state) {
  const fs::path path = WriteSweepPcd(MakeSweep());
  for (auto _ : state) benchmark::DoNotOptimize(ReadPcdSweep(path));
  state.SetItemsProcessed(state.iterations() * kRings * kColumns);
}
BENCHMARK(BM_ReadPcdSweep)->Unit(benchmark::kMillisecond);

// range(0): 1 = the exact pose table (what the ingest uses), 0 = KapturePoses per firing time.
void BM_DeskewSweep(benchmark::State& state) {
  const LidarSweep sweep = MakeSweep();
  const KaptureCapture capture = MakeCapture();
  const KapturePoses poses(capture, TimestampUnit::kMicroseconds, 50'000'000);
  const auto table =
      WorldFromSensorTable::Create(capture, poses, TimestampUnit::kMicroseconds, "lidar");
  const int64_t start_ns = 1'500'000'000;
  state.SetLabel(state.range(0) == 1 ? "pose table" : "KapturePoses");
  for (auto _ : state) {
    int64_t missing = 0;
    if (state.range(0) == 1) {
      size_t cursor = 0;
      benchmark::DoNotOptimize(DeskewSweepToWorldWith(
          sweep, start_ns, [&](int64_t t) { return table->At(t, &cursor); }, &missing));
    } else {
      benchmark::DoNotOptimize(DeskewSweepToWorld(
          sweep, start_ns,
          [&](int64_t t) -> std::optional<Rigid3d> {
            const std::optional<Rigid3d> lidar_from_world = poses.SensorFromWorldAtNs("lidar", t);
            if (!lidar_from_world) return std::nullopt;
            return lidar_from_world->Inverse();
          },
          &missing));
    }
  }
  state.SetItemsProcessed(state.iterations() * kRings * kColumns);
}
BENCHMARK(BM_DeskewSweep)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Items: point projections (6 sweeps per image).
void BM_ProjectGroundTruth(benchmark::State& state) {
  const LidarSweep sweep = MakeSweep();
  std::vector<std::vector<Eigen::Vector3f>> clouds(6, sweep.points);
  std::vector<const std::vector<Eigen::Vector3f>*> pointers;
  for (const auto& cloud : clouds) pointers.push_back(&cloud);
  const Camera camera = Camera::Pinhole(640, 480, 500, 500, 320, 240);
  Rigid3d cam_from_world;  // looking along +x of the world (camera z = world x)
  cam_from_world.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())).inverse();
  const GroundTruthProjectionOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ProjectGroundTruth(pointers, cam_from_world, camera, options));
  }
  state.SetItemsProcessed(state.iterations() * 6 * kRings * kColumns);
}
BENCHMARK(BM_ProjectGroundTruth)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dnd

BENCHMARK_MAIN();
