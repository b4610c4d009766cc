// The truthless fit as one Ceres problem (sim/diagnosis/fit/joint.h) against what is known of its
// minimum: on noise-free data it returns the truth, with every direction; on noisy data it reaches
// the minimum the variable-projection fit (Fit, sim/diagnosis/fit/solvers.h) reaches, both started
// from the same point, to well within the parameters' uncertainties; and it refuses the parts of
// the estimator it does not state.
#include "sim/diagnosis/fit/joint.h"

#include <gtest/gtest.h>

#include <random>

#include "sim/diagnosis/fit/solvers.h"
#include "sim/diagnosis/model/library.h"
#include "tests/sim/diagnosis/noiseless.h"

namespace quadsun::diagnosis {
namespace {

SensorConfig Base(double G) { return testing_diagnosis::NoiselessBase(G); }

// Gains off by a few percent and G off by 2 %: what a truthless fit can see (a free direction
// absorbs a displacement of the spot, not a channel's scale).
SensorConfig Truth() {
  SensorConfig t = Base(1.96);
  t.electronics.gain_mismatch.enabled = true;
  t.electronics.gain_mismatch.gains = {1.03, 0.98, 1.01, 0.98};
  return t;
}

Data TruthlessData(double sigma, unsigned seed) {
  Data d = testing_diagnosis::GridData(Truth(), sigma, 5, 0.0175);
  if (seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0.0, sigma);
    for (Channels& y : d.y)
      for (double& v : y) v += n(rng);
  }
  d.truthless = true;
  return d;
}

Problem GainsProblem(const Data& d) {
  Problem p = MakeProblem(d, Base(2.0), 2.0, {FindCandidate("gain_mismatch")}, {}, Base(2.0));
  for (const Channels& y : d.y) p.nuisance.push_back(StartDirection(y, Base(2.0)));
  return p;
}

TEST(JointProblem, NoiseFreeDataGiveTheTruthAndEveryDirection) {
  const Data d = TruthlessData(0.002, 0);
  const Problem p = GainsProblem(d);
  const JointResult j = SolveJointly(p, Eigen::VectorXd::Zero(p.n()), p.nuisance);
  EXPECT_TRUE(j.converged) << j.report;
  // G and the first three gains (the fourth is the dependent one, mean 1): G g_i is what the data
  // fix, so compare the products.
  ASSERT_EQ(j.v.size(), 4u);
  const double g3 = 4 - j.v[1] - j.v[2] - j.v[3];
  const std::array<double, 4> gains = {j.v[1], j.v[2], j.v[3], g3};
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(j.v[0] * gains[i], 1.96 * Truth().electronics.gain_mismatch.gains[i], 1e-7) << i;
  EXPECT_LT(j.chi2, 1e-8);
  for (size_t k = 0; k < d.y.size(); ++k) {
    EXPECT_NEAR(j.directions[k][0], d.sun[k].x() / d.sun[k].z(), 1e-8) << k;
    EXPECT_NEAR(j.directions[k][1], d.sun[k].y() / d.sun[k].z(), 1e-8) << k;
  }
}

TEST(JointProblem, ReachesTheMinimumOfTheVariableProjectionFit) {
  const Data d = TruthlessData(0.002, 7);
  const Problem p = GainsProblem(d);
  // Variable projection to full precision.
  const FitOutcome f = Fit(p, {.chi2_tolerance = 0});
  ASSERT_TRUE(f.summary.Converged()) << f.summary.Describe();
  const JointResult j = SolveJointly(p, Eigen::VectorXd::Zero(p.n()), p.nuisance);
  EXPECT_TRUE(j.converged) << j.report;
  // The same minimum: chi^2 equal to far below the noise's spread of chi^2 (sqrt(2 dof) ~ 20), and
  // each parameter within a hundredth of its uncertainty.
  EXPECT_NEAR(j.chi2, f.chi2, 1e-4 * f.chi2) << j.report;
  for (size_t i = 0; i < f.v.size(); ++i)
    EXPECT_NEAR(j.v[i], f.v[i], 0.01 * f.sigma[i]) << p.keys[i];
  // And the directions the fit solved.
  double worst = 0;
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int c = 0; c < 2; ++c)
      worst = std::max(worst, std::abs(j.directions[k][c] - f.nuisance[k][c]));
  EXPECT_LT(worst, 1e-6);
  // The truth is within 4 sigma.
  const auto& g = Truth().electronics.gain_mismatch.gains;
  EXPECT_NEAR(j.v[0], 1.96, 4 * f.sigma[0]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j.v[1 + i], g[i], 4 * f.sigma[1 + i]) << i;
}

// A fitted intensity: each sample's signals scaled by its own a_k (a third component of its
// block). G and the scales share one degree of freedom (G a_k is what the data fix), so G is not
// compared; the gains, the chi^2 and every sample's G a_k are.
TEST(JointProblem, WithAFittedIntensityReachesTheVariableProjectionMinimum) {
  Data d = TruthlessData(0.002, 0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> a(0.85, 1.15);
  std::normal_distribution<double> n(0.0, d.sigma);
  std::vector<double> scale;
  for (Channels& y : d.y) {
    scale.push_back(a(rng));
    for (double& v : y) v = scale.back() * v + n(rng);
  }
  d.intensity = true;
  Problem p = GainsProblem(d);
  for (Eigen::Vector3d& q : p.nuisance) q[2] = 1.0;
  const FitOutcome f = Fit(p, {.chi2_tolerance = 0});
  ASSERT_TRUE(f.summary.Converged()) << f.summary.Describe();
  const JointResult j = SolveJointly(p, Eigen::VectorXd::Zero(p.n()), p.nuisance);
  EXPECT_TRUE(j.converged) << j.report;
  EXPECT_NEAR(j.chi2, f.chi2, 1e-4 * f.chi2) << j.report;
  // The noise's chi^2: one residual per sample is left (4 entries, 3 nuisances).
  EXPECT_LT(j.chi2, 2.0 * d.y.size()) << j.report;
  for (int i = 1; i < p.n(); ++i) EXPECT_NEAR(j.v[i], f.v[i], 0.01 * f.sigma[i]) << p.keys[i];
  const auto& g = Truth().electronics.gain_mismatch.gains;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j.v[1 + i], g[i], 4 * f.sigma[1 + i]) << i;
  // Each sample's G a_k: the variable projection's to a hundredth of its uncertainty, and the truth
  // within 5 of it, the uncertainty G sigma_a from the sample's own block, sigma^2 (E_k^T E_k)^-1
  // (E_k its 4 x 3 Jacobian in volts: the directions and the scale are fitted together).
  const std::vector<DirectionJacobian> E = DirectionJacobians(d, p.Build(j.v), j.directions);
  double worst_solver = 0, worst_truth = 0;
  for (size_t k = 0; k < d.y.size(); ++k) {
    const Eigen::Matrix3d cov = d.sigma * d.sigma * (E[k].transpose() * E[k]).inverse();
    const double sd = j.v[0] * std::sqrt(cov(2, 2));
    const double joint = j.v[0] * j.directions[k][2];
    worst_solver = std::max(worst_solver, std::abs(joint - f.v[0] * f.nuisance[k][2]) / sd);
    worst_truth = std::max(worst_truth, std::abs(joint - 1.96 * scale[k]) / sd);
  }
  EXPECT_LT(worst_solver, 0.01);
  EXPECT_LT(worst_truth, 5.0);
}

// Fit started by the joint problem (FitMinimizer::kJointFirst) against Fit by variable
// projection: the same minimum and the same covariance (both from the profiled Jacobian at it),
// and a result that does not depend on the thread count.
TEST(JointProblem, FitWithTheJointMinimiserAgreesWithVariableProjection) {
  Data d = TruthlessData(0.002, 5);
  const Problem p = GainsProblem(d);
  const FitOutcome var = Fit(p);
  const FitOutcome joint = Fit(p, {.minimizer = FitMinimizer::kJointFirst});
  ASSERT_TRUE(var.summary.Converged()) << var.summary.Describe();
  ASSERT_TRUE(joint.summary.Converged()) << joint.summary.Describe();
  // Both stop within FitOptions::chi2_tolerance (1e-3) of the minimum.
  EXPECT_NEAR(joint.chi2, var.chi2, 3e-3);
  for (int i = 0; i < p.n(); ++i) {
    EXPECT_NEAR(joint.v[i], var.v[i], 0.1 * var.sigma[i]) << p.keys[i];
    EXPECT_NEAR(joint.sigma[i], var.sigma[i], 0.01 * var.sigma[i]) << p.keys[i];
  }
  d.threads = 2;
  const FitOutcome two = Fit(p, {.minimizer = FitMinimizer::kJointFirst});
  EXPECT_EQ(two.chi2, joint.chi2);
  EXPECT_EQ(two.v, joint.v);
  EXPECT_EQ(two.sigma, joint.sigma);
}

// Truth mode, the same problem without direction blocks, against Fit's MINPACK fit of it.
TEST(JointProblem, TruthModeReachesTheMinimumOfTheFit) {
  Data d = TruthlessData(0.002, 3);
  d.truthless = false;  // the grid's sun vectors known
  const Problem p = GainsProblem(d);
  const FitOutcome f = Fit(p, {.chi2_tolerance = 0});
  ASSERT_TRUE(f.summary.Converged()) << f.summary.Describe();
  const JointResult j = SolveJointly(p, Eigen::VectorXd::Zero(p.n()), {});
  EXPECT_TRUE(j.converged) << j.report;
  EXPECT_NEAR(j.chi2, f.chi2, 1e-6 * f.chi2) << j.report;
  for (int i = 0; i < p.n(); ++i) EXPECT_NEAR(j.v[i], f.v[i], 0.01 * f.sigma[i]) << p.keys[i];
  // 484 entries, 4 parameters: the noise's chi^2.
  EXPECT_NEAR(j.chi2 / p.Dof(), 1.0, 4 * std::sqrt(2.0 / p.Dof())) << j.report;
}

TEST(JointProblem, RefusesWhatItDoesNotStateYet) {
  Data d = TruthlessData(0.002, 0);
  Problem p = GainsProblem(d);
  EXPECT_THROW(SolveJointly(p, Eigen::VectorXd::Zero(p.n() + 1), p.nuisance),
               std::invalid_argument);
  // A coarse sample placed on its pass's path: its prior is a function of the pass's fine
  // directions, not stated here.
  d.coarse.assign(d.y.size(), 0);
  d.coarse[0] = 1;
  Data::Pass pass;
  pass.coarse = {0};
  for (size_t k = 1; k < d.y.size(); ++k) pass.fine.push_back(k);
  d.passes = {pass};
  EXPECT_THROW(SolveJointly(p, Eigen::VectorXd::Zero(p.n()), p.nuisance), std::invalid_argument);
}

}  // namespace
}  // namespace quadsun::diagnosis
