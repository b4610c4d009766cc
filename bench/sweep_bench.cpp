// Whole forward-model sweeps of the default scenario (horyu4): time per point, 1 and 2 threads,
// against the single-spot closed form measured in the same run.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "bench/bench_report.h"
#include "geometry/disc_area.h"
#include "geometry/disc_area_batch.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/io/errors.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"
#include "sim/run/resources.h"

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

// The same sweep with the HORYU-IV pinhole over a pin-cushion PSD (scenarios/psd_horyu4.toml: the
// same grid, noise and ADC; the electrodes from the clipped disc's moments, docs/psd.md). Target:
// within 1.5x BM_Sweep per point (the ratio printed against it).
void BM_SweepPsd(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0)), threads = static_cast<int>(st.range(1));
  Scenario sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/psd_horyu4.toml",
                             {"attitudes.alpha_x_deg.n=" + std::to_string(n),
                              "attitudes.alpha_y_deg.n=" + std::to_string(n)});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  for (auto _ : st) benchmark::DoNotOptimize(RunSweep(sc.sensor, set, sc.seed, threads, false));
  st.SetItemsProcessed(st.iterations() * set.Size());
}
BENCHMARK(BM_SweepPsd)->Args({1001, 1})->Args({1001, 2})->Unit(benchmark::kMillisecond);

// Whole pipeline of an error map: attitudes, forward model with noise and ADC, the calibrated
// polynomial algorithm, angle error and statistics (issue 6: 1001 x 1001 in <= 100 ms on 2 cores).
void BM_ErrorMap(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0)), threads = static_cast<int>(st.range(1));
  const Scenario cal_sc =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                   {"attitudes.alpha_x_deg.n=101", "attitudes.alpha_y_deg.n=101"});
  const CalibrationSet cs = SimulateCalibrationSet(cal_sc, 7, 2);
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

// The inner loop of a trade study (issue 4 builds `quadsun trade` on it): for each of 32 x 32
// designs (pinhole diameter x height) simulate a 101 x 101 attitude grid twice (calibration and
// evaluation noise), calibrate the polynomial, compute the error map and its statistics. OpenMP
// across designs. Target (issue 6): <= 10 s on 2 cores. Item = one design.
void BM_TradeDesignLoop(benchmark::State& st) {
  const int nd = static_cast<int>(st.range(0));
  const Scenario base =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                   {"attitudes.alpha_x_deg.n=101", "attitudes.alpha_y_deg.n=101"});
  const AttitudeSet set = GenerateAttitudes(base.attitudes);
  for (auto _ : st) {
    double acc = 0;
#pragma omp parallel for schedule(dynamic) reduction(+ : acc) num_threads(2)
    for (int q = 0; q < nd * nd; ++q) {
      Scenario sc = base;
      sc.sensor.optics.pinhole.diameter_mm = 0.5 + 1.0 * (q % nd) / (nd - 1);
      sc.sensor.optics.pinhole.height_mm = 1.5 + 6.0 * (q / nd) / (nd - 1);
      const SweepResults cr = RunSweep(sc.sensor, set, sc.seed + 1, 1, false);
      CalibrationSet cs;
      cs.source = "trade";
      cs.sun.assign(set.sun.begin(), set.sun.end());
      for (size_t k = 0; k < cr.n; ++k)
        cs.signals.push_back({cr.signals_V[4 * k], cr.signals_V[4 * k + 1], cr.signals_V[4 * k + 2],
                              cr.signals_V[4 * k + 3]});
      try {
        const Calibration cal = Calibrate(cs, Design::Of(sc.sensor), CalibrationOptions{});
        ErrorMap m;
        m.set = set;
        m.source_attitudes = sc.attitudes;
        ComputeErrorMapInto(sc, cal, 5.0, 0.1, 1, m);
        acc += m.fine_stats.mean;
      } catch (const InputError&) {  // a design the data cannot calibrate: counted, skipped
      }
    }
    benchmark::DoNotOptimize(acc);
  }
  st.SetItemsProcessed(st.iterations() * nd * nd);
}
BENCHMARK(BM_TradeDesignLoop)->Arg(32)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Peak resident memory of a 1001 x 1001 sweep that does not store per-point areas (issue 6:
// < 200 MB). Run alone for a meaningful figure: build/bench/sweep_bench --benchmark_filter=Memory
void BM_SweepMemory(benchmark::State& st) {
  Scenario sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                             {"attitudes.alpha_x_deg.n=1001", "attitudes.alpha_y_deg.n=1001"});
  for (auto _ : st) {
    const AttitudeSet set = GenerateAttitudes(sc.attitudes);
    benchmark::DoNotOptimize(RunSweep(sc.sensor, set, sc.seed, 2, false));
  }
  const double peak = PeakResidentMemory_MB();
  st.counters["peak_rss_MB"] = peak;
  std::printf("peak resident memory after a 1001 x 1001 sweep without areas: %.1f MB\n", peak);
}
BENCHMARK(BM_SweepMemory)->Iterations(1)->Unit(benchmark::kMillisecond);

// The map's per-point kernel alone (MapPoints: forward model with noise and ADC, the calibrated
// polynomial, the angle error; 1 thread) on a 1001 x 1001 grid generated beforehand, against the
// exact areas alone for the same spots (BM_AreasOnly: the batch kernel, what the kernel cannot do
// without). Issue 24: the kernel within 2.5x the areas.
struct KernelFixture {
  Scenario sc;
  Calibration cal;
  AttitudeSet set;
  std::vector<double> cx, cy;
  static const KernelFixture& Get() {
    static const KernelFixture f = [] {
      KernelFixture k;
      const Scenario cal_sc =
          LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                       {"attitudes.alpha_x_deg.n=101", "attitudes.alpha_y_deg.n=101"});
      k.cal = Calibrate(SimulateCalibrationSet(cal_sc, 7, 2), Design::Of(cal_sc.sensor),
                        CalibrationOptions{});
      k.sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml",
                          {"attitudes.alpha_x_deg.n=1001", "attitudes.alpha_y_deg.n=1001"});
      k.set = GenerateAttitudes(k.sc.attitudes);
      for (const auto& s : k.set.sun) {
        const Eigen::Vector2d c = SpotCentre_D(k.sc.sensor.optics, s);
        k.cx.push_back(c.x());
        k.cy.push_back(c.y());
      }
      return k;
    }();
    return f;
  }
};

void BM_KernelOnly(benchmark::State& st) {
  const KernelFixture& f = KernelFixture::Get();
  const size_t n = f.set.Size();
  std::vector<double> signals(4 * n), err(n), ex(n), ey(n);
  std::vector<uint32_t> status(n), flags(n);
  std::vector<uint8_t> fine(n);
  for (auto _ : st) {
    MapPoints(f.sc, f.cal, f.set.sun.data(), n, 0, 1,
              {signals.data(), status.data(), err.data(), flags.data(), ex.data(), ey.data(),
               fine.data()});
    benchmark::DoNotOptimize(err.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long long>(n));
}
BENCHMARK(BM_KernelOnly)->Unit(benchmark::kMillisecond);

void BM_AreasOnly(benchmark::State& st) {
  const KernelFixture& f = KernelFixture::Get();
  const size_t n = f.set.Size();
  std::vector<double> out(n * kNumPieces);
  for (auto _ : st) {
    DiscPiecesBatch(n, f.cx.data(), f.cy.data(), 0.5 * f.sc.sensor.optics.pinhole.diameter_mm,
                    f.sc.sensor.layout, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long long>(n));
}
BENCHMARK(BM_AreasOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadsun

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(
      argc, argv, {"BM_ErrorMap/1001/1/1", "BM_AreasOnly", "BM_Sweep/1001/2"}, "point");
}
