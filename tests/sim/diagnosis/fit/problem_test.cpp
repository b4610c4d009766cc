// The least-squares problem of the diagnosis (sim/diagnosis/fit/problem.h) against hand-computable
// cases: the ADC's clip expectation, the parameter scaling and bounds, the residuals of a model
// that is linear in G, the degrees of freedom, and the truthless start direction.
#include "sim/diagnosis/fit/problem.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/diagnosis/model/library.h"
#include "tests/sim/diagnosis/noiseless.h"

namespace quadsun::diagnosis {
namespace {

// A noise-free model with G given, its signals at a 7 x 7 grid of directions within +-4 deg.
SensorConfig Base(double G) { return testing_diagnosis::NoiselessBase(G); }

Data GridData(const SensorConfig& truth, double sigma) {
  return testing_diagnosis::GridData(truth, sigma, 3, 0.0233);
}

TEST(DiagnosisProblem, ClipMeanIsTheExpectedClippedValue) {
  // Far from both edges the clip does nothing.
  EXPECT_EQ(ClipMean(1.0, 0.002, 3.3), 1.0);
  // At 0 (the dark channel): E[max(n, 0)] = s / sqrt(2 pi); at full scale: fs - s / sqrt(2 pi).
  const double s = 0.002, half_normal = s / std::sqrt(2 * kPi);
  EXPECT_NEAR(ClipMean(0.0, s, 3.3), half_normal, 1e-15);
  EXPECT_NEAR(ClipMean(3.3, s, 3.3), 3.3 - half_normal, 1e-15);
  // Far below 0 it is 0, far above full scale it is full scale.
  EXPECT_NEAR(ClipMean(-1.0, s, 3.3), 0.0, 1e-300);
  EXPECT_NEAR(ClipMean(5.0, s, 3.3), 3.3, 1e-15);
}

TEST(DiagnosisProblem, NaturalValuesAreScaledAndClampedToTheBounds) {
  Problem p;
  p.v0 = {2.0, 0.0};
  p.scale = {0.02, 0.01};
  p.lo = {1e-6, -2};
  p.hi = {1e6, 2};
  Eigen::VectorXd x(2);
  x << 5, 150;
  const std::vector<double> v = p.Natural(x);
  EXPECT_DOUBLE_EQ(v[0], 2.1);
  EXPECT_DOUBLE_EQ(v[1], 1.5);
  x << 5, 1000;  // 10 mm asked, the bound is 2
  EXPECT_DOUBLE_EQ(p.Natural(x)[1], 2.0);
  x << 5, -1000;
  EXPECT_DOUBLE_EQ(p.Natural(x)[1], -2.0);
}

// The signals are linear in G: with the data made at G = 1.9, the residuals of the model at G are
// (1.9 - G) V_k(1) / sigma, entry by entry, and the model values are the data less them.
TEST(DiagnosisProblem, ResidualsAreTheWeightedDataMinusModel) {
  const double sigma = 0.002;
  const Data d = GridData(Base(1.9), sigma);
  const SensorConfig unit = Base(1.0);
  const Problem p = MakeProblem(d, Base(2.0), 2.0, {}, {}, unit);
  ASSERT_EQ(p.keys.front(), kSignalKey);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1), r;
  p.Residuals(x, r);
  ASSERT_EQ(r.size(), long(4 * d.y.size()));
  for (size_t k = 0; k < d.y.size(); ++k) {
    const Channels V1 = NoiselessSignals(unit, d.sun[k]);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(r[4 * k + i], (1.9 - 2.0) * V1[i] / sigma, 1e-9);
  }
  const std::vector<Channels> m = ModelValues(p, {1.9});
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(m[k][i], d.y[k][i], 1e-13);
  // An unused entry has a zero residual whatever the model.
  Data d2 = d;
  d2.use[5] = 0;
  d2.M -= 1;
  const Problem p2 = MakeProblem(d2, Base(2.0), 2.0, {}, {}, unit);
  p2.Residuals(x, r);
  EXPECT_EQ(r[5], 0.0);
}

TEST(DiagnosisProblem, ParametersOfTheActiveEffectsFollowGAndTheirValuesApply) {
  const Data d = GridData(Base(2.0), 0.002);
  const Candidate* offset = FindCandidate("detector_offset");
  ASSERT_NE(offset, nullptr);
  const Problem p = MakeProblem(d, Base(2.0), 2.0, {offset}, {}, Base(2.0));
  ASSERT_EQ(p.n(), 3);
  EXPECT_EQ(p.keys[1], offset->params[0].key);
  EXPECT_EQ(p.v0[1], 0.0);  // start_when_off
  const SensorConfig c = p.Build({1.8, 0.04, -0.01});
  EXPECT_EQ(c.irradiance.G_V, 1.8);
  EXPECT_TRUE(c.optics.detector_offset.enabled);
  EXPECT_EQ(c.optics.detector_offset.dx_mm, 0.04);
  EXPECT_EQ(c.optics.detector_offset.dy_mm, -0.01);
}

TEST(DiagnosisProblem, DegreesOfFreedomCountTheNuisance) {
  Data d = GridData(Base(2.0), 0.002);  // 49 samples, 196 entries
  Problem p = MakeProblem(d, Base(2.0), 2.0, {}, {}, Base(2.0));
  EXPECT_EQ(p.Dof(), 196.0 - 1);
  d.truthless = true;  // two per sample (u, v)
  EXPECT_EQ(p.Dof(), 196.0 - 1 - 2 * 49);
  d.intensity = true;  // and a scale
  EXPECT_EQ(p.Dof(), 196.0 - 1 - 3 * 49);
}

// Truthless, a Jacobian column's evaluation takes each sample's residuals on their first-order
// model in its direction about the solution at x and moves the direction by one Gauss-Newton step
// on it (Residuals' `step`): at x + h that is the solved residuals to first order in h, where
// directions held fixed at x's solution err at first order by what they would absorb (a detector
// offset moves the spot as a change of direction does). The fit's Jacobian takes its columns so:
// 1 + np forward evaluations per sample each, not a solve's several. What is left is first order
// only through the model's kinks (a spot's edge on a gap edge: sample 42, its C at 16 mV, where
// the one-sided difference of E is not the move's slope; measured 3.4e-6 of 0.08 held at h =
// 0.001) and second order elsewhere.
TEST(DiagnosisProblem, TruthlessStepMovesTheDirectionsToFirstOrderAsTheSolutionMoves) {
  SensorConfig truth = Base(2.0);
  truth.optics.detector_offset = {true, 0.03, -0.02};
  Data d = GridData(truth, 0.002);
  d.truthless = true;
  Problem p = MakeProblem(d, Base(2.0), 2.0, {FindCandidate("detector_offset")}, {}, Base(2.0));
  ASSERT_EQ(p.n(), 3);
  for (const Channels& y : d.y) p.nuisance.push_back(StartDirection(y, Base(2.0)));
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(p.n());
  Eigen::VectorXd r0, s0;
  Nuisance at0;
  p.Residuals(x0, p.nuisance, r0, &at0);
  p.Residuals(x0, at0, s0, nullptr, nullptr, true);
  EXPECT_LT((s0 - r0).norm(), 1e-6 * r0.norm());  // at the solution a step does not move
  // The same model in truth mode at x0's solved directions: the directions held fixed.
  Data fixed = d;
  fixed.truthless = false;
  for (size_t k = 0; k < d.y.size(); ++k) fixed.sun[k] = SunFromTan(at0[k][0], at0[k][1]);
  const Problem pf =
      MakeProblem(fixed, Base(2.0), 2.0, {FindCandidate("detector_offset")}, {}, Base(2.0));
  double err[2];
  for (int i = 0; i < 2; ++i) {
    Eigen::VectorXd x1 = x0, full, step, held;
    x1[1] = i == 0 ? 0.1 : 0.01;  // dx, in the problem's scaled units
    p.Residuals(x1, at0, full);
    p.Residuals(x1, at0, step, nullptr, nullptr, true);
    pf.Residuals(x1, held);
    // Held, the residuals err by what the directions would absorb (here 200 times what is left
    // of the move once they do); stepped, by 2e-4 of that (1e-4 at the smaller step).
    const double held_err = (held.head(full.size()) - full).norm();
    err[i] = (step - full).norm();
    EXPECT_GT(held_err, 10 * (full - r0).norm()) << "h " << x1[1];
    EXPECT_LT(err[i], 1e-3 * held_err) << "h " << x1[1];
  }
  EXPECT_GT(err[0], 10 * err[1]);  // at least first order: a tenth of the step, under a tenth
}

// The start direction inverts a round spot's ratio with the gap ignored: a spot moved along x
// only has y0 = 0, so tan alpha_y = 0 exactly, and the sign follows c = -h tan(alpha). Its size is
// off by what the gap does to the ratio. For a small move delta of a spot of radius r over gaps of
// width g, to first order: B + C - (A + D) = 2 delta (2 sqrt(r^2 - g^2 / 4) - g) (the chords at
// x = +-g/2, less the horizontal gap), the sum is pi r^2 - 2 S + g^2 (S the area of a strip of
// width g across the disc), while the round spot without gaps gives 4 r delta / (pi r^2): the
// start overestimates tan alpha_x by the ratio of the two, 1.179 for HORYU-IV (r 0.5, g 0.1 mm).
TEST(DiagnosisProblem, StartDirectionInvertsTheRoundSpotRatio) {
  const SensorConfig c = Base(2.0);
  const Eigen::Vector3d centred = StartDirection(NoiselessSignals(c, SunFromTan(0, 0)), c);
  EXPECT_NEAR(centred[0], 0.0, 1e-12);
  EXPECT_NEAR(centred[1], 0.0, 1e-12);
  EXPECT_EQ(centred[2], 1.0);
  const double r = 0.5 * c.optics.pinhole.diameter_mm, g = c.layout.gap_mm, x = g / 2;
  const double strip = 2 * (x * std::sqrt(r * r - x * x) + r * r * std::asin(x / r));
  const double with_gap =
      2 * (2 * std::sqrt(r * r - x * x) - g) / (kPi * r * r - 2 * strip + g * g);
  const double ratio = with_gap / (4 * r / (kPi * r * r));
  EXPECT_NEAR(ratio, 1.179, 1e-3);
  for (double u : {-0.005, -0.002, 0.003, 0.006}) {
    const Eigen::Vector3d q = StartDirection(NoiselessSignals(c, SunFromTan(u, 0)), c);
    EXPECT_NEAR(q[1], 0.0, 1e-12) << u;
    EXPECT_NEAR(q[0] / u, ratio, 0.01 * ratio) << u;
  }
}

}  // namespace
}  // namespace quadsun::diagnosis
