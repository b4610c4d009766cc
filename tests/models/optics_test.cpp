#include "models/optics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"
#include "models/quadrature.h"

namespace quadsun {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

Eigen::Vector3d Sun(double ax_deg, double ay_deg) {
  return Eigen::Vector3d(std::tan(ax_deg * kDeg), std::tan(ay_deg * kDeg), 1).normalized();
}

TEST(Optics, SpotCentreConvention) {
  // docs/conventions.md: c = (-h sx/sz, -h sy/sz).
  OpticsParams p;
  p.pinhole.height_mm = 3.16;
  const Eigen::Vector3d s = Sun(4, -3);
  const Eigen::Vector2d c = SpotCentre_D(p, s);
  EXPECT_NEAR(c.x(), -3.16 * s.x() / s.z(), 1e-15);
  EXPECT_NEAR(c.y(), -3.16 * s.y() / s.z(), 1e-15);
  // Sun towards +x puts the spot at -x, i.e. on A and D: x0 < 0.
  const SpotPieces pc = EvaluateOptics(p, DetectorLayout{}, Sun(3, 0)).pieces;
  EXPECT_GT(pc[Piece::kA] + pc[Piece::kD], pc[Piece::kB] + pc[Piece::kC]);
}

TEST(Optics, DetectorOffsetShiftsSpotByMinusOffset) {
  OpticsParams p;
  p.detector_offset = {true, 0.03, -0.02};
  OpticsParams q;
  const Eigen::Vector3d s = Sun(2, 1);
  const Eigen::Vector2d d = SpotCentre_D(p, s) - SpotCentre_D(q, s);
  EXPECT_NEAR(d.x(), -0.03, 1e-15);
  EXPECT_NEAR(d.y(), 0.02, 1e-15);
}

TEST(Optics, DetectorRotationRotatesSpotByMinusPsi) {
  OpticsParams p, q;
  p.detector_rotation = {true, 30.0};
  const Eigen::Vector3d s = Sun(5, 0);
  const Eigen::Vector2d c0 = SpotCentre_D(q, s), c1 = SpotCentre_D(p, s);
  EXPECT_NEAR(c1.norm(), c0.norm(), 1e-15);
  const double turn = std::atan2(c1.y(), c1.x()) - std::atan2(c0.y(), c0.x());
  EXPECT_NEAR(std::remainder(turn, 2 * std::numbers::pi), -30 * kDeg, 1e-12);
}

TEST(Optics, RefractionMatchesVectorSnellRayTrace) {
  // Independent: trace the central ray with the vector form of Snell's law through a slab.
  OpticsParams p;
  p.refraction = {true, 0.5, 1.52};
  const double h = p.pinhole.height_mm, w = 0.5, n = 1.52;
  for (double ax : {1.0, 5.0, 12.0}) {
    const Eigen::Vector3d s = Sun(ax, 0.4 * ax);
    const Eigen::Vector3d d = -s;  // travel direction
    // To the window top at z = w.
    const Eigen::Vector3d p1 = Eigen::Vector3d(0, 0, h) + d * ((h - w) / -d.z());
    const Eigen::Vector3d nrm(0, 0, 1);
    const double c1 = -nrm.dot(d), eta = 1 / n;
    const Eigen::Vector3d d2 =
        eta * d + (eta * c1 - std::sqrt(1 - eta * eta * (1 - c1 * c1))) * nrm;
    const Eigen::Vector3d p2 = p1 + d2 * (w / -d2.z());
    const Eigen::Vector2d c = SpotCentre_D(p, s);
    EXPECT_NEAR(c.x(), p2.x(), 1e-13);
    EXPECT_NEAR(c.y(), p2.y(), 1e-13);
  }
  // Normal incidence: no displacement; refraction shrinks the displacement otherwise.
  EXPECT_NEAR(SpotCentre_D(p, Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  OpticsParams q;
  EXPECT_LT(SpotCentre_D(p, Sun(8, 0)).norm(), SpotCentre_D(q, Sun(8, 0)).norm());
}

TEST(Optics, MaskThicknessGivesLensOfTwoProjectedCircles) {
  OpticsParams p;
  p.mask_thickness = {true, 0.1};
  const double h = p.pinhole.height_mm, r = 0.5, t = 0.1;
  const Eigen::Vector3d s = Sun(10, 0);
  const SpotShape shape = ProjectSpot(p, s);
  const auto* l = std::get_if<LensSpot>(&shape);
  ASSERT_NE(l, nullptr);
  EXPECT_NEAR(l->c1x, -h * s.x() / s.z(), 1e-15);
  EXPECT_NEAR(l->c2x, -(h + t) * s.x() / s.z(), 1e-15);
  // Lens area: 2 r^2 acos(D/2r) - (D/2) sqrt(4 r^2 - D^2).
  const double D = t * s.x() / s.z();
  EXPECT_NEAR(ShapeArea(shape),
              2 * r * r * std::acos(D / (2 * r)) - D / 2 * std::sqrt(4 * r * r - D * D), 1e-15);
  const OpticsResult o = EvaluateOptics(p, DetectorLayout{}, s);
  EXPECT_NEAR(o.pieces.Sum(), ShapeArea(shape), 1e-15);
  // Normal incidence: the full disc.
  EXPECT_NEAR(ShapeArea(ProjectSpot(p, Eigen::Vector3d::UnitZ())), DiscArea(r), 1e-15);
}

TEST(Optics, SquarePinholeGivesSquareSpotOfSideD) {
  OpticsParams p;
  p.pinhole.shape = PinholeShape::kSquare;
  const OpticsResult o = EvaluateOptics(p, DetectorLayout{}, Sun(1, 2));
  EXPECT_NEAR(o.pieces.Sum(), 1.0, 1e-15);
  EXPECT_NEAR(o.hole_area_mm2, 1.0, 1e-15);
}

TEST(SolarDisc, RuleWeightsSumToOneAndUniformDiscHasAnalyticMoments) {
  const SolarDiscRule& r = GetSolarDiscRule(6, 12, 0.0);
  double sum = 0, rho2 = 0;
  for (const auto& n : r.nodes) {
    sum += n.weight;
    rho2 += n.weight * n.rho * n.rho;
  }
  EXPECT_NEAR(sum, 1.0, 1e-14);
  EXPECT_NEAR(rho2, 0.5, 1e-12);  // uniform disc: <rho^2> = 1/2
  // Limb darkening u: <rho^2> = (1/2 - u/2 + u/5... ) computed: int (1-u+u mu) rho^3 / int (1-u+u
  // mu) rho
  const double u = 0.6;
  const SolarDiscRule& ru = GetSolarDiscRule(16, 4, u);
  double s2 = 0;
  for (const auto& n : ru.nodes) s2 += n.weight * n.rho * n.rho;
  // int_0^1 rho dr (1-u) = (1-u)/2; int mu rho = 1/3; int rho^3 (1-u) = (1-u)/4; int mu rho^3 =
  // 2/15
  const double expect = ((1 - u) / 4 + u * 2.0 / 15) / ((1 - u) / 2 + u / 3);
  EXPECT_NEAR(s2, expect, 1e-12);
}

TEST(SolarDisc, TinyDiscEqualsPointSource) {
  OpticsParams p, q;
  p.solar_disc.enabled = true;
  p.solar_disc.angular_radius_deg = 1e-7;
  const Eigen::Vector3d s = Sun(3, -2);
  const SpotPieces a = EvaluateOptics(p, DetectorLayout{}, s).pieces;
  const SpotPieces b = EvaluateOptics(q, DetectorLayout{}, s).pieces;
  for (int i = 0; i < kNumPieces; ++i) EXPECT_NEAR(a.area_mm2[i], b.area_mm2[i], 1e-9);
}

// Accuracy of the default rule (4 x 8) against a 32 x 64 rule over the fine FOV: the stated figure
// in docs/physics.md. Measured: max 6.3e-6 of the hole area (printed by the test).
TEST(SolarDisc, DefaultRuleAccuracyStated) {
  OpticsParams p;
  p.solar_disc.enabled = true;
  OpticsParams ref = p;
  ref.solar_disc.radial_points = 32;
  ref.solar_disc.azimuth_points = 64;
  double worst = 0;
  for (double ax = -10; ax <= 10; ax += 0.37)
    for (double ay = -10; ay <= 10; ay += 0.41) {
      const SpotPieces a = EvaluateOptics(p, DetectorLayout{}, Sun(ax, ay)).pieces;
      const SpotPieces b = EvaluateOptics(ref, DetectorLayout{}, Sun(ax, ay)).pieces;
      for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(a.Element(i) - b.Element(i)));
    }
  const double rel = worst / p.HoleArea_mm2();
  RecordProperty("max_rel_error", std::to_string(rel));
  std::printf("solar disc default rule (4x8) vs 32x64: max element error %.3g of the hole area\n",
              rel);
  EXPECT_LT(rel, 1e-5);  // the documented accuracy bound
}

TEST(SolarDisc, FiniteSunBlursTheEdgeButKeepsTotal) {
  OpticsParams p;
  p.solar_disc.enabled = true;
  const SpotPieces a = EvaluateOptics(p, DetectorLayout{}, Sun(0.5, 0.2)).pieces;
  EXPECT_NEAR(a.Sum(), p.HoleArea_mm2(), 1e-12);
}

TEST(OpticsValidate, NamesTheBrokenConstraint) {
  OpticsParams p;
  p.pinhole.diameter_mm = -1;
  EXPECT_NE(p.Validate(DetectorLayout{}).find("sensor.pinhole_diameter_mm"), std::string::npos);
  p.pinhole.diameter_mm = 4;
  EXPECT_NE(p.Validate(DetectorLayout{}).find("must not exceed the detector width"),
            std::string::npos);
  p = OpticsParams{};
  p.pinhole.height_mm = 0;
  EXPECT_NE(p.Validate(DetectorLayout{}).find("sensor.height_mm"), std::string::npos);
  p = OpticsParams{};
  p.refraction = {true, 0.3, 0.9};
  EXPECT_NE(p.Validate(DetectorLayout{}).find("effects.refraction.index"), std::string::npos);
  p = OpticsParams{};
  p.pinhole.shape = PinholeShape::kSquare;
  p.mask_thickness.enabled = true;
  EXPECT_NE(p.Validate(DetectorLayout{}).find("mask_thickness requires"), std::string::npos);
  EXPECT_EQ(OpticsParams{}.Validate(DetectorLayout{}), "");
}

}  // namespace
}  // namespace quadsun
