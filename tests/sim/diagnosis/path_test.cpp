// The direction paths of truthless mode (sim/diagnosis/path.h): passes and the coarse samples they
// place, counted by hand; a rotation about a fixed axis is exactly the spin basis, so the spin path
// reproduces it anywhere in the pass, and ChoosePath finds its rate.
#include "sim/diagnosis/path.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace quadsun::diagnosis {
namespace {

// The sun direction at t of a sensor spinning at omega about a tilted axis.
Eigen::Vector3d Spin(double omega, double t) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 0.2, 1).normalized();
  const Eigen::Vector3d s0 = Eigen::Vector3d(0.03, -0.04, 1).normalized();
  return Eigen::AngleAxisd(omega * t, axis) * s0;
}

Eigen::Vector3d Q(const Eigen::Vector3d& s) { return {s.x() / s.z(), s.y() / s.z(), 1.0}; }

// 200 samples at t = k s; coarse the first and last 20.
Data OnePass(double omega, Nuisance& q) {
  Data d;
  for (int k = 0; k < 200; ++k) {
    d.t.push_back(k);
    d.y.push_back({1, 1, 1, 1});
    d.coarse.push_back(k < 20 || k >= 180);
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
    q.push_back(Q(Spin(omega, k)));
  }
  return d;
}

// Fine samples 20-179 span 159 s; a tenth each way is 15.9 s, so coarse samples 5-19 and 180-194
// are placed (30), samples 0-4 and 195-199 are not (10, untested, their entries unused).
TEST(DiagnosisPath, PassesPlaceTheCoarseSamplesNearTheFineOnes) {
  Nuisance q;
  Data d = OnePass(0.03, q);
  BuildPasses(d);
  ASSERT_EQ(d.passes.size(), 1u);
  EXPECT_EQ(d.passes[0].fine.size(), 160u);
  EXPECT_EQ(d.passes[0].coarse.size(), 30u);
  EXPECT_EQ(d.untested.size(), 10u);
  EXPECT_EQ(d.use[4 * 3], 0);
  EXPECT_EQ(d.use[4 * 10], 1);
  EXPECT_DOUBLE_EQ(d.passes[0].t_mid, 99.5);
  EXPECT_DOUBLE_EQ(d.passes[0].t_half, 79.5);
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

}  // namespace
}  // namespace quadsun::diagnosis
