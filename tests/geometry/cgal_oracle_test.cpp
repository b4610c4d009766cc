#include "geometry/cgal_oracle.h"

#include <gtest/gtest.h>

#include <numbers>

#include "geometry/disc_area.h"
#include "tests/test_utils/geometry_cases.h"

namespace quadsun {
namespace {

constexpr double kPi = std::numbers::pi;
using test::kAreaRelTol;

void ExpectAgree(const SpotShape& s, const DetectorLayout& L, const std::string& what) {
  const SpotPieces fast = ShapePieces(s, L);
  const SpotPieces exact = CgalPieces(s, L);
  const double tol = kAreaRelTol * ShapeArea(s);
  for (int i = 0; i < kNumPieces; ++i)
    EXPECT_NEAR(fast.area_mm2[i], exact.area_mm2[i], tol) << what << " " << PieceName(Piece(i));
}

TEST(CgalOracle, AdversarialDiscs) {
  for (const auto& c : test::AdversarialDiscCases()) {
    if (c.r < 1e-6)
      continue;  // CGAL's arrangement is exact, but the double area sum is not meaningful
    ExpectAgree(DiscSpot{c.cx, c.cy, c.r}, c.layout, c.regime);
  }
}

TEST(CgalOracle, SeededRandomDiscs) {
  for (const auto& c : test::RandomDiscCases(3, 150))
    ExpectAgree(DiscSpot{c.cx, c.cy, c.r}, c.layout, "random");
}

TEST(CgalOracle, LensesAndSquares) {
  auto rng = test::SeededRng(8);
  for (int k = 0; k < 40; ++k) {
    const DetectorLayout L{1.45, 0.1};
    const double r = test::Uniform(rng, 0.1, 0.8);
    const double x = test::Uniform(rng, -1.5, 1.5), y = test::Uniform(rng, -1.5, 1.5);
    ExpectAgree(LensSpot{x, y, x + test::Uniform(rng, -r, r), y + test::Uniform(rng, -r, r), r}, L,
                "lens");
    ExpectAgree(SquareSpot{x, y, r, test::Uniform(rng, -3, 3)}, L, "square");
  }
}

}  // namespace
}  // namespace quadsun
