// Uniform random subsampling of a sparse (or dense) depth map, for the paper's sparsity sweep.
//
// The generator is std::mt19937_64 seeded with Fnv1a64(frame_key) ^ seed, and indices are
// drawn by rejection sampling from its raw 64-bit output (no std::uniform_int_distribution,
// whose algorithm the C++ standard leaves open), so a (seed, key) pair selects the same pixels
// with every compiler and standard library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/image.h"

namespace dnd {

// Returns the 64-bit FNV-1a hash of `text`.
uint64_t Fnv1a64(const std::string& text);

// Returns a map holding `num_points` of `source`'s valid pixels chosen uniformly at random
// without replacement (all of them when it has fewer; `num_available` receives how many it
// had). `frame_key` (usually the frame id) decorrelates frames that share a seed.
DepthMap SubsampleUniform(const DepthMap& source, int64_t num_points, uint64_t seed,
                          const std::string& frame_key, int64_t* num_available = nullptr);

}  // namespace dnd
