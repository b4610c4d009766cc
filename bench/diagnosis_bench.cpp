// Diagnosis speed: up to 6000 samples against the whole effect library on 2 threads (target < 10 s
// for every case). Cases: 0 the paper's in-orbit case (saturation + crosstalk concealed in a spin
// time series), 1 a turntable grid with a detector offset, 2 the null grid, and the slow kinds:
// 3 a harness swap, 4 an inverting front end (the wiring step), 5 a thick mask (lens areas), 6 a
// temperature-driven dark current with saturation on the thermal raster (2800 samples), 7 the
// orbit case without attitude (truthless, the same 6000 samples: per-sample direction solves), 8 the
// real sun's disc at 0.5 mV and 16 bits (32 quadrature nodes per sample once it is in the model). The last line
// is the worst case of the set. Reference: one forward-model evaluation of 6000 samples
// (SimulateMany), so the ratio says how many model evaluations a diagnosis costs.
#include <benchmark/benchmark.h>

#include "bench/bench_report.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/signature.h"
#include "sim/sweep.h"

namespace {

using namespace quadsun;
const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

Recording Record(const Scenario& truth) {
  const AttitudeSet set = GenerateAttitudes(truth.attitudes);
  return AsRecording(set, RunSweep(truth.sensor, set, truth.seed, 0, false), truth.name);
}

constexpr int kCases = 9;

// The cases above: the nominal model, the recording, and whether it is truthless.
struct Case {
  Scenario nominal;
  Recording rec;
  bool truthless = false;
};
Case MakeCase(int c) {
  if (c == 0 || c == 7) {
    const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=7740"});
    Scenario truth = ConcealEffects(nominal, {"crosstalk"});
    truth.sensor.electronics.saturation.U_sat_V = 1.2;
    Case out{nominal, Record(truth), c == 7};
    if (c == 7)
      for (auto& s : out.rec.sun) s = Eigen::Vector3d(0, 0, 1);
    return out;
  }
  if (c == 6) {
    const Scenario nominal = LoadScenario(kScen + "thermal_orbit.toml");
    Scenario truth = ConcealEffects(nominal, {"dark_temperature", "saturation"});
    truth.sensor.electronics.saturation.U_sat_V = 1.1;
    return {nominal, Record(truth)};
  }
  if (c == 8) {
    const Scenario nominal = LoadScenario(
        kScen + "grid.toml", {"attitudes.alpha_x_deg.n=78", "attitudes.alpha_y_deg.n=78",
                              "effects.noise.sigma_V=0.0005", "effects.adc.bits=16"});
    return {nominal, Record(ConcealEffects(nominal, {"solar_disc"}))};
  }
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", {"attitudes.alpha_x_deg.n=78", "attitudes.alpha_y_deg.n=78"});
  const char* planted[] = {nullptr,        "detector_offset", nullptr,
                           "channel_swap", "inverted_output", "mask_thickness"};
  return {nominal, Record(planted[c] ? ConcealEffects(nominal, {planted[c]}) : nominal)};
}

void BM_Diagnose(benchmark::State& state) {
  const Case c = MakeCase(static_cast<int>(state.range(0)));
  const Scenario& nominal = c.nominal;
  const Recording& rec = c.rec;
  DiagnosisOptions opt;
  opt.threads = 2;
  opt.truthless = c.truthless;
  size_t effects = 0;
  for (auto _ : state) effects = Diagnose(nominal, rec, opt).effects.size();
  state.SetItemsProcessed(state.iterations());
  state.counters["samples"] = static_cast<double>(rec.sun.size());
  state.counters["effects_found"] = static_cast<double>(effects);
}
BENCHMARK(BM_Diagnose)
    ->DenseRange(0, kCases - 1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

// The signature stage alone (sim/diagnosis/signature.h) on the 78 x 78 grid (6084 samples) with a
// channel that no longer follows the light (C at 0.9 V), 2 threads: two rounds of the search (the
// target: at most 1 s added to a 6000-sample diagnosis).
void BM_SignatureSearch6000(benchmark::State& state) {
  const Case k = MakeCase(2);
  SensorConfig c = k.nominal.sensor;
  c.electronics.noise.enabled = false;
  c.electronics.adc.enabled = false;
  diagnosis::SignatureData d;
  d.sigma = 0.002;
  d.threads = 2;
  for (size_t j = 0; j < k.rec.sun.size(); ++j) {
    const Eigen::Vector3d& s = k.rec.sun[j];
    const Channels m = NoiselessSignals(c, s);
    Channels y = k.rec.signals[j];
    y[2] = 0.9 + (y[0] - m[0]);  // channel A's noise, on a dead channel C
    d.model.push_back(m);
    d.y.push_back(y);
    d.tan.push_back({s.x() / s.z(), s.y() / s.z()});
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  size_t found = 0;
  for (auto _ : state) found = diagnosis::FindSignatures(d).size();
  state.counters["signatures"] = double(found);
}
BENCHMARK(BM_SignatureSearch6000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_ForwardModel6000(benchmark::State& state) {
  const Case k = MakeCase(1);
  const Recording& rec = k.rec;
  SensorConfig c = k.nominal.sensor;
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
  std::map<std::string, double> medians;
  const int rc =
      quadsun::bench::RunWithRatios(argc, argv, {"BM_ForwardModel6000"}, "diagnosis", &medians);
  std::string worst;
  for (const auto& [name, ns] : medians)
    if (name.rfind("BM_Diagnose/", 0) == 0 && (worst.empty() || ns > medians[worst])) worst = name;
  if (!worst.empty())
    std::printf("worst case of the set: %s, %.2f s (target 10 s)\n", worst.c_str(),
                1e-9 * medians[worst]);
  return rc;
}
