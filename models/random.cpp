#include "models/random.h"

#include <immintrin.h>

#include <algorithm>

#include "geometry/simd.h"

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

// GCC 12's AVX-512 intrinsics pass _mm512_undefined_*() as their pass-through operand, which
// -Wuninitialized and -Wmaybe-uninitialized report at every inlined call (GCC bug 105593, fixed in
// GCC 13): silenced for the AVX-512 functions of this file only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define QS_AVX512 __attribute__((target("avx512f,avx512dq"), always_inline)) inline

QS_AVX512 __m512i SplitMix512(__m512i z) {
  z = _mm512_add_epi64(z, _mm512_set1_epi64(static_cast<long long>(0x9E3779B97F4A7C15ull)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 30)),
                         _mm512_set1_epi64(static_cast<long long>(0xBF58476D1CE4E5B9ull)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 27)),
                         _mm512_set1_epi64(static_cast<long long>(0x94D049BB133111EBull)));
  return _mm512_xor_si512(z, _mm512_srli_epi64(z, 31));
}

// StreamUniform of 8 point keys: the same integer hash, (h >> 11) converted exactly (< 2^53).
QS_AVX512 __m512d Uniform512(__m512i point_key, uint64_t stream) {
  const __m512i h = SplitMix512(_mm512_xor_si512(
      point_key, _mm512_set1_epi64(static_cast<long long>(stream * 0xD1B54A32D192ED03ull))));
  return _mm512_mul_pd(
      _mm512_add_pd(_mm512_cvtepu64_pd(_mm512_srli_epi64(h, 11)), _mm512_set1_pd(0.5)),
      _mm512_set1_pd(0x1.0p-53));
}

// The 8 points' keys, their uniforms and normals in vectors over the points (each lane the scalar
// path's numbers), then transposed to out[point * 4 + channel].
__attribute__((target("avx512f,avx512dq"))) void Block512(uint64_t seed, uint64_t index0,
                                                          double* out) {
  const __m512i index = _mm512_add_epi64(_mm512_set1_epi64(static_cast<long long>(index0)),
                                         _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0));
  const __m512i key = SplitMix512(
      _mm512_xor_si512(_mm512_set1_epi64(static_cast<long long>(SplitMix64(seed))), index));
  const __m512d m2 = _mm512_set1_pd(-2.0), tau = _mm512_set1_pd(2 * std::numbers::pi);
  alignas(64) double normal[4][kPoints];
  for (int c = 0; c < 4; ++c) {
    const __m512d r = _mm512_sqrt_pd(_mm512_mul_pd(m2, _ZGVeN8v_log(Uniform512(key, 2 * c))));
    _mm512_store_pd(normal[c],
                    _mm512_mul_pd(r, _ZGVeN8v_cos(_mm512_mul_pd(tau, Uniform512(key, 2 * c + 1)))));
  }
  for (int p = 0; p < kPoints; ++p)
    for (int c = 0; c < 4; ++c) out[4 * p + c] = normal[c][p];
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

void BlockScalar(uint64_t seed, uint64_t index0, double* out) {
  double u1[kDraws], u2[kDraws];
  Uniforms(seed, index0, u1, u2);
  for (int q = 0; q < kDraws; ++q)
    out[q] = std::sqrt(-2.0 * std::log(u1[q])) * std::cos(2 * std::numbers::pi * u2[q]);
}

using BlockFn = void (*)(uint64_t, uint64_t, double*);
// The widest path the CPU has (not the level SetSimd forces: the two paths' log and cos may
// differ in the last bit, models/random.h).
const BlockFn kBlock = SupportedSimd() >= SimdLevel::kAvx512 ? Block512 : BlockScalar;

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
