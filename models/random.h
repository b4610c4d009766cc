#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, index, stream), so results
// do not depend on thread count or evaluation order. Hash: SplitMix64 finaliser applied to a
// combined counter; normals by Box-Muller.
//
// Normals come in blocks of 8 points x 4 channels through one code path (AVX-512 with glibc's
// libmvec log/cos where the CPU has it, a scalar path otherwise), so a draw is the same wherever
// its point falls in a batch. (The two paths may differ in the last bit of a normal; on one machine
// the path is fixed.)
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace quadsun {

inline uint64_t SplitMix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The key of point `index` under a hashed seed, and draw `stream` of that point.
inline uint64_t PointKey(uint64_t hashed_seed, uint64_t index) {
  return SplitMix64(hashed_seed ^ index);
}
inline double StreamUniform(uint64_t point_key, uint64_t stream) {
  const uint64_t h = SplitMix64(point_key ^ (stream * 0xD1B54A32D192ED03ull));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

// Uniform in (0, 1) for draw `stream` of point `index` under `seed`.
inline double CounterUniform(uint64_t seed, uint64_t index, uint64_t stream) {
  return StreamUniform(PointKey(SplitMix64(seed), index), stream);
}

// Standard normals for channels 0..3 of points index0 .. index0 + n - 1: out[k * 4 + channel].
// Channel c of point i uses uniforms (2c, 2c + 1): sqrt(-2 ln u1) cos(2 pi u2).
void CounterNormals(uint64_t seed, uint64_t index0, size_t n, double* out);

// One normal (channel k of point `index`), from the same block code.
double CounterNormal(uint64_t seed, uint64_t index, uint64_t k);

}  // namespace quadsun
