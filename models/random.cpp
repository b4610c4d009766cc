#include "models/random.h"

#include <immintrin.h>

#include <algorithm>

extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_log(__m512d);
extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_cos(__m512d);

namespace quadsun {
namespace {

constexpr int kPoints = 8, kDraws = kPoints * 4;

void Uniforms(uint64_t seed, uint64_t index0, double* u1, double* u2) {
  const uint64_t hs = SplitMix64(seed);
  for (int p = 0; p < kPoints; ++p) {
    const uint64_t hp = PointKey(hs, index0 + p);
    for (int c = 0; c < 4; ++c) {
      u1[p * 4 + c] = StreamUniform(hp, 2 * c);
      u2[p * 4 + c] = StreamUniform(hp, 2 * c + 1);
    }
  }
}

__attribute__((target("avx512f,avx512dq"))) void Block512(uint64_t seed, uint64_t index0,
                                                          double* out) {
  alignas(64) double u1[kDraws], u2[kDraws];
  Uniforms(seed, index0, u1, u2);
  const __m512d m2 = _mm512_set1_pd(-2.0), tau = _mm512_set1_pd(2 * std::numbers::pi);
  for (int v = 0; v < kDraws / 8; ++v) {
    const __m512d r = _mm512_sqrt_pd(_mm512_mul_pd(m2, _ZGVeN8v_log(_mm512_load_pd(u1 + 8 * v))));
    _mm512_storeu_pd(
        out + 8 * v,
        _mm512_mul_pd(r, _ZGVeN8v_cos(_mm512_mul_pd(tau, _mm512_load_pd(u2 + 8 * v)))));
  }
}

void BlockScalar(uint64_t seed, uint64_t index0, double* out) {
  double u1[kDraws], u2[kDraws];
  Uniforms(seed, index0, u1, u2);
  for (int q = 0; q < kDraws; ++q)
    out[q] = std::sqrt(-2.0 * std::log(u1[q])) * std::cos(2 * std::numbers::pi * u2[q]);
}

using BlockFn = void (*)(uint64_t, uint64_t, double*);
const BlockFn kBlock = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")
                           ? Block512
                           : BlockScalar;

}  // namespace

void CounterNormals(uint64_t seed, uint64_t index0, size_t n, double* out) {
  // Blocks are aligned to multiples of 8 in index, so a point's draws never depend on index0.
  const uint64_t first = index0 - index0 % kPoints;
  double block[kDraws];
  for (uint64_t b = first; b < index0 + n; b += kPoints) {
    kBlock(seed, b, block);
    for (int p = 0; p < kPoints; ++p) {
      const uint64_t index = b + p;
      if (index < index0 || index >= index0 + n) continue;
      std::copy(block + 4 * p, block + 4 * p + 4, out + 4 * (index - index0));
    }
  }
}

double CounterNormal(uint64_t seed, uint64_t index, uint64_t k) {
  double four[4];
  CounterNormals(seed, index, 1, four);
  return four[k];
}

}  // namespace quadsun
