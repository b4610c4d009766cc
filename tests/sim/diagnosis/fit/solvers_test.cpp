// The solvers of the diagnosis (sim/diagnosis/fit/solvers.h) against cases with known answers: a model
// linear in G (one Gauss-Newton step is exact, the covariance is sigma^2 / sum V^2), the
// evaluation limit reported, and the per-sample direction solver on analytic residuals.
#include "sim/diagnosis/fit/solvers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "sim/diagnosis/model/library.h"
#include "tests/sim/diagnosis/noiseless.h"

namespace quadsun::diagnosis {
namespace {

SensorConfig Base(double G) { return testing_diagnosis::NoiselessBase(G); }

// Data made by `truth` at a 9 x 9 grid within +-4 deg, plus a fixed +-0.5 mV pattern.
Data MakeData(const SensorConfig& truth, double sigma, bool pattern) {
  Data d = testing_diagnosis::GridData(truth, sigma, 4, 0.0175);
  int n = 0;
  if (pattern)
    for (Channels& y : d.y)
      for (double& v : y) v += ((n++ % 3) - 1) * 0.0005;
  return d;
}

TEST(DiagnosisSolvers, FitRecoversGAndItsCovarianceIsSigmaSquaredOverSumVSquared) {
  const double sigma = 0.002;
  const Data d = MakeData(Base(1.9), sigma, false);
  const Problem p = MakeProblem(d, Base(2.0), 2.0, {}, {}, Base(2.0));
  const FitOutcome f = Fit(p);
  EXPECT_TRUE(f.summary.Converged()) << f.summary.Describe();
  EXPECT_NEAR(f.v[0], 1.9, 1e-9);
  EXPECT_LT(f.chi2, 1e-12);
  EXPECT_EQ(f.summary.final_cost, f.chi2);
  EXPECT_GT(f.summary.evaluations, 0);
  // chi^2/dof < 1: no inflation; sigma_G = sigma / sqrt(sum over entries of V(G = 1)^2).
  double sum = 0;
  for (const Eigen::Vector3d& s : d.sun)
    for (double v : NoiselessSignals(Base(1.0), s)) sum += v * v;
  EXPECT_NEAR(f.sigma[0], sigma / std::sqrt(sum), 1e-6 * sigma / std::sqrt(sum));
}

// Linear in G: the Gauss-Newton prediction from the start is the minimum the fit reaches.
TEST(DiagnosisSolvers, PredictedChi2OfALinearModelIsTheFittedChi2) {
  const Data d = MakeData(Base(1.9), 0.002, true);
  const Problem p = MakeProblem(d, Base(2.0), 2.0, {}, {}, Base(2.0));
  const double predicted = PredictedChi2(p, nullptr);
  const FitOutcome f = Fit(p);
  EXPECT_GT(f.chi2, 1.0);  // the pattern is left
  EXPECT_NEAR(predicted, f.chi2, 1e-6 * f.chi2);
}

// A detector offset of (0.08, -0.05) mm on the 9 x 9 grid, its problem from the nominal, and fit
// options that stop after 2 evaluations (not copied: p points at d).
struct OffsetProblem {
  static SensorConfig Truth() {
    SensorConfig t = Base(2.0);
    t.optics.detector_offset = {true, 0.08, -0.05};
    return t;
  }
  const Data d = MakeData(Truth(), 0.002, false);
  const Problem p =
      MakeProblem(d, Base(2.0), 2.0, {FindCandidate("detector_offset")}, {}, Base(2.0));
  const FitOptions tight{.max_evaluations = 2};
};

TEST(DiagnosisSolvers, AFitStoppedAtItsEvaluationLimitSaysSo) {
  const OffsetProblem o;
  const Problem& p = o.p;
  const FitOutcome stopped = Fit(p, o.tight);
  EXPECT_EQ(stopped.summary.termination, FitTermination::kEvaluationLimit);
  EXPECT_FALSE(stopped.summary.Converged());
  EXPECT_NE(stopped.summary.Describe().find("limit of"), std::string::npos)
      << stopped.summary.Describe();
  const FitOutcome full = Fit(p);
  EXPECT_TRUE(full.summary.Converged()) << full.summary.Describe();
  EXPECT_NEAR(full.v[1], 0.08, 1e-7);
  EXPECT_NEAR(full.v[2], -0.05, 1e-7);
  EXPECT_LT(full.chi2, stopped.chi2);
}

// Continued from where each stopped, fits of 2 evaluations reach further than one, the summary
// counting every fit; one that converges is not continued.
TEST(DiagnosisSolvers, AFitContinuedFromWhereItStoppedGoesOnAndCountsItsFits) {
  const OffsetProblem o;
  const Problem& p = o.p;
  const FitOutcome one = Fit(p, o.tight), three = FitContinued(p, 2, o.tight);
  EXPECT_EQ(three.summary.fits, 3);
  EXPECT_EQ(three.summary.evaluations, 3 * one.summary.evaluations);
  EXPECT_LT(three.chi2, one.chi2);
  EXPECT_NE(three.summary.Describe().find("in 3 fits"), std::string::npos)
      << three.summary.Describe();
  const FitOutcome full = FitContinued(p, 2);
  EXPECT_TRUE(full.summary.Converged()) << full.summary.Describe();
  EXPECT_EQ(full.summary.fits, 1);
}

// Residuals e = (u - a, v - b, 0.3 (u - a)^2, 0): the minimum is (a, b), cost 0.
struct Quadratic {
  std::vector<Eigen::Vector2d> target;
  void operator()(const Eigen::Vector3d* qs, const size_t* ks, size_t m,
                  Eigen::Vector4d* es) const {
    for (size_t j = 0; j < m; ++j) {
      const Eigen::Vector2d& t = target[ks[j]];
      const double du = qs[j][0] - t[0], dv = qs[j][1] - t[1];
      es[j] = Eigen::Vector4d(du, dv, 0.3 * du * du, 0);
    }
  }
};

// Truthless, a detector offset moves the spot as a change of direction does: along a pass in y the
// data tell dx apart only through cos theta's second order (its first order, (dx/h) tan alpha_x, is
// constant along the pass: G takes it), so the directions absorb nearly all of it. Its sigma must
// still be where the profiled chi^2 (dx held, G, dy and every direction fitted again) rises by 1
// (times the fit's chi^2/dof inflation). From J^T J it is not: each sample's first-order move is
// exact, but the residuals' curvature that J^T J leaves out adds up over the samples to the size of
// what the data hold. ProfileSigma takes it from the profile.
TEST(DiagnosisSolvers, TruthlessSigmaOfAParameterTheDirectionsAbsorbIsTheProfiledChi2s) {
  SensorConfig truth = Base(2.0);
  truth.optics.detector_offset = {true, 0.03, -0.02};
  const double sigma = 0.002;
  // A sun that crosses the field 4 deg off the boresight, as on a spinning satellite: 20 000
  // samples along tan alpha_x = 0.07, tan alpha_y within +-0.16.
  Data d;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, sigma);
  constexpr int kSamples = 20000;
  for (int k = 0; k < kSamples; ++k) {
    const Eigen::Vector3d sun = SunFromTan(0.07, -0.16 + 0.32 * k / (kSamples - 1));
    Channels y = NoiselessSignals(truth, sun);
    for (double& v : y) v += noise(rng);
    d.sun.push_back(sun), d.y.push_back(y), d.at.push_back({});
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
  }
  d.M = d.use.size();
  d.sigma = sigma;
  d.truthless = true;
  d.threads = 2;
  Problem p = MakeProblem(d, Base(2.0), 2.0, {FindCandidate("detector_offset")}, {}, Base(2.0));
  for (const Channels& y : d.y) p.nuisance.push_back(StartDirection(y, Base(2.0)));
  FitOutcome f = Fit(p);
  ASSERT_TRUE(f.summary.Converged()) << f.summary.Describe();
  const std::vector<double> absorbed = AbsorbedFractions(p, f);
  EXPECT_LT(absorbed[0], 0.5);                  // G: the directions do not take a scale
  EXPECT_GT(absorbed[1], kProfiledAbsorption);  // dx
  const double from_jtj = f.sigma[1];
  EXPECT_EQ(ProfileSigma(p, f, 1, 2), 4);  // the rise at J^T J's sigma far under 0.1: once more
  const double s = f.sigma[1];
  EXPECT_GT(s, 2 * from_jtj);
  EXPECT_LT(std::abs(f.v[1] - 0.03), 2 * s) << "dx " << f.v[1] << " +- " << s;
  // The rise at the profiled sigma, fitted again here.
  const double inflation = std::max(1.0, f.chi2 / p.Dof());
  double rise = 0;
  for (double side : {-1.0, 1.0}) {
    Problem held = p;
    held.v0 = f.v;
    held.v0[1] = held.lo[1] = held.hi[1] = f.v[1] + side * s;
    held.nuisance = f.nuisance;
    rise += 0.5 * (Fit(held).chi2 - f.chi2) / inflation;
  }
  EXPECT_GT(rise, 0.7) << "dx " << f.v[1] << " +- " << s << " (J^T J: " << from_jtj << ")";
  EXPECT_LT(rise, 1.4) << "dx " << f.v[1] << " +- " << s << " (J^T J: " << from_jtj << ")";
}

TEST(DiagnosisSolvers, SampleDirectionsConvergeEachAsIfAlone) {
  Quadratic res;
  const size_t n = 7;
  std::vector<Eigen::Vector3d> q(n), start(n);
  for (size_t k = 0; k < n; ++k) {
    res.target.push_back(Eigen::Vector2d(0.01 * k - 0.03, 0.05 - 0.02 * k));
    start[k] = q[k] = Eigen::Vector3d(0.2, -0.1, 1.0);
  }
  std::vector<Eigen::Vector4d> e(n);
  const DirectionSolveSummary sum = SolveSampleDirections(res, q.data(), n, 2, e.data());
  EXPECT_EQ(sum.converged, n);
  EXPECT_EQ(sum.stopped, 0u);
  for (size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(q[k][0], res.target[k][0], 1e-6);
    EXPECT_NEAR(q[k][1], res.target[k][1], 1e-6);
    EXPECT_EQ(q[k][2], 1.0);  // the third component is not solved with np = 2
    EXPECT_LT(e[k].norm(), 1e-6);
  }
  // Alone, a sample takes the same steps: the same bits.
  for (size_t k : {size_t(0), size_t(4)}) {
    Quadratic one;
    one.target = {res.target[k]};
    Eigen::Vector3d q1 = start[k];
    Eigen::Vector4d e1;
    SolveSampleDirections(one, &q1, 1, 2, &e1);
    EXPECT_EQ(q1, q[k]) << k;
  }
}

TEST(DiagnosisSolvers, SampleDirectionsStoppedAtTheIterationLimitAreCounted) {
  Quadratic res;
  res.target = {Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(0.0, 0.0)};
  std::vector<Eigen::Vector3d> q = {Eigen::Vector3d(-0.4, 0.4, 1), Eigen::Vector3d(0, 0, 1)};
  std::vector<Eigen::Vector4d> e(2);
  DirectionSolveOptions one_step;
  one_step.max_iterations = 1;
  const DirectionSolveSummary sum = SolveSampleDirections(res, q.data(), 2, 2, e.data(), one_step);
  // The first still gains after one step; the second starts at its minimum (no step gains).
  EXPECT_EQ(sum.stopped, 1u);
  EXPECT_EQ(sum.converged, 1u);
  EXPECT_EQ(sum.iterations, 1);
  EXPECT_GT(e[0].norm(), 1e-6);
}

// Residuals that see only v (the u a lit pair barely fixes): e = (v - b) / s, 0, 0, 0.
struct OnlyV {
  double b, s;
  void operator()(const Eigen::Vector3d* qs, const size_t*, size_t m, Eigen::Vector4d* es) const {
    for (size_t j = 0; j < m; ++j) es[j] = Eigen::Vector4d((qs[j][1] - b) / s, 0, 0, 0);
  }
};

// With a Gaussian prior the minimum of |e|^2 + |L (q - mean)|^2 is the precision-weighted mean:
// u, which the residuals do not see, at the prior's; v between the data's b and the prior's,
// (b / s^2 + m / p^2) / (1 / s^2 + 1 / p^2); the final cost the prior's share included.
TEST(DiagnosisSolvers, APriorFixesTheComponentTheResidualsDoNotSee) {
  const OnlyV res{0.05, 0.01};
  DirectionPrior prior;
  prior.mean = Eigen::Vector3d(0.2, 0.03, 1);
  const double pu = 0.004, pv = 0.02;
  prior.L.diagonal() << 1 / pu, 1 / pv, 1;
  Eigen::Vector3d q(0, 0, 1);
  Eigen::Vector4d e;
  const DirectionSolveSummary sum = SolveSampleDirections(res, &q, 1, 2, &e, {}, &prior);
  EXPECT_EQ(sum.converged, 1u);
  const double wv = 1 / (res.s * res.s), wp = 1 / (pv * pv);
  EXPECT_NEAR(q[0], 0.2, 1e-9);
  EXPECT_NEAR(q[1], (res.b * wv + 0.03 * wp) / (wv + wp), 1e-9);
  EXPECT_EQ(q[2], 1.0);
  // Without the prior u stays where it started (no residual moves it) and v goes to b.
  Eigen::Vector3d q0(0, 0, 1);
  SolveSampleDirections(res, &q0, 1, 2, &e);
  EXPECT_NEAR(q0[0], 0.0, 1e-12);
  EXPECT_NEAR(q0[1], res.b, 1e-9);
  // The prior's residuals over np components only: the scale's row is not counted with np = 2.
  EXPECT_EQ(prior.Residual(Eigen::Vector3d(0.2, 0.03, 5), 2), Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace quadsun::diagnosis
