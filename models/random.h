#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, index, stream), so results
// do not depend on thread count or evaluation order, and are the same with every standard library
// (std::normal_distribution is not). Hash: SplitMix64 finaliser applied to a combined counter.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace quadsun {

inline uint64_t SplitMix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform in (0, 1) for draw `stream` of point `index` under `seed`.
inline double CounterUniform(uint64_t seed, uint64_t index, uint64_t stream) {
  const uint64_t h =
      SplitMix64(SplitMix64(SplitMix64(seed) ^ index) ^ (stream * 0xD1B54A32D192ED03ull));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

// Standard normal by Box-Muller from two counter uniforms (streams 2k, 2k+1).
inline double CounterNormal(uint64_t seed, uint64_t index, uint64_t k) {
  const double u1 = CounterUniform(seed, index, 2 * k), u2 = CounterUniform(seed, index, 2 * k + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace quadsun
