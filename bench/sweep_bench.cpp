// Whole forward-model sweeps of the default scenario (horyu4): time per point, 1 and 2 threads,
// against the single-spot closed form measured in the same run.
#include <benchmark/benchmark.h>

#include "bench/bench_report.h"
#include "geometry/disc_area.h"
#include "sim/calibration.h"
#include "sim/errormap.h"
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

// Whole pipeline of an error map: attitudes, forward model with noise and ADC, the calibrated
// polynomial algorithm, angle error and statistics (issue 6: 1001 x 1001 in <= 100 ms on 2 cores).
void BM_ErrorMap(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0)), threads = static_cast<int>(st.range(1));
  const Scenario cal_sc =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                   {"attitudes.alpha_x_deg.n=101", "attitudes.alpha_y_deg.n=101"});
  const AttitudeSet cal_set = GenerateAttitudes(cal_sc.attitudes);
  const SweepResults cr = RunSweep(cal_sc.sensor, cal_set, 7, 2, false);
  CalibrationSet cs;
  cs.source = "bench";
  for (size_t k = 0; k < cr.n; ++k) {
    cs.sun.push_back(cal_set.sun[k]);
    cs.signals.push_back({cr.signals_V[4 * k], cr.signals_V[4 * k + 1], cr.signals_V[4 * k + 2],
                          cr.signals_V[4 * k + 3]});
  }
  const Calibration cal = Calibrate(cs, Design::Of(cal_sc.sensor), CalibrationOptions{});
  const Scenario sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=" + std::to_string(n),
                                    "attitudes.alpha_y_deg.n=" + std::to_string(n)});
  const bool reuse =
      st.range(2) != 0;  // 1: into the same buffers (steady state); 0: fresh memory per map
  ErrorMap m;
  for (auto _ : st) {
    if (reuse) {
      ComputeErrorMapInto(sc, cal, 5.0, 0.1, threads, m);
      benchmark::DoNotOptimize(m.fine_stats.mean);
    } else {
      benchmark::DoNotOptimize(ComputeErrorMap(sc, cal, 5.0, 0.1, threads));
    }
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long long>(n) * n);
}
BENCHMARK(BM_ErrorMap)
    ->Args({1001, 1, 1})
    ->Args({1001, 2, 1})
    ->Args({1001, 2, 0})
    ->Args({501, 2, 1})
    ->Args({251, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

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
