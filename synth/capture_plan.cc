// PlanCapture (declared in synth/synth.h): the capture's timing, scene, rig and trajectory, and
// its crowd, chosen among candidates on low-resolution previews.
#include "synth/synth.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "synth/capture_text.h"
#include "synth/people.h"
#include "synth/presets.h"
#include "synth/scene.h"
#include "util/parallel_for.h"

namespace dnd {

namespace {

// For low-resolution previews of all candidates: per pixel, the candidates seen before the
// static scene (see SynthScene::PeopleAlongRay).
std::vector<std::vector<int>> PreviewPeople(const SceneLayout& static_layout,
                                            const std::vector<PersonSpec>& candidates,
                                            const SynthRig& rig, const RigTrajectory& trajectory,
                                            const std::vector<double>& times, int threads) {
  SceneLayout layout = static_layout;
  layout.people = candidates;
  const SynthScene scene(layout);
  std::vector<std::vector<int>> people;
  for (double t : times) {
    for (const RigCamera& camera : rig.cameras) {
      const Camera small = camera.camera.Rescaled(std::max(8, camera.camera.width / 4),
                                                  std::max(8, camera.camera.height / 4));
      const PixelRays rays = PixelRays::ForCamera(small);
      const Rigid3d world_from_cam = trajectory.WorldFromRig(t) * camera.cam_from_rig.Inverse();
      const size_t offset = people.size();
      people.resize(offset + rays.directions.size());
      ParallelFor(rays.directions.size(), threads, [&](size_t i) {
        people[offset + i] =
            scene.PeopleAlongRay(world_from_cam.translation,
                                 world_from_cam.rotation * rays.directions[i].cast<double>(), t);
      });
    }
  }
  return people;
}

// Picks candidates in priority order, skipping any that would overshoot the target share of
// person pixels by more than a margin, until the share reaches the target. Returns the chosen
// candidate indices (ascending) and their preview share.
std::vector<int> SelectCrowd(const std::vector<std::vector<int>>& pixels, int num_candidates,
                             double target, double* share) {
  std::vector<std::vector<int>> pixels_of(num_candidates);
  for (size_t i = 0; i < pixels.size(); ++i) {
    for (int person : pixels[i]) pixels_of[person].push_back(static_cast<int>(i));
  }
  std::vector<char> covered(pixels.size(), 0);
  const double total = std::max<double>(1.0, static_cast<double>(pixels.size()));
  const double margin = 0.1 * target + 0.002;
  int64_t covered_count = 0;
  std::vector<int> chosen;
  for (int person = 0; person < num_candidates; ++person) {
    if (covered_count / total >= target - 0.05 * target) break;
    int64_t gain = 0;
    for (int i : pixels_of[person]) gain += covered[i] ? 0 : 1;
    if ((covered_count + gain) / total > target + margin) continue;
    for (int i : pixels_of[person]) covered[i] = 1;
    covered_count += gain;
    chosen.push_back(person);
  }
  *share = covered_count / total;
  return chosen;
}

}  // namespace

SynthCapturePlan PlanCapture(const SynthOptions& options) {
  options.Check();
  const uint64_t seed = static_cast<uint64_t>(options.seed);
  SynthCapturePlan plan;
  // Timing.
  plan.frame_us.resize(options.frames);
  for (int k = 0; k < options.frames; ++k) plan.frame_us[k] = std::llround(k * 1e6 / options.fps);
  const int64_t last_frame_us = plan.frame_us.back();
  plan.num_sweeps = options.lidar ? last_frame_us / kSynthSweepUs + 1 : 0;
  plan.end_us =
      std::max(last_frame_us + 30000, plan.num_sweeps * kSynthSweepUs) + kSynthTrajectoryStepUs;
  const double duration_s = SynthSeconds(last_frame_us);

  // Scene, rig and trajectory.
  plan.layout = MakePresetStaticLayout(options.preset, seed);
  plan.rig =
      SynthRig::Default(options.cameras, options.width, options.height, options.lidar_noise_m);
  if (options.depth_sensor) {
    plan.depth_sensors.push_back(MakeKinectDepthSensor(plan.rig.cameras[0], options.depth_fps));
    plan.depth_sensors.back().writes_exact = options.depth_model == "exact";
    // Depth frames until 30 ms after the last image (the trajectory covers 40 ms after it).
    plan.depth_frame_us.push_back(
        DepthFrameTimesUs(plan.depth_sensors.back(), last_frame_us + 30000));
  }
  const std::function<Rigid3d(double)> path = PresetRigPath(plan.layout);
  for (int64_t us = 0; us <= plan.end_us; us += kSynthTrajectoryStepUs) {
    plan.trajectory.AddKnot(SynthSeconds(us), path(SynthSeconds(us)));
  }

  // Crowd: candidates in priority order, chosen on low-resolution previews.
  plan.target_person_share =
      options.crowd >= 0 ? options.crowd : PresetDefaultCrowdShare(options.preset);
  const int pool = options.preset == "store" ? 150 : 80;
  const std::vector<PersonSpec> candidates =
      MakeCrowdCandidates(plan.layout, plan.trajectory, duration_s, seed, pool);
  plan.num_candidates = static_cast<int>(candidates.size());
  std::vector<double> preview_times;
  const int num_previews = std::min(options.frames, 40);
  for (int k = 0; k < num_previews; ++k) {
    const int frame = num_previews == 1 ? 0 : k * (options.frames - 1) / (num_previews - 1);
    preview_times.push_back(SynthSeconds(plan.frame_us[frame]));
  }
  std::vector<int> chosen;
  if (plan.target_person_share > 0 && !candidates.empty()) {
    const std::vector<std::vector<int>> pixels = PreviewPeople(
        plan.layout, candidates, plan.rig, plan.trajectory, preview_times, options.threads);
    chosen = SelectCrowd(pixels, static_cast<int>(candidates.size()), plan.target_person_share,
                         &plan.preview_person_share);
  }
  // Instance ids 1..N in priority order.
  for (int index : chosen) {
    plan.layout.people.push_back(candidates[index]);
    plan.layout.people.back().id = static_cast<int>(plan.layout.people.size());
  }
  return plan;
}

}  // namespace dnd
