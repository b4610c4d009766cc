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
