// Counter-based random numbers for the synthetic generator.
//
// Every random draw is a pure function of (seed, stream ids), never of a thread's state, so
// the generated files do not depend on the thread count: a pixel's or a LiDAR ray's noise is
// seeded by its frame and index.
#pragma once

#include <cmath>
#include <cstdint>

namespace dnd {

// Returns the SplitMix64 finaliser of `x` (a good 64-bit mixing function).
inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Returns a hash of the pair (a, b).
inline uint64_t HashCombine(uint64_t a, uint64_t b) { return SplitMix64(a ^ SplitMix64(b)); }

// Returns a hash of three values.
inline uint64_t Hash3(uint64_t a, uint64_t b, uint64_t c) {
  return HashCombine(HashCombine(a, b), c);
}

// Maps a hash to a double in [0, 1).
inline double HashToUnit(uint64_t hash) {
  return static_cast<double>(hash >> 11) * (1.0 / 9007199254740992.0);
}

// A small deterministic generator (SplitMix64 stream) seeded from a hash.
class Rng {
 public:
  // Starts the stream at `seed`.
  explicit Rng(uint64_t seed) : state_(seed) {}
  // Returns the next 64 random bits.
  uint64_t Next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return SplitMix64(state_);
  }
  // Returns a double uniform in [0, 1).
  double Uniform() { return HashToUnit(Next()); }
  // Returns a double uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Returns an integer uniform in [0, n) (n > 0).
  int UniformInt(int n) { return static_cast<int>(Uniform() * n) % n; }
  // Returns a standard normal draw (Box-Muller, one value per call).
  double Normal() {
    const double u1 = 1.0 - Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace dnd
