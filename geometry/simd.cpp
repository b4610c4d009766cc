#include "geometry/simd.h"

#include <algorithm>
#include <atomic>

namespace quadsun {
namespace {

SimdLevel Detect() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return SimdLevel::kAvx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return SimdLevel::kAvx2;
  return SimdLevel::kBaseline;
}

const SimdLevel kSupported = Detect();
std::atomic<SimdLevel> active{kSupported};

}  // namespace

SimdLevel SupportedSimd() { return kSupported; }
SimdLevel ActiveSimd() { return active.load(std::memory_order_relaxed); }

SimdLevel SetSimd(SimdLevel level) {
  const SimdLevel l = std::min(level, kSupported);
  active.store(l, std::memory_order_relaxed);
  return l;
}

const char* SimdName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kAvx512:
      return "avx512";
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kBaseline:
      break;
  }
  return "baseline";
}

}  // namespace quadsun
