#include "ingest/sparsify/uniform_subsample.h"

#include <cmath>
#include <random>
#include <vector>

#include "util/error.h"

namespace dnd {

uint64_t Fnv1a64(const std::string& text) {
  uint64_t hash = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ull;
  }
  return hash;
}

namespace {

// Returns a uniform integer in [0, bound) from the raw generator output (rejection sampling).
uint64_t UniformBelow(std::mt19937_64& engine, uint64_t bound) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % bound;
  while (true) {
    const uint64_t value = engine();
    if (value < limit) return value % bound;
  }
}

}  // namespace

DepthMap SubsampleUniform(const DepthMap& source, int64_t num_points, uint64_t seed,
                          const std::string& frame_key, int64_t* num_available) {
  Check(num_points >= 0, "uniform subsampling: number of points must be >= 0, got ", num_points);
  std::vector<size_t> valid;
  for (size_t i = 0; i < source.data.size(); ++i) {
    const float d = source.data[i];
    if (std::isfinite(d) && d > 0) valid.push_back(i);
  }
  if (num_available != nullptr) *num_available = static_cast<int64_t>(valid.size());
  DepthMap out(source.width, source.height, 1, 0.0f);
  const size_t keep = std::min<size_t>(valid.size(), static_cast<size_t>(num_points));
  std::mt19937_64 engine(Fnv1a64(frame_key) ^ seed);
  // Partial Fisher-Yates: the first `keep` entries become a uniform random subset.
  for (size_t i = 0; i < keep; ++i) {
    const size_t j = i + static_cast<size_t>(UniformBelow(engine, valid.size() - i));
    std::swap(valid[i], valid[j]);
    out.data[valid[i]] = source.data[valid[i]];
  }
  return out;
}

}  // namespace dnd
