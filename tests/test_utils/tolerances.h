#pragma once
// Named tolerances shared by the tests. Each says what it bounds.
#include <cstdint>
#include <random>

namespace quadsun::test {

// Area agreement with the high-precision reference, relative to the spot area pi r^2 (issue 2).
inline constexpr double kAreaRelTol = 1e-12;
// Seeded generator for property tests: the same cases on every machine.
inline std::mt19937_64 SeededRng(uint64_t seed) { return std::mt19937_64(seed); }
inline double Uniform(std::mt19937_64& rng, double lo, double hi) {
  // Not std::uniform_real_distribution: its output differs between standard libraries.
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

}  // namespace quadsun::test
