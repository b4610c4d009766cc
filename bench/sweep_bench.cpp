// Whole forward-model sweeps of the default scenario (horyu4): time per point, 1 and 2 threads,
// against the single-spot closed form measured in the same run.
#include <benchmark/benchmark.h>

#include "bench/bench_report.h"
#include "geometry/disc_area.h"
#include "sim/scenario.h"
#include "sim/sweep.h"

namespace quadsun {
namespace {

void BM_Sweep(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0)), threads = static_cast<int>(st.range(1));
  Scenario sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                             {"attitudes.alpha_x_deg.n=" + std::to_string(n),
                              "attitudes.alpha_y_deg.n=" + std::to_string(n)});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  for (auto _ : st) benchmark::DoNotOptimize(RunSweep(sc.sensor, set, sc.seed, threads, false));
  st.SetItemsProcessed(st.iterations() * set.Size());
}
BENCHMARK(BM_Sweep)->Args({101, 1})->Args({101, 2})->Args({1001, 1})->Args({1001, 2})->Unit(
    benchmark::kMillisecond);

void BM_KernelOnly(benchmark::State& st) {
  const DetectorLayout L{1.45, 0.1};
  double x = -0.8;
  for (auto _ : st) {
    benchmark::DoNotOptimize(DiscPieces(x, 0.3 * x, 0.5, L));
    x = x > 0.8 ? -0.8 : x + 1e-4;
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_KernelOnly);

}  // namespace
}  // namespace quadsun

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(argc, argv, "BM_KernelOnly", "point");
}
