// The lens's closed form (geometry/lens_area.h) against the __float128 arc-polygon reference
// (geometry/reference.h: another algorithm, clipping by half-planes) on random lenses, and against
// CGAL's exact Boolean operations (geometry/cgal_oracle.h) on adversarial ones: vertices and centres
// on grid lines, arcs tangent to them, lenses over many cells or inside one, near-coincident and
// near-disjoint circles. The arc-polygon engine (the reference, and the forward model's lens path
// before this kernel) lost a closing segment on a lens whose vertex lies on a grid line —
// (-1.525, 0.2), (-1.475, 0.2), r 0.5 gave A = 0.22818 where CGAL and a brute-force integral give
// 0.25396 — found here, mended in geometry/arc_polygon.h, and checked below in double and in
// __float128.
#include "geometry/lens_area.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "geometry/cgal_oracle.h"
#include "geometry/reference.h"
#include "geometry/spot_shape.h"
#include "tests/test_utils/geometry_cases.h"

namespace quadsun {
namespace {

using test::kAreaRelTol;

// 1e-12 of the lens's own area, with an absolute floor of 1e-15 r^2 for lenses thinner than
// ~1e-10 r: the centres' distance D is a double (rounded by ~1e-16 r, which the reference, exact
// in the inputs, does not; the lens's area goes as (2r - D)^{3/2}), and CGAL sums the areas of its
// exact boundary in double (-2.6e-17 mm^2 for a lens of 4.7e-19).
void ExpectEqual(const LensSpot& s, const DetectorLayout& L, const SpotPieces& ref) {
  const SpotPieces p = LensPieces(s.c1x, s.c1y, s.c2x, s.c2y, s.r, L);
  const double total = ShapeArea(s), tol = kAreaRelTol * total + 1e-15 * s.r * s.r;
  for (int i = 0; i < kNumPieces; ++i) {
    ASSERT_GE(p.area_mm2[i], 0.0);
    ASSERT_LE(p.area_mm2[i], total);
    ASSERT_NEAR(p.area_mm2[i], ref.area_mm2[i], tol)
        << PieceName(Piece(i)) << " lens (" << s.c1x << ", " << s.c1y << ") (" << s.c2x << ", "
        << s.c2y << ") r " << s.r << " layout " << L.element_size_mm << "/" << L.gap_mm;
  }
  ASSERT_NEAR(p.Sum(), total, tol);
}

TEST(LensPieces, RandomLensesEqualTheHighPrecisionReference) {
  auto rng = test::SeededRng(41);
  for (int k = 0; k < 4000; ++k) {
    const DetectorLayout L{test::Uniform(rng, 0.3, 2), test::Uniform(rng, 0, 0.3)};
    const double r = test::Uniform(rng, 0.02, 1.5);
    const double x = test::Uniform(rng, -2.5, 2.5), y = test::Uniform(rng, -2.5, 2.5);
    const double D = 2 * r * test::Uniform(rng, 0, 1), a = test::Uniform(rng, -M_PI, M_PI);
    const LensSpot s{x, y, x + D * std::cos(a), y + D * std::sin(a), r};
    ExpectEqual(s, L, ReferencePieces(s, L));
    if (HasFailure()) return;
  }
}

TEST(LensPieces, AdversarialLensesEqualCgalsExactAreas) {
  const DetectorLayout L{1.45, 0.1};
  const std::array<double, 4> g = L.Lines();
  std::vector<LensSpot> cases;
  const double r = 0.5;
  // Centres on the grid lines and their crossings, both circles, every direction.
  for (double cx : {g[0], g[1], g[2], g[3], 0.0})
    for (double cy : {g[1], g[2], 0.0, 0.3})
      for (double D : {1e-12, 1e-6, 0.01, 0.3, 0.999, 1.0 - 1e-12})
        for (int q = 0; q < 8; ++q) {
          const double a = q * M_PI / 4;
          cases.push_back({cx, cy, cx + D * std::cos(a), cy + D * std::sin(a), r});
        }
  // A lens vertex on a grid line: vertices of circles (0, y0), (D, y0) are at x = D / 2.
  for (double x : g)
    for (double D : {0.05, 0.4, 0.9}) cases.push_back({x - D / 2, 0.2, x + D / 2, 0.2, r});
  // Arcs tangent to a line (centre r from it) and a lens inside one cell, or covering all nine.
  for (double x : g) cases.push_back({x + r, 0.7, x + r + 0.1, 0.75, r});
  cases.push_back({0.8, 0.8, 0.82, 0.79, 0.1});
  cases.push_back({0.0, 0.0, 0.05, -0.02, 3.0});
  cases.push_back({0.1, -0.1, 0.1 + 1e-9, -0.1, 3.0});
  for (const LensSpot& s : cases) {
    ExpectEqual(s, L, CgalPieces(s, L));
    if (HasFailure()) return;
  }
}

TEST(ArcPolygon, LensWithAVertexOnAGridLineAgreesWithCgal) {
  const DetectorLayout L{1.45, 0.1};
  const std::array<double, 4> g = L.Lines();
  for (double x : g)
    for (double D : {0.05, 0.4, 0.9})
      for (double y : {0.2, -0.3}) {
        const LensSpot s{x - D / 2, y, x + D / 2, y, 0.5};
        double ax = 0, ay = 0;
        const ArcPolygon<double> poly = ShapeToArcPolygon<double>(SpotShape(s), ax, ay);
        const auto engine = RegionPieces<double>(poly, ax, ay, L.Lines(), ShapeArea(s));
        const SpotPieces exact = CgalPieces(s, L), ref = ReferencePieces(s, L);
        for (int i = 0; i < kNumPieces; ++i) {
          EXPECT_NEAR(engine[i], exact.area_mm2[i], kAreaRelTol * ShapeArea(s))
              << "x " << x << " D " << D << " y " << y << " " << PieceName(Piece(i));
          EXPECT_NEAR(ref.area_mm2[i], exact.area_mm2[i], kAreaRelTol * ShapeArea(s))
              << "reference, x " << x << " D " << D << " y " << y << " " << PieceName(Piece(i));
        }
      }
}

TEST(LensPieces, CoincidentIsTheDiscAndDisjointIsNothing) {
  const DetectorLayout L{1.45, 0.1};
  const SpotPieces a = LensPieces(0.1, 0.2, 0.1, 0.2, 0.5, L);
  const SpotPieces d = ShapePieces(DiscSpot{0.1, 0.2, 0.5}, L);
  for (int i = 0; i < kNumPieces; ++i) EXPECT_EQ(a.area_mm2[i], d.area_mm2[i]);
  EXPECT_EQ(LensPieces(0, 0, 1.0, 0, 0.5, L).Sum(), 0.0);
  EXPECT_EQ(LensPieces(0, 0, 0.3, 0, 0.0, L).Sum(), 0.0);
}

}  // namespace
}  // namespace quadsun
