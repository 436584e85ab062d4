// The scene presets of `dnd synth`: a metro concourse and a department store, the rig's
// path through them, and the candidate crowd around that path.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/rigid3d.h"
#include "synth/rig.h"
#include "synth/scene_layout.h"

namespace dnd {

// Returns the preset names ("metro", "store").
std::vector<std::string> SynthPresetNames();

// Returns the preset's default share of person pixels (metro 0.13, store 0.07).
double PresetDefaultCrowdShare(const std::string& preset);

// Builds the static part of a preset (no people); throws dnd::Error for unknown presets.
//   metro: an 80 m x 14 m concourse, 4.5 m high: tiled floor, two rows of pillars, posters
//          and signs, textureless and glossy wall panels, turnstiles, stairs, benches, kiosks.
//   store: a 60 m x 20 m hall, 3.6 m high: aisles of shelves with products, shop fronts with
//          glossy windows and signs, counters, displays.
SceneLayout MakePresetStaticLayout(const std::string& preset, uint64_t seed);

// Returns the rig's path in a preset, world_from_rig(t) for t >= 0: walking speed along the
// concourse (or main aisle) with a gentle lateral wander, turning back at the far end.
std::function<Rigid3d(double)> PresetRigPath(const SceneLayout& layout);

// Returns `count` candidate people for the layout, placed around the rig's path over
// [0, duration_s] (walkers ahead of and towards the rig, crossing walkers, standing groups,
// some very close to the cameras), with ids 1..count in order of priority: the generator
// keeps the first N to reach a crowd target. Candidates never come closer than 0.6 m to the
// rig and do not start inside an obstacle.
std::vector<PersonSpec> MakeCrowdCandidates(const SceneLayout& layout,
                                            const RigTrajectory& trajectory, double duration_s,
                                            uint64_t seed, int count);

// Returns the layout of a preset with a fixed crowd of `num_people` candidates for a
// `duration_s` capture of the default rig path (for tests and benchmarks; the generator
// calibrates the count instead).
SceneLayout MakePresetLayout(const std::string& preset, uint64_t seed, double duration_s = 12.0,
                             int num_people = 12);

}  // namespace dnd
