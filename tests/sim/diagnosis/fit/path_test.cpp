// The direction paths of truthless mode (sim/diagnosis/fit/path.h): passes and the coarse samples they
// place, counted by hand; a rotation about a fixed axis is exactly the spin basis, so the spin path
// reproduces it anywhere in the pass, and ChoosePath finds its rate.
#include "sim/diagnosis/fit/path.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

namespace quadsun::diagnosis {
namespace {

// The sun direction at t of a sensor spinning at omega about a tilted axis.
Eigen::Vector3d Spin(double omega, double t) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 0.2, 1).normalized();
  const Eigen::Vector3d s0 = Eigen::Vector3d(0.03, -0.04, 1).normalized();
  return Eigen::AngleAxisd(omega * t, axis) * s0;
}

Eigen::Vector3d Q(const Eigen::Vector3d& s) { return {s.x() / s.z(), s.y() / s.z(), 1.0}; }

// 200 samples at t = k s; coarse all but samples first..last.
Data OnePass(double omega, Nuisance& q, int first = 20, int last = 179) {
  Data d;
  for (int k = 0; k < 200; ++k) {
    d.t.push_back(k);
    d.y.push_back({1, 1, 1, 1});
    d.coarse.push_back(k < first || k > last);
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
    q.push_back(Q(Spin(omega, k)));
  }
  return d;
}

// Fine samples 80-109 span 29 s; kPathReach spans (9.67 s) each way, so coarse samples 71-79 and
// 110-118 are placed (18), samples 0-70 and 119-199 are not (152, untested, their entries unused).
TEST(DiagnosisPath, PassesPlaceTheCoarseSamplesNearTheFineOnes) {
  ASSERT_EQ(kPathReach, 1.0 / 3);
  Nuisance q;
  Data d = OnePass(0.03, q, 80, 109);
  BuildPasses(d);
  ASSERT_EQ(d.passes.size(), 1u);
  EXPECT_EQ(d.passes[0].fine.size(), 30u);
  EXPECT_EQ(d.passes[0].coarse.size(), 18u);
  EXPECT_EQ(d.Placed(), 18u);
  EXPECT_EQ(d.untested.size(), 152u);
  EXPECT_EQ(d.use[4 * 70], 0);
  EXPECT_EQ(d.use[4 * 71], 1);
  EXPECT_EQ(d.use[4 * 118], 1);
  EXPECT_EQ(d.use[4 * 119], 0);
  EXPECT_DOUBLE_EQ(d.passes[0].t_mid, 94.5);
  EXPECT_DOUBLE_EQ(d.passes[0].t_half, 14.5);
  // A gap of more than three median steps splits the recording into passes.
  Nuisance q2;
  Data g = OnePass(0.03, q2);
  for (size_t k = 100; k < g.t.size(); ++k) g.t[k] += 50;
  BuildPasses(g);
  EXPECT_EQ(g.passes.size(), 2u);
}

TEST(DiagnosisPath, TheSpinPathReproducesARotationAndExtrapolates) {
  const double omega = 2 * kPi / 200;
  Nuisance q;
  Data d = OnePass(omega, q);
  BuildPasses(d);
  Data::PathModel spin;
  spin.omega = omega;
  std::vector<Eigen::Vector4d> coef;
  ASSERT_TRUE(PassPath(d, d.passes[0], q, spin, coef));
  for (double t : {5.0, 50.0, 123.4, 194.0}) {
    const Eigen::Vector3d p = PathAt(d.passes[0], spin, coef, t), truth = Q(Spin(omega, t));
    EXPECT_NEAR(p[0], truth[0], 1e-9) << t;
    EXPECT_NEAR(p[1], truth[1], 1e-9) << t;
    EXPECT_NEAR(p[2], 1.0, 1e-9) << t;
  }
  EXPECT_LT(PathHoldOutError(d, q, spin), 1e-18);
  // Too few fine samples for the terms: no path.
  Data::Pass few = d.passes[0];
  few.fine.resize(3);
  EXPECT_FALSE(PassPath(d, few, q, spin, coef));
}

TEST(DiagnosisPath, ChoosePathFindsTheSpinRate) {
  const double omega = 2 * kPi / 200;
  Nuisance q;
  Data d = OnePass(omega, q);
  BuildPasses(d);
  const Data::PathModel m = ChoosePath(d, q);
  EXPECT_NEAR(m.omega, omega, 1e-3 * omega);
}

// A spinning sensor seen in passes (a window of the field once a turn): `passes` passes of 41
// samples at 0.1 s, the middle 21 fine with directions noisy by `noise` (tan alpha, each
// component), the outer 10 at each end coarse. The axis wobbles by `wobble` rad from pass to pass
// (a nutation: the passes do not share one axis exactly). `truth` gets every sample's true q.
Data Passes(int passes, double noise, double wobble, Nuisance& q, Nuisance& truth) {
  const double omega = 2 * kPi / 40;  // a 40 s spin
  const Eigen::Vector3d axis = Eigen::Vector3d(0.05, 1, 0.25).normalized();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  Data d;
  for (int p = 0; p < passes; ++p) {
    const double t0 = 40.0 * p;  // the sun crosses the field at t0 + 2 s
    const Eigen::Vector3d a =
        (axis + wobble * std::sin(0.7 * p) * Eigen::Vector3d::UnitX()).normalized();
    const Eigen::Vector3d s_mid =
        Eigen::Vector3d(0, 0.02 * std::cos(0.3 * p), 1).normalized();  // the pass's middle
    for (int j = 0; j < 41; ++j) {
      const double t = t0 + 0.1 * j;
      const Eigen::Vector3d s = Eigen::AngleAxisd(omega * (t - t0 - 2), a) * s_mid;
      d.t.push_back(t);
      d.y.push_back({1, 1, 1, 1});
      const bool coarse = j < 10 || j > 30;  // a third of the fine span each way is placed
      d.coarse.push_back(coarse);
      for (int c = 0; c < 4; ++c) d.use.push_back(1);
      truth.push_back(Q(s));
      Eigen::Vector3d m = Q(s);
      if (!coarse) m[0] += noise * n01(rng), m[1] += noise * n01(rng);
      q.push_back(m);
    }
  }
  BuildPasses(d);
  return d;
}

// The shared spin finds the axis and rate from all passes' fine directions.
TEST(DiagnosisPath, SharedSpinFindsTheAxisAndRate) {
  Nuisance q, truth;
  const Data d = Passes(30, 3e-4, 0, q, truth);
  ASSERT_EQ(d.passes.size(), 30u);
  Data::PathModel m;
  ASSERT_TRUE(SharedSpin(d, q, m));
  EXPECT_TRUE(m.shared);
  EXPECT_NEAR(m.omega, 2 * kPi / 40, 1e-3 * 2 * kPi / 40);
  EXPECT_GT(std::abs(m.axis.dot(Eigen::Vector3d(0.05, 1, 0.25).normalized())), 1 - 1e-4);
  EXPECT_TRUE(ChoosePath(d, q).shared);
}

// The shift of a shared spin under moved fine directions: the spin fitted to 30 passes, then the
// directions of a spin whose axis is tilted by (2e-3, -1e-3) along the path's own tangent vectors
// and whose rate is 1 % faster: SharedSpinShift returns that move (one Gauss-Newton step of a fit
// that is nearly linear there), and zero for the directions the path was fitted to.
TEST(DiagnosisPath, SharedSpinShiftFollowsTheFineDirections) {
  Nuisance q, truth;
  Data d = Passes(30, 0, 0, q, truth);
  ASSERT_TRUE(SharedSpin(d, q, d.path));
  EXPECT_LT(SharedSpinShift(d, q).norm(), 1e-8);
  const Eigen::Vector3d move(2e-3, -1e-3, 0.01 * d.path.omega);
  const Data::PathModel m = d.path.Moved(move);
  Nuisance moved = q;
  for (const Data::Pass& pass : d.passes) {
    // The pass's middle direction kept: the spin about the new axis at the new rate through it.
    const Eigen::Vector3d mid =
        SunFromTan(q[pass.fine[pass.fine.size() / 2]][0], q[pass.fine[pass.fine.size() / 2]][1]);
    const double t_mid = d.t[pass.fine[pass.fine.size() / 2]];
    for (size_t k : pass.fine)
      moved[k] = Q(Eigen::AngleAxisd(m.omega * (d.t[k] - t_mid), m.axis) * mid);
  }
  const Eigen::Vector3d shift = SharedSpinShift(d, moved);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(shift[i], move[i], 0.02 * std::abs(move[i])) << i << ": " << shift.transpose();
}

// The coarse samples' priors are not too tight (a too tight prior would charge a model for the
// path's own error): the true direction's distance from the prior's mean, in the prior's sigma,
// has an RMS of at most 1.2 — with the passes sharing their axis, and with a wobble the shared path
// does not model (kappa and the drift take it up). These are the priors a fit uses: the shared
// axis' and rate's own error is not in them (a fit profiles it). Measured: 0.256 without the
// wobble (the floor at one fine direction's variance holds: the path is not trusted better than
// that), 0.931 with it; as first built, with the axis' covariance added and without the floor,
// 0.999 and 1.27. Nor uninformative: above 0.2.
TEST(DiagnosisPath, CoarsePriorsCoverTheTruePath) {
  for (double wobble : {0.0, 0.003}) {
    Nuisance q, truth;
    Data d = Passes(40, 3e-4, wobble, q, truth);
    d.path = ChoosePath(d, q);
    PathErrors(d, q);
    std::vector<size_t> placed;
    const std::vector<DirectionPrior> priors = PathPriors(d, d.path, q, placed);
    ASSERT_EQ(placed.size(), d.Placed());
    double z2 = 0;
    for (size_t j = 0; j < placed.size(); ++j) {
      const Eigen::Vector3d z = priors[j].Residual(truth[placed[j]], 2);
      z2 += z.squaredNorm() / 2;
    }
    const double rms = std::sqrt(z2 / placed.size());
    std::printf("wobble %g: prior z RMS %.3f over %zu coarse samples\n", wobble, rms,
                placed.size());
    EXPECT_GT(rms, 0.2) << "wobble " << wobble << " kappa " << d.path_kappa.transpose() << " drift "
                        << d.path_drift.transpose();
    EXPECT_LT(rms, 1.2) << "wobble " << wobble << " kappa " << d.path_kappa.transpose() << " drift "
                        << d.path_drift.transpose();
  }
}

}  // namespace
}  // namespace quadsun::diagnosis
