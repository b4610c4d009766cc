#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <numbers>

#include "geometry/disc_area.h"
#include "models/processing/lut.h"
#include "models/processing/polynomial.h"
#include "models/processing/processor.h"
#include "models/processing/ratios.h"
#include "models/processing/saturation_compensation.h"
#include "models/sensor_model.h"
#include "tests/test_utils/tolerances.h"

namespace quadsun {
namespace {

TEST(Ratios, CentredSpotIsZeroAndOneSidedSpotIsOne) {
  const Ratios c = ComputeRatios({0.4, 0.4, 0.4, 0.4});
  EXPECT_EQ(c.x0, 0.0);
  EXPECT_EQ(c.y0, 0.0);
  const Ratios bc = ComputeRatios({0, 0.7, 0.3, 0});  // B and C only: +x
  EXPECT_DOUBLE_EQ(bc.x0, 1.0);
  EXPECT_DOUBLE_EQ(bc.y0, 0.4);
  EXPECT_FALSE(ComputeRatios({0, 0, 0, 0}).valid);
  EXPECT_FALSE(ComputeRatios({NAN, 0, 0, 1}).valid);
}

TEST(GapCorrectedRatios, WithExactAreasEqualHalfPlaneDifferences) {
  // With k_G = 1 and the areas at the true position, B + C + G_BC is the signal of the spot right
  // of the gap (x > g/2), A + D + G_DA left of it (eq. 3), so x0_gc = (S(x > g/2) - S(x < -g/2)) /
  // S_det.
  const DetectorLayout L{1.45, 0.1};
  const double x = 0.17, y = -0.09, r = 0.5;
  const SpotPieces p = DiscPieces(x, y, r, L);
  const double G = 2.0;
  Channels s;
  for (int i = 0; i < 4; ++i) s[i] = G * p.Element(i) / DiscArea(r);
  const GapPieceAreas a = AreasAt(L, x, y, r);
  const Ratios g = GapCorrectedRatios(s, a, 1.0);
  const double hs = L.HalfSize();
  const double right = DiscRectArea(x, y, r, {0.05, hs, -hs, hs}),
               left = DiscRectArea(x, y, r, {-hs, -0.05, -hs, hs});
  const double on_detector = DiscRectArea(x, y, r, {-hs, hs, -hs, hs});
  EXPECT_NEAR(g.x0, (right - left) / on_detector, 1e-14);
  // k_G -> infinity recovers the plain ratios.
  const Ratios plain = ComputeRatios(s), weak = GapCorrectedRatios(s, a, 1e12);
  EXPECT_NEAR(weak.x0, plain.x0, 1e-12);
}

TEST(OddPolynomial, FitIsExactOnPolynomialData) {
  const OddPolynomial truth{{0.4, 0.06, -0.05, 0.09}};
  std::vector<double> r, pos;
  for (int i = -50; i <= 50; ++i) {
    r.push_back(i / 51.0);
    pos.push_back(truth.Eval(i / 51.0));
  }
  FitReport rep;
  const OddPolynomial fit = FitOddPolynomial(r, pos, 7, &rep);
  ASSERT_EQ(fit.coeffs.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(fit.coeffs[k], truth.coeffs[k], 1e-12);
  EXPECT_LT(rep.rms_mm, 1e-14);
  EXPECT_GT(rep.condition, 1.0);
  EXPECT_EQ(fit.Order(), 7);
}

TEST(OddPolynomial, RejectsOrdersTheDataCannotSupport) {
  std::vector<double> r{0.1, 0.2, 0.3}, pos{1, 2, 3};
  EXPECT_THROW(FitOddPolynomial(r, pos, 7), std::invalid_argument);  // 3 samples, 4 coefficients
  EXPECT_THROW(FitOddPolynomial(r, pos, 6), std::invalid_argument);  // even
  std::vector<double> same(40, 0.3), p2(40, 1.0);                    // all at one ratio: singular
  EXPECT_THROW(FitOddPolynomial(same, p2, 5), std::invalid_argument);
}

TEST(Poly2D, FitIsExactOnPolynomialData) {
  std::vector<double> x0, y0, x, y;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      const double a = i / 11.0, b = j / 11.0;
      x0.push_back(a);
      y0.push_back(b);
      x.push_back(0.4 * a + 0.05 * a * b * b - 0.02 * a * a * a);
      y.push_back(0.4 * b + 0.01 * a * a * b + 0.003);
    }
  const Poly2D p = FitPoly2D(x0, y0, x, y, 3);
  double ex, ey;
  p.Eval(0.3, -0.2, ex, ey);
  EXPECT_NEAR(ex, 0.4 * 0.3 + 0.05 * 0.3 * 0.04 - 0.02 * 0.027, 1e-13);
  EXPECT_NEAR(ey, 0.4 * -0.2 + 0.01 * 0.09 * -0.2 + 0.003, 1e-13);
}

TEST(Lut, InvertsItsOwnForwardMapAndIsExactOnBilinearData) {
  Lut lut;
  for (int i = 0; i < 11; ++i) lut.xs.push_back(-0.5 + 0.1 * i);
  for (int j = 0; j < 9; ++j) lut.ys.push_back(-0.4 + 0.1 * j);
  for (double y : lut.ys)
    for (double x : lut.xs) {
      lut.rx.push_back(2.0 * x + 0.1 * y);  // bilinear (affine) data
      lut.ry.push_back(-0.2 * x + 2.5 * y + 0.3 * x * y);
    }
  ASSERT_EQ(lut.Validate(), "");
  double x, y;
  int it = 0;
  ASSERT_TRUE(lut.Invert(2.0 * 0.123 + 0.1 * -0.231,
                         -0.2 * 0.123 + 2.5 * -0.231 + 0.3 * 0.123 * -0.231, x, y, &it));
  EXPECT_NEAR(x, 0.123, 1e-10);
  EXPECT_NEAR(y, -0.231, 1e-10);
  EXPECT_GT(it, 0);
  EXPECT_FALSE(lut.Invert(5.0, 0.0, x, y));  // outside the table
}

TEST(SaturationCompensation, RecoversUnsaturatedSignalsExactlyWhereAssumptionsHold) {
  SaturationParams sat{true, 1.2, 0.12};
  const Channels truth{0.18, 1.45, 0.05, 0.02};  // B saturates; 4 lit
  Channels V = truth;
  ApplySaturation(sat, V);
  SaturationCompensationParams p;
  p.enabled = true;
  p.U_max_V = truth[0] + truth[1] + truth[2] + truth[3];
  p.U_sat_V = 1.2;
  p.k = 0.12;
  p.lit_threshold_V = 0.01;
  const CompensationResult c = CompensateSaturation(p, V);
  ASSERT_TRUE(c.applied);
  EXPECT_EQ(c.saturated_channel, 1);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.signals[i], truth[i], 1e-15) << i;
}

TEST(SaturationCompensation, FlagsWhenAssumptionsFail) {
  SaturationCompensationParams p;
  p.enabled = true;
  p.U_sat_V = 1.0;
  p.lit_threshold_V = 0.01;
  const CompensationResult two = CompensateSaturation(p, {1.0, 1.0, 0.2, 0.1});  // two saturated
  EXPECT_TRUE(two.assumptions_fail);
  EXPECT_FALSE(two.applied);
  const CompensationResult few = CompensateSaturation(p, {1.0, 0.2, 0.0, 0.0});  // 2 lit
  EXPECT_TRUE(few.assumptions_fail);
  Calibration cal;
  cal.compensation = p;
  cal.poly = OddPolynomial{{0.4}};
  const Estimate e = Process(cal, {1.0, 1.0, 0.2, 0.1});
  EXPECT_FALSE(e.valid);  // never a silently wrong angle
  EXPECT_TRUE(e.flags & kEstCompensationFailed);
}

TEST(Processor, SunVectorFollowsTheSpotConvention) {
  Calibration cal;
  cal.poly = OddPolynomial{{0.5}};  // x = 0.5 x0
  cal.height_mm = 2.0;
  const Estimate e = Process(cal, {0.1, 0.5, 0.3, 0.1});  // x0 = 0.6 -> x = 0.3 mm, y0 = 0 -> y = 0
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.x_mm, 0.3, 1e-15);
  // c = -h s_xy / s_z  =>  s ~ (-x/h, -y/h, 1)
  EXPECT_NEAR(e.sun.x() / e.sun.z(), -0.15, 1e-15);
  EXPECT_NEAR(e.sun.norm(), 1.0, 1e-15);
  EXPECT_TRUE(Process(cal, {0.0, 0.5, 0.5, 0.0}).flags & kEstCoarse);  // 2 lit: no fine angle
  EXPECT_TRUE(Process(cal, {0.0, 0.0, 0.0, 0.0}).flags & kEstDark);
}

TEST(Processor, GapIterationConvergesAndReportsIterations) {
  // Noise-free model signals; a polynomial fitted on gap-corrected ratios at the true positions.
  SensorConfig cfg;
  cfg.irradiance.cosine.enabled = false;
  Calibration cal;
  cal.algorithm = Algorithm::kPolyGap;
  std::vector<double> r, pos;
  for (double x = -0.4; x <= 0.4; x += 0.02)
    for (double y = -0.4; y <= 0.4; y += 0.05) {
      const Eigen::Vector3d s = Eigen::Vector3d(-x / 3.16, -y / 3.16, 1).normalized();
      const Channels U = IdealSignals(cfg, s);
      const Ratios g = GapCorrectedRatios(U, AreasAt(cal.layout, x, y, 0.5), 1.0);
      r.push_back(g.x0);
      pos.push_back(x);
      r.push_back(g.y0);
      pos.push_back(y);
    }
  cal.poly = FitOddPolynomial(r, pos, 7);
  const Eigen::Vector3d s = Eigen::Vector3d(-0.21 / 3.16, 0.13 / 3.16, 1).normalized();
  const Estimate e = Process(cal, IdealSignals(cfg, s));
  ASSERT_TRUE(e.valid);
  EXPECT_GT(e.iterations, 1);
  EXPECT_LT(e.iterations, cal.gap_max_iterations);
  EXPECT_NEAR(e.x_mm, 0.21, 2e-3);
  EXPECT_NEAR(e.y_mm, -0.13, 2e-3);
}

TEST(AngleBetween, AccurateForTinyAngles) {
  const Eigen::Vector3d a = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d b(std::sin(1e-9), 0, std::cos(1e-9));
  EXPECT_NEAR(AngleBetween_deg(a, b), 1e-9 * 180 / std::numbers::pi, 1e-20);
}

// ProcessBlock (the maps' path) against Process sample by sample, bit for bit, on every SIMD width:
// generated calibrations (poly of 1-5 coefficients, poly2d of order 1-6, with the saturation
// level set or not; the sample-by-sample algorithms too) and signals across the lit threshold and
// the saturation level, dark, NaN and negative.
TEST(ProcessBlock, EqualsProcessBitForBitOnEveryWidth) {
  auto g = test::SeededRng(31);
  const DetectorLayout L{1.45, 0.1};
  size_t fine = 0, coarse = 0, dark = 0, saturated = 0, compared = 0;
  for (int trial = 0; trial < 120; ++trial) {
    Calibration cal;
    cal.layout = L;
    cal.height_mm = test::Uniform(g, 1.5, 7);
    cal.algorithm = std::array<Algorithm, 4>{Algorithm::kPoly, Algorithm::kPoly2D, Algorithm::kPoly,
                                             Algorithm::kPolyGap}[trial % 4];
    cal.poly.coeffs.clear();
    for (size_t c = 0, nc = 1 + g() % 5; c < nc; ++c)
      cal.poly.coeffs.push_back(test::Uniform(g, -1, 1) / (c + 1));
    cal.poly2d.order = 1 + g() % 6;
    const int terms = Poly2D::NumTerms(cal.poly2d.order);
    for (int t = 0; t < terms; ++t) {
      cal.poly2d.ax.push_back(test::Uniform(g, -1, 1));
      cal.poly2d.ay.push_back(test::Uniform(g, -1, 1));
    }
    cal.compensation.U_sat_V = g() % 3 == 0 ? 0.0 : test::Uniform(g, 0.8, 1.8);
    cal.compensation.enabled = trial % 7 == 6;
    cal.lit_threshold_V = test::Uniform(g, 0.005, 0.05);
    const size_t n = 1 + g() % kBlockPoints;
    double s[4][kBlockPoints];
    for (size_t k = 0; k < n; ++k)
      for (int i = 0; i < 4; ++i) {
        const uint64_t r = g() % 20;
        s[i][k] = r == 0   ? 0.0
                  : r == 1 ? NAN
                  : r == 2 ? -0.3
                  : r == 3 ? 0.002
                           : test::Uniform(g, 0, 2.2);
      }
    for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
      if (level > SupportedSimd()) continue;
      SetSimd(level);
      EstimateBlock b;
      ProcessBlock(cal, n, s, b);
      for (size_t k = 0; k < n; ++k) {
        const Estimate e = Process(cal, {s[0][k], s[1][k], s[2][k], s[3][k]});
        ASSERT_EQ(b.valid[k], e.valid) << SimdName(level) << " trial " << trial << " sample " << k;
        ASSERT_EQ(b.flags[k], e.flags) << SimdName(level) << " trial " << trial << " sample " << k;
        for (int c = 0; c < 3; ++c) {
          const double x = b.sun[k][c], y = e.sun[c];
          ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0)
              << SimdName(level) << " trial " << trial << " sample " << k << ": " << x << " vs "
              << y;
        }
        ++compared;
        fine += e.valid;
        coarse += (e.flags & kEstCoarse) != 0;
        dark += (e.flags & kEstDark) != 0;
        saturated += (e.flags & kEstSaturated) != 0;
      }
    }
  }
  SetSimd(SupportedSimd());
  // Not vacuous: every outcome occurs often.
  EXPECT_GT(fine, compared / 10);
  EXPECT_GT(coarse, compared / 20);
  EXPECT_GT(dark, compared / 50);
  EXPECT_GT(saturated, compared / 10);
}

}  // namespace
}  // namespace quadsun
