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

#include <cmath>
#include <cstdio>

#include "bench/bench_report.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/signature/resolve.h"
#include "sim/diagnosis/signature/signature.h"
#include "sim/pipeline/sweep.h"
#include "sim/run/resources.h"

namespace {

using namespace quadsun;
const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

Recording Record(const Scenario& truth) {
  const AttitudeSet set = GenerateAttitudes(truth.attitudes);
  return AsRecording(set, RunSweep(truth.sensor, set, truth.seed, 0, false), truth.name);
}

constexpr int kCases = 9;
// The cases' names (the benchmark's label: docs/diagnosis_results.md's speed table).
constexpr const char* kCaseNames[kCases] = {"orbit, saturation + crosstalk",
                                            "grid with a detector offset",
                                            "null grid",
                                            "channels B and D swapped",
                                            "inverted output",
                                            "thick mask",
                                            "thermal raster, dark temperature + saturation",
                                            "orbit without attitude (truthless)",
                                            "the real sun at 0.5 mV"};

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
  state.SetLabel(kCaseNames[state.range(0)]);
}
BENCHMARK(BM_Diagnose)
    ->DenseRange(0, kCases - 1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

// The signature benchmarks' recording: the null grid's, channel C dead at 0.9 V with channel A's
// noise on it; its noise-free model `c`.
struct DeadChannelGrid {
  Case k = MakeCase(2);
  SensorConfig c;
  std::vector<Channels> y;
  DeadChannelGrid() : c(k.nominal.sensor) {
    c.electronics.noise.enabled = false;
    c.electronics.adc.enabled = false;
    for (size_t j = 0; j < k.rec.sun.size(); ++j) {
      y.push_back(k.rec.signals[j]);
      y.back()[2] = 0.9 + (y.back()[0] - NoiselessSignals(c, k.rec.sun[j])[0]);
    }
  }
};

// The signature stage alone (sim/diagnosis/signature/signature.h) on the 78 x 78 grid (6084 samples) with a
// channel that no longer follows the light (C at 0.9 V), 2 threads: two rounds of the search (the
// target: at most 1 s added to a 6000-sample diagnosis).
void BM_SignatureSearch6000(benchmark::State& state) {
  const DeadChannelGrid g;
  diagnosis::SignatureData d;
  d.sigma = 0.002;
  d.threads = 2;
  for (size_t j = 0; j < g.y.size(); ++j) {
    const Eigen::Vector3d& s = g.k.rec.sun[j];
    d.model.push_back(NoiselessSignals(g.c, s));
    d.y.push_back(g.y[j]);
    d.tan.push_back({s.x() / s.z(), s.y() / s.z()});
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  size_t found = 0;
  for (auto _ : state) found = diagnosis::FindSignatures(d).size();
  state.counters["signatures"] = double(found);
}
BENCHMARK(BM_SignatureSearch6000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The same search without attitude (issue 35): the recording's directions solved under the nominal
// model from its signals (the fit's own solver), the signatures fitted with the directions moving
// with them -- projected, refined and re-solved (signature.h, "Truthless"). Its time beside the
// search with attitude above is what putting the signatures inside the truthless model costs.
void BM_SignatureSearchTruthless6000(benchmark::State& state) {
  const DeadChannelGrid g;
  const SensorConfig& c = g.c;
  diagnosis::Data d;
  d.truthless = true;
  d.sigma = 0.002;
  d.threads = 2;
  d.tan_bound = diagnosis::FineFieldTan(c);
  diagnosis::Nuisance start;
  for (const Channels& y : g.y) {
    d.y.push_back(y);
    d.at.push_back({});
    for (int i = 0; i < 4; ++i)
      d.use.push_back(y[i] > diagnosis::DarkLevel_V(c.irradiance.G_V)), d.M += d.use.back();
    start.push_back(diagnosis::StartDirection(y, c));
  }
  const diagnosis::Nuisance q = diagnosis::SolveNuisance(d, c, start);
  diagnosis::SignatureData sd;
  sd.y = d.y, sd.use = d.use, sd.sigma = d.sigma, sd.threads = d.threads;
  sd.dof = double(d.M) - 2.0 * double(d.y.size());
  sd.model = diagnosis::ExpectedValuesAt(d, c, q);
  for (const Eigen::Vector3d& x : q) sd.tan.push_back({x[0], x[1]});
  sd.direction_jacobian = diagnosis::DirectionJacobians(d, c, q);
  size_t found = 0;
  std::string words;
  for (auto _ : state) {
    diagnosis::SignatureData at;
    const std::vector<diagnosis::Signature> sigs =
        diagnosis::FindSignatures(sd, diagnosis::MakeResolve(d, c, sd), at);
    found = sigs.size();
    words = sigs.empty() ? "none" : sigs[0].text;
  }
  state.counters["signatures"] = double(found);
  std::fprintf(stderr, "truthless signature search: %s\n", words.c_str());
}
BENCHMARK(BM_SignatureSearchTruthless6000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(3);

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

// Telemetry scale (issue 22): a spin with a displaced detector and dark offsets (concealed),
// 1e3 to 6e5 samples, diagnosed on 2 threads; the time, its ratio to the 6000-sample run of the
// same process (run in ascending order: the 6000 one first where both are selected) and the
// process's peak resident memory after the run (monotone: ascending sizes make it this run's).
// Not in CI's filter (6e5 samples take ~1-1.5 min): build/bench/diagnosis_bench
// --benchmark_filter=TelemetryScale
double g_time_6000 = 0;

Case SpinCase(size_t samples, bool truthless) {
  // The spin scenario records ~0.875 samples per second of duration (the sun in view).
  const Scenario nominal =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_spin.toml",
                   {"attitudes.duration_s=" + std::to_string(static_cast<long>(samples / 0.875))});
  Case out{nominal, Record(ConcealEffects(nominal, {"detector_offset", "dark_offset"})), truthless};
  if (truthless)
    for (auto& s : out.rec.sun) s = Eigen::Vector3d(0, 0, 1);
  return out;
}

void RunScale(benchmark::State& state, bool truthless) {
  const size_t n = static_cast<size_t>(state.range(0));
  const Case c = SpinCase(n, truthless);
  DiagnosisOptions opt;
  opt.threads = 2;
  opt.truthless = truthless;
  Diagnosis d;
  for (auto _ : state) d = Diagnose(c.nominal, c.rec, opt);
  const double seconds = d.cost.empty() ? 0 : [&] {
    double t = 0;
    for (const StageCost& s : d.cost) t += s.seconds;
    return t;
  }();
  if (n == 6000 && !truthless) g_time_6000 = seconds;
  std::fprintf(stderr, "%s %zu samples: %s\n", truthless ? "truthless" : "truth", n,
               DiagnosisCostSummary(d, 6).c_str());
  state.counters["samples"] = static_cast<double>(c.rec.sun.size());
  state.counters["effects_found"] = static_cast<double>(d.effects.size());
  state.counters["peak_MB"] = PeakResidentMemory_MB();
  if (g_time_6000 > 0 && !truthless) state.counters["x_6000"] = seconds / g_time_6000;
}
void BM_TelemetryScale(benchmark::State& state) { RunScale(state, false); }
BENCHMARK(BM_TelemetryScale)
    ->Arg(1000)
    ->Arg(6000)
    ->Arg(60000)
    ->Arg(600000)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(1);
void BM_TelemetryScaleTruthless(benchmark::State& state) { RunScale(state, true); }
BENCHMARK(BM_TelemetryScaleTruthless)
    ->Arg(6000)
    ->Arg(60000)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(1);

// Faults outside the library on the 78 x 78 grid (6084 samples), each a gross, discrete misfit
// the library search must not spend its time on: 0 channel C dead at 0.3 V, 1 channel D
// compressed (1.2 tanh(D / 1.2 V)), 2 a 15 mV glint on every channel inside 3 deg of (4, -2) deg,
// 3 channels B and C swapped and B inverted on 2.5 V (a harness the wiring rows do not combine).
// The worst case of the set is printed after the table (target 10 s).
void BM_OutsideLibrary(benchmark::State& state) {
  Case c = MakeCase(2);
  const int fault = static_cast<int>(state.range(0));
  for (size_t k = 0; k < c.rec.sun.size(); ++k) {
    Channels& y = c.rec.signals[k];
    const Eigen::Vector3d& s = c.rec.sun[k];
    if (fault == 0) y[2] = 0.3;
    if (fault == 1) y[3] = 1.2 * std::tanh(y[3] / 1.2);
    if (fault == 2) {
      const double ax = std::atan(s.x() / s.z()) * 180 / M_PI,
                   ay = std::atan(s.y() / s.z()) * 180 / M_PI;
      if (std::hypot(ax - 4, ay + 2) < 3)
        for (double& v : y) v += 0.015;
    }
    if (fault == 3) {
      const double b = y[1];
      y[1] = 2.5 - y[2];
      y[2] = b;
    }
  }
  DiagnosisOptions opt;
  opt.threads = 2;
  Diagnosis d;
  for (auto _ : state) d = Diagnose(c.nominal, c.rec, opt);
  std::fprintf(stderr, "outside-library fault %d: %s\n", fault, DiagnosisCostSummary(d, 6).c_str());
  state.SetItemsProcessed(state.iterations());
  state.counters["effects_found"] = static_cast<double>(d.effects.size());
}
BENCHMARK(BM_OutsideLibrary)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  quadsun::KeepLargeFreedBlocks();  // as the CLI does (sim/run/resources.h)
  std::map<std::string, double> medians;
  const int rc =
      quadsun::bench::RunWithRatios(argc, argv, {"BM_ForwardModel6000"}, "diagnosis", &medians);
  std::string worst;
  for (const auto& [name, ns] : medians)
    if (name.rfind("BM_Diagnose/", 0) == 0 && (worst.empty() || ns > medians[worst])) worst = name;
  if (!worst.empty())
    std::printf("worst case of the set: %s, %.2f s (target 10 s)\n", worst.c_str(),
                1e-9 * medians[worst]);
  std::string outside;
  for (const auto& [name, ns] : medians)
    if (name.rfind("BM_OutsideLibrary/", 0) == 0 && (outside.empty() || ns > medians[outside]))
      outside = name;
  if (!outside.empty())
    std::printf("worst fault outside the library: %s, %.2f s (target 10 s)\n", outside.c_str(),
                1e-9 * medians[outside]);
  return rc;
}
