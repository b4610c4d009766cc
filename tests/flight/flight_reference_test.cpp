// An example of what a flight team does with quadsun's test vectors: a plain reference
// implementation of the flight algorithm (ratios, eq. 1-2; odd polynomial, eq. 13-14; sun vector),
// written here without any quadsun code, checked against the generated C header.
// CMake regenerates the header with `quadsun testvectors scenarios/horyu4.toml` at build time.
#include <gtest/gtest.h>

#include <cmath>

#include "test_vectors.h"

namespace {

struct FlightOutput {
  int valid;
  double x0, y0, x_mm, y_mm, sun[3];
};

FlightOutput FlightAlgorithm(const double v[4]) {
  FlightOutput o{};
  const double sum = v[0] + v[1] + v[2] + v[3];
  int lit = 0;
  for (int i = 0; i < 4; ++i) lit += v[i] > qs_tv_lit_threshold_V;
  if (!(sum > 0)) return o;
  o.x0 = ((v[1] + v[2]) - (v[0] + v[3])) / sum;
  o.y0 = ((v[0] + v[1]) - (v[2] + v[3])) / sum;
  if (lit < 3) return o;
  auto poly = [](double r) {
    double acc = 0;
    const double r2 = r * r;
    for (int k = QS_TV_POLY_TERMS; k-- > 0;) acc = acc * r2 + qs_tv_poly[k];
    return acc * r;
  };
  o.x_mm = poly(o.x0);
  o.y_mm = poly(o.y0);
  const double sx = -o.x_mm / qs_tv_height_mm, sy = -o.y_mm / qs_tv_height_mm;
  const double n = std::sqrt(sx * sx + sy * sy + 1.0);
  o.sun[0] = sx / n;
  o.sun[1] = sy / n;
  o.sun[2] = 1.0 / n;
  o.valid = 1;
  return o;
}

TEST(FlightReference, MatchesEveryTestVector) {
  int checked = 0;
  for (int k = 0; k < QS_TV_COUNT; ++k) {
    const FlightOutput o = FlightAlgorithm(qs_tv_volts[k]);
    ASSERT_EQ(o.valid, qs_tv_valid[k]) << "case " << k;
    if (!o.valid) continue;
    EXPECT_NEAR(o.x0, qs_tv_ratios[k][0], qs_tv_tol_ratio) << k;
    EXPECT_NEAR(o.y0, qs_tv_ratios[k][1], qs_tv_tol_ratio) << k;
    EXPECT_NEAR(o.x_mm, qs_tv_position_mm[k][0], qs_tv_tol_position_mm) << k;
    EXPECT_NEAR(o.y_mm, qs_tv_position_mm[k][1], qs_tv_tol_position_mm) << k;
    // Angle between the unit vectors from |a x b| (acos of a dot product near 1 is
    // ill-conditioned).
    const double* t = qs_tv_sun[k];
    const double cx = o.sun[1] * t[2] - o.sun[2] * t[1], cy = o.sun[2] * t[0] - o.sun[0] * t[2],
                 cz = o.sun[0] * t[1] - o.sun[1] * t[0];
    EXPECT_LT(std::asin(std::sqrt(cx * cx + cy * cy + cz * cz)) * 180 / M_PI, qs_tv_tol_angle_deg)
        << k;
    ++checked;
  }
  EXPECT_GT(checked, 100);          // the grid and the random cases in the fine FOV
  EXPECT_LT(checked, QS_TV_COUNT);  // out-of-FOV and dark cases must be invalid
}

}  // namespace
