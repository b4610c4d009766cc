// Diagnosis speed: 6000 samples against the whole effect library on 2 threads (target < 10 s).
// Cases: the paper's in-orbit case (saturation + crosstalk concealed in a spin time series), a
// turntable grid with a detector offset, and the null grid. Reference: one forward-model
// evaluation of the same 6000 samples (SimulateMany), so the ratio says how many model
// evaluations a diagnosis costs.
#include <benchmark/benchmark.h>

#include "bench/bench_report.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/sweep.h"

namespace {

using namespace quadsun;
const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

Recording Record(const Scenario& truth) {
  const AttitudeSet set = GenerateAttitudes(truth.attitudes);
  return AsRecording(set, RunSweep(truth.sensor, set, truth.seed, 0, false), truth.name);
}

// Case 0: orbit (duration chosen for ~6000 samples); 1: grid 78 x 78 with an offset; 2: null grid.
std::pair<Scenario, Recording> Case(int c) {
  if (c == 0) {
    const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=7740"});
    Scenario truth = ConcealEffects(nominal, {"crosstalk"});
    truth.sensor.electronics.saturation.U_sat_V = 1.2;
    return {nominal, Record(truth)};
  }
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", {"attitudes.alpha_x_deg.n=78", "attitudes.alpha_y_deg.n=78"});
  return {nominal, Record(c == 1 ? ConcealEffects(nominal, {"detector_offset"}) : nominal)};
}

void BM_Diagnose(benchmark::State& state) {
  const auto [nominal, rec] = Case(static_cast<int>(state.range(0)));
  DiagnosisOptions opt;
  opt.threads = 2;
  size_t effects = 0;
  for (auto _ : state) effects = Diagnose(nominal, rec, opt).effects.size();
  state.SetItemsProcessed(state.iterations());
  state.counters["samples"] = static_cast<double>(rec.sun.size());
  state.counters["effects_found"] = static_cast<double>(effects);
}
BENCHMARK(BM_Diagnose)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_ForwardModel6000(benchmark::State& state) {
  const auto [nominal, rec] = Case(1);
  SensorConfig c = nominal.sensor;
  c.electronics.noise.enabled = false;
  std::vector<Sample> out(rec.sun.size());
  for (auto _ : state) {
    SimulateMany(c, rec.sun.data(), rec.sun.size(), 0, 0, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardModel6000)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(argc, argv, {"BM_ForwardModel6000"}, "diagnosis");
}
