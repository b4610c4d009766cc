#include "geometry/spot_shape.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"
#include "geometry/reference.h"
#include "tests/test_utils/geometry_cases.h"

namespace quadsun {
namespace {

constexpr double kPi = std::numbers::pi;
using test::kAreaRelTol;

void ExpectValid(const SpotShape& s, const DetectorLayout& L, const SpotPieces& p) {
  const double total = ShapeArea(s);
  for (int i = 0; i < kNumPieces; ++i) {
    EXPECT_GE(p.area_mm2[i], 0.0);
    EXPECT_LE(p.area_mm2[i], total);
  }
  EXPECT_NEAR(p.Sum(), total, kAreaRelTol * total);
  const SpotPieces ref = ReferencePieces(s, L);
  for (int i = 0; i < kNumPieces; ++i)
    EXPECT_NEAR(p.area_mm2[i], ref.area_mm2[i], kAreaRelTol * total) << PieceName(Piece(i));
}

TEST(ArcPolygon, DiscEngineMatchesClosedForm) {
  // The general engine on a disc against the closed form: two independent algorithms.
  for (const auto& c : test::RandomDiscCases(11, 3000)) {
    double ax, ay;
    const auto poly = ShapeToArcPolygon<double>(DiscSpot{c.cx, c.cy, c.r}, ax, ay);
    const auto e = RegionPieces<double>(poly, ax, ay, c.layout.Lines(), kPi * c.r * c.r);
    const SpotPieces p = DiscPieces(c.cx, c.cy, c.r, c.layout);
    for (int i = 0; i < kNumPieces; ++i)
      ASSERT_NEAR(e[i], p.area_mm2[i], kAreaRelTol * kPi * c.r * c.r)
          << PieceName(Piece(i)) << " cx=" << c.cx << " cy=" << c.cy << " r=" << c.r;
  }
}

TEST(ArcPolygon, HalfPlaneClipOfDisc) {
  const auto d = ArcPolygon<double>::Disc(0, 0, 1.0);
  EXPECT_NEAR(d.Area(), kPi, 1e-15);
  EXPECT_NEAR(d.ClipHalfPlane(1, 0, 0).Area(), kPi / 2, 1e-15);
  EXPECT_NEAR(d.ClipHalfPlane(0, -1, 0.5).Area(), kPi - (std::acos(0.5) - 0.5 * std::sqrt(0.75)),
              1e-15);
  EXPECT_EQ(d.ClipHalfPlane(1, 0, -1.0).Area(), 0.0);
}

TEST(SquareSpot, AxisAlignedSquareAreasAreRectangleOverlaps) {
  const DetectorLayout L{1.45, 0.1};
  const SquareSpot s{0.2, 0.1, 0.4, 0.0};  // [-0.2, 0.6] x [-0.3, 0.5]
  const SpotPieces p = ShapePieces(s, L);
  EXPECT_NEAR(p[Piece::kB], (0.6 - 0.05) * (0.5 - 0.05), 1e-15);
  EXPECT_NEAR(p[Piece::kA], (0.2 - 0.05) * (0.5 - 0.05), 1e-15);
  EXPECT_NEAR(p[Piece::kC], (0.6 - 0.05) * (0.3 - 0.05), 1e-15);
  EXPECT_NEAR(p[Piece::kGapCentre], 0.01, 1e-15);
  ExpectValid(s, L, p);
}

TEST(SquareSpot, RotatedSquareProperties) {
  auto rng = test::SeededRng(5);
  for (int k = 0; k < 500; ++k) {
    const DetectorLayout L{test::Uniform(rng, 0.5, 2), test::Uniform(rng, 0, 0.2)};
    const SquareSpot s{test::Uniform(rng, -2, 2), test::Uniform(rng, -2, 2),
                       test::Uniform(rng, 0.01, 1), test::Uniform(rng, -3, 3)};
    ExpectValid(s, L, ShapePieces(s, L));
    if (HasFailure()) break;
  }
}

TEST(LensSpot, CoincidentCirclesIsDiscAndDisjointIsEmpty) {
  const DetectorLayout L{1.45, 0.1};
  const SpotPieces lens = ShapePieces(LensSpot{0.1, 0.2, 0.1, 0.2, 0.5}, L);
  const SpotPieces disc = DiscPieces(0.1, 0.2, 0.5, L);
  for (int i = 0; i < kNumPieces; ++i) EXPECT_NEAR(lens.area_mm2[i], disc.area_mm2[i], 1e-15);
  EXPECT_EQ(ShapeArea(LensSpot{0, 0, 1.0, 0, 0.5}), 0.0);
  EXPECT_EQ(ShapePieces(LensSpot{0, 0, 1.0, 0, 0.5}, L).Sum(), 0.0);
}

TEST(LensSpot, RandomLensesAgreeWithReference) {
  auto rng = test::SeededRng(6);
  for (int k = 0; k < 500; ++k) {
    const DetectorLayout L{test::Uniform(rng, 0.5, 2), test::Uniform(rng, 0, 0.2)};
    const double r = test::Uniform(rng, 0.05, 1.0);
    const double x = test::Uniform(rng, -2, 2), y = test::Uniform(rng, -2, 2);
    const LensSpot s{x, y, x + test::Uniform(rng, -r, r), y + test::Uniform(rng, -r, r), r};
    ExpectValid(s, L, ShapePieces(s, L));
    if (HasFailure()) break;
  }
}

}  // namespace
}  // namespace quadsun
