#pragma once
// The SIMD width quadsun's block kernels run at (the electronics chain, the flight algorithm's
// ratios and polynomials, the noise's uniforms): AVX-512, AVX2 or the x86-64 baseline, chosen once
// from the CPU at start-up. Each kernel is one body compiled for every width (always inlined into
// a wrapper per target) with no contraction into fused multiply-adds (-ffp-contract=off on its
// translation unit), so every width gives the same numbers bit for bit as the scalar code: the
// same IEEE operations in the same order per lane. (The area kernel, geometry/disc_area_batch.h,
// and the normals' log/cos, models/random.h, use libmvec's vector functions and have their own
// paths.)
// The block size: points per structure-of-arrays block of the sweeps and maps.
#include <cstddef>

namespace quadsun {

inline constexpr size_t kBlockPoints = 64;

enum class SimdLevel { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };
// The widest level the CPU supports.
SimdLevel SupportedSimd();
// The level the kernels use: SupportedSimd(), or lower after SetSimd.
SimdLevel ActiveSimd();
// Forces a level (tests and benchmarks compare them); one above SupportedSimd() is clamped to it.
// Returns the level now active. Not for concurrent use with running kernels.
SimdLevel SetSimd(SimdLevel level);
const char* SimdName(SimdLevel level);

}  // namespace quadsun

#define QUADSUN_TARGET_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,avx2,fma")))
#define QUADSUN_TARGET_AVX2 __attribute__((target("avx2,fma")))
#define QUADSUN_ALWAYS_INLINE __attribute__((always_inline)) inline
