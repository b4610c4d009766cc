// The truthless fit two ways on the same problem (issue 35): the joint Ceres problem with the
// directions eliminated by the Schur complement (SolveJointly, sim/diagnosis/fit/joint.h) against
// the variable projection the diagnosis runs today (Fit, sim/diagnosis/fit/solvers.h), the
// reference, measured in the same run. The problem: 6000 and 60 000 samples at random directions
// within +-5 deg (every element lit), 2 mV of noise, four channel gains off by up to 3 % and G by
// 2 %; the model G and the gains (4 parameters), the directions free; 2 threads, one fit per
// iteration, from the start directions of the ratios and the nominal parameters.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "bench/bench_report.h"
#include "sim/diagnosis/fit/joint.h"
#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/fit/solvers.h"
#include "sim/diagnosis/model/library.h"
#include "tests/sim/diagnosis/noiseless.h"

namespace {

using namespace quadsun;
using namespace quadsun::diagnosis;

// The fit's noise-free base model with G given, as the diagnosis tests build it.
SensorConfig Noiseless(double G) { return testing_diagnosis::NoiselessBase(G); }

Data MakeData(size_t n) {
  SensorConfig truth = Noiseless(1.96);
  truth.electronics.gain_mismatch.enabled = true;
  truth.electronics.gain_mismatch.gains = {1.03, 0.98, 1.01, 0.98};
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> angle(-5 * kPi / 180, 5 * kPi / 180);
  std::normal_distribution<double> noise(0.0, 0.002);
  Data d;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d s = SunFromTan(std::tan(angle(rng)), std::tan(angle(rng)));
    Channels y = NoiselessSignals(truth, s);
    for (double& v : y) v += noise(rng);
    d.sun.push_back(s), d.y.push_back(y), d.at.push_back({});
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
  }
  d.M = d.use.size();
  d.sigma = 0.002;
  d.truthless = true;
  d.threads = 2;
  return d;
}

struct Setup {
  Data d;
  Problem p;
};
Setup& Get(size_t n) {
  static std::map<size_t, Setup> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    it = cache.emplace(n, Setup{MakeData(n), {}}).first;
    Setup& s = it->second;
    s.p =
        MakeProblem(s.d, Noiseless(2.0), 2.0, {FindCandidate("gain_mismatch")}, {}, Noiseless(2.0));
    for (const Channels& y : s.d.y) s.p.nuisance.push_back(StartDirection(y, Noiseless(2.0)));
  }
  return it->second;
}

// Fit minimising by variable projection (each evaluation solves every direction), then its
// covariance from the profiled Jacobian.
void BM_VarPro(benchmark::State& state) {
  const Setup& s = Get(size_t(state.range(0)));
  double chi2 = 0;
  for (auto _ : state) chi2 = Fit(s.p).chi2;
  state.counters["chi2_per_dof"] = chi2 / s.p.Dof();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_VarPro)->Arg(6000)->Arg(60000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Joint(benchmark::State& state) {
  const Setup& s = Get(size_t(state.range(0)));
  double chi2 = 0;
  for (auto _ : state) chi2 = SolveJointly(s.p, Eigen::VectorXd::Zero(s.p.n()), s.p.nuisance).chi2;
  state.counters["chi2_per_dof"] = chi2 / s.p.Dof();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Joint)->Arg(6000)->Arg(60000)->Unit(benchmark::kMillisecond)->UseRealTime();

// Fit started by the joint solve (FitMinimizer::kJointFirst), finished by variable projection, then
// the same covariance as BM_VarPro's.
void BM_Fit(benchmark::State& state) {
  const Setup& s = Get(size_t(state.range(0)));
  double chi2 = 0;
  for (auto _ : state) chi2 = Fit(s.p, {.minimizer = FitMinimizer::kJointFirst}).chi2;
  state.counters["chi2_per_dof"] = chi2 / s.p.Dof();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Fit)->Arg(6000)->Arg(60000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(argc, argv, {"BM_VarPro/6000", "BM_VarPro/60000"}, "fit");
}
