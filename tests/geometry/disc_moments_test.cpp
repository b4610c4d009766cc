// The clipped disc's moments (geometry/disc_moments.h) against an independent integration: the
// other order (outer over y, inner over x), y = cy + r sin(phi) so that the integrand is smooth,
// split where the inner bounds switch, Gauss-Legendre on each piece. And the
// area against the float128 reference of the quadrant engine.
#include "geometry/disc_moments.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "geometry/reference.h"
#include "geometry/spot_shape.h"
#include "models/quadrature.h"

namespace quadsun {
namespace {

// Gauss-Legendre nodes and weights on [-1, 1] (models/quadrature.h, the solar disc's rule).
struct Rule {
  std::vector<double> x, w;
  explicit Rule(int n) { GaussLegendre(n, x, w); }
};

DiscMoments Independent(double cx, double cy, double r, const Rect& R) {
  static const Rule gl(40);
  // Breakpoints in phi in [-pi/2, pi/2]: y = y0, y1; x bounds cx +- r cos(phi) = x0, x1.
  std::vector<double> cuts = {-std::numbers::pi / 2, std::numbers::pi / 2};
  for (double y : {R.y0, R.y1})
    if (std::abs(y - cy) < r) cuts.push_back(std::asin((y - cy) / r));
  for (double x : {R.x0, R.x1}) {
    const double c = std::abs(x - cx) / r;
    if (c < 1) {
      cuts.push_back(std::acos(c));
      cuts.push_back(-std::acos(c));
    }
  }
  std::sort(cuts.begin(), cuts.end());
  DiscMoments m;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double p = cuts[i], q = cuts[i + 1];
    for (size_t k = 0; k < gl.x.size(); ++k) {
      const double phi = 0.5 * (p + q) + 0.5 * (q - p) * gl.x[k];
      const double y = cy + r * std::sin(phi), dy = r * std::cos(phi) * 0.5 * (q - p) * gl.w[k];
      if (y < R.y0 || y > R.y1) continue;
      const double a = std::max(R.x0, cx - r * std::cos(phi));
      const double b = std::min(R.x1, cx + r * std::cos(phi));
      if (!(b > a)) continue;
      m.area += (b - a) * dy;
      m.mx += 0.5 * (b * b - a * a) * dy;
      m.my += y * (b - a) * dy;
      m.mxy += y * 0.5 * (b * b - a * a) * dy;
    }
  }
  return m;
}

void ExpectAgree(double cx, double cy, double r, const Rect& R) {
  const DiscMoments a = DiscRectMoments(cx, cy, r, R), b = Independent(cx, cy, r, R);
  // Scales: the disc's area, times a length (the larger of r and the centre's distance) per order.
  const double A = std::numbers::pi * r * r, L = std::max({r, std::abs(cx), std::abs(cy)});
  EXPECT_NEAR(a.area, b.area, 1e-12 * A) << cx << " " << cy << " " << r;
  EXPECT_NEAR(a.mx, b.mx, 1e-12 * A * L) << cx << " " << cy << " " << r;
  EXPECT_NEAR(a.my, b.my, 1e-12 * A * L) << cx << " " << cy << " " << r;
  EXPECT_NEAR(a.mxy, b.mxy, 1e-12 * A * L * L) << cx << " " << cy << " " << r;
}

TEST(DiscMoments, AgreeWithTheOtherOrderOfIntegration) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3, 3), rad(0.05, 2.5);
  const Rect square{-2, 2, -2, 2};  // an S5990-01-like 4 x 4 mm active area
  for (int i = 0; i < 2000; ++i) ExpectAgree(u(rng), u(rng), rad(rng), square);
  // Asymmetric rectangles, tangencies (the disc touching a side from inside and outside), the
  // rectangle inside the disc, the disc inside the rectangle, a corner exactly on the circle.
  ExpectAgree(0.3, -0.2, 0.5, {-1, 2, -0.5, 3});
  ExpectAgree(1.5, 0, 0.5, square);            // tangent inside
  ExpectAgree(2.5, 0, 0.5, square);            // tangent outside: nothing
  ExpectAgree(0, 0, 5, square);                // the whole square
  ExpectAgree(0, 0, 0.5, square);              // the whole disc
  ExpectAgree(1.7, 1.6, 0.5, square);          // across the corner
  ExpectAgree(2 - 0.3, 2 - 0.4, 0.5, square);  // corner on the circle (3-4-5)
}

TEST(DiscMoments, WholeDiscInsideHasItsCentreAndNoCovariance) {
  const DiscMoments m = DiscRectMoments(0.4, -0.7, 0.75, {-2, 2, -2, 2});
  EXPECT_NEAR(m.area, std::numbers::pi * 0.75 * 0.75, 1e-15);
  EXPECT_NEAR(m.CentroidX(), 0.4, 1e-15);
  EXPECT_NEAR(m.CentroidY(), -0.7, 1e-15);
  EXPECT_NEAR(m.CovXY(), 0, 1e-15);
  EXPECT_EQ(DiscRectMoments(5, 0, 0.75, {-2, 2, -2, 2}).area, 0);
}

TEST(DiscMoments, AreaEqualsTheFloat128Reference) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2.5, 2.5), rad(0.05, 1.5);
  for (int i = 0; i < 300; ++i) {
    const double cx = u(rng), cy = u(rng), r = rad(rng);
    const Rect R{-1.3, 1.7, -1.1, 0.9};
    EXPECT_NEAR(DiscRectMoments(cx, cy, r, R).area, ReferenceRectArea(DiscSpot{cx, cy, r}, R),
                1e-13 * std::numbers::pi * r * r);
  }
}

}  // namespace
}  // namespace quadsun
