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

// Function-local statics: the kernels' own start-up constants (disc_area_batch.cpp, random.cpp)
// read them during static initialisation, whatever the translation units' order.
std::atomic<SimdLevel>& Active() {
  static std::atomic<SimdLevel> active{SupportedSimd()};
  return active;
}

}  // namespace

SimdLevel SupportedSimd() {
  static const SimdLevel supported = Detect();
  return supported;
}
SimdLevel ActiveSimd() { return Active().load(std::memory_order_relaxed); }

SimdLevel SetSimd(SimdLevel level) {
  const SimdLevel l = std::min(level, SupportedSimd());
  Active().store(l, std::memory_order_relaxed);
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
