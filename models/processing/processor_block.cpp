// ProcessBlock (models/processing/processor.h): the flight algorithm over a block of samples, one
// body per SIMD width (geometry/simd.h). Built with -ffp-contract=off (models/processing/
// CMakeLists.txt): every lane computes exactly what EstimateFromSignals computes.
#include <Eigen/Geometry>
#include <cfloat>
#include <cmath>

#include "models/processing/processor.h"

namespace quadsun {
namespace {

constexpr size_t B = kBlockPoints;

// What the vectorised body needs of the calibration.
struct Flight {
  bool poly2d;
  const double* coeffs;  // OddPolynomial: coeffs[j] multiplies x^(2j+1)
  size_t n_coeffs;
  int order2d;
  const double *ax, *ay;  // Poly2D terms
  double U_sat, lit_threshold;
};

// Steps 2-4 of Process without compensation: flags, and the spot position where a fine angle
// exists (ok[k]).
QUADSUN_ALWAYS_INLINE void Body(const Flight& f, size_t n, const double (&s)[4][B], double* x,
                                double* y, uint32_t* flags, uint8_t* ok) {
  double x0[B], y0[B];
  for (size_t k = 0; k < n; ++k) {
    uint32_t fl = 0;
    for (int i = 0; i < 4; ++i) fl |= (s[i][k] >= f.U_sat && f.U_sat > 0) ? kEstSaturated : 0u;
    const int lit = (s[0][k] > f.lit_threshold) + (s[1][k] > f.lit_threshold) +
                    (s[2][k] > f.lit_threshold) + (s[3][k] > f.lit_threshold);
    // ComputeRatios
    const double sum = s[0][k] + s[1][k] + s[2][k] + s[3][k];
    const bool valid = std::abs(sum) <= DBL_MAX && sum > 0;
    x0[k] = ((s[1][k] + s[2][k]) - (s[0][k] + s[3][k])) / sum;
    y0[k] = ((s[0][k] + s[1][k]) - (s[2][k] + s[3][k])) / sum;
    fl |= !valid ? kEstDark : (lit < 3 ? kEstCoarse : 0u);
    flags[k] = fl;
    ok[k] = valid && lit >= 3;
  }
  if (!f.poly2d) {  // OddPolynomial::Eval on both axes
    double ax[B], ay[B], x2[B], y2[B];
    for (size_t k = 0; k < n; ++k) {
      x2[k] = x0[k] * x0[k];
      y2[k] = y0[k] * y0[k];
      ax[k] = ay[k] = 0;
    }
    for (size_t j = f.n_coeffs; j-- > 0;) {
      const double c = f.coeffs[j];
      for (size_t k = 0; k < n; ++k) {
        ax[k] = ax[k] * x2[k] + c;
        ay[k] = ay[k] * y2[k] + c;
      }
    }
    for (size_t k = 0; k < n; ++k) {
      x[k] = ax[k] * x0[k];
      y[k] = ay[k] * y0[k];
    }
    return;
  }
  // Poly2D::Eval: x = sum a_ij x0^i y0^j, terms in order (i outer), powers by repeated products
  double xi[B], yj[B];
  for (size_t k = 0; k < n; ++k) x[k] = y[k] = 0, xi[k] = 1;
  int t = 0;
  for (int i = 0; i <= f.order2d; ++i) {
    for (size_t k = 0; k < n; ++k) yj[k] = 1;
    for (int j = 0; i + j <= f.order2d; ++j, ++t) {
      const double a = f.ax[t], b = f.ay[t];
      for (size_t k = 0; k < n; ++k) {
        x[k] += a * xi[k] * yj[k];
        y[k] += b * xi[k] * yj[k];
        yj[k] *= y0[k];
      }
    }
    for (size_t k = 0; k < n; ++k) xi[k] *= x0[k];
  }
}

using BodyFn = void (*)(const Flight&, size_t, const double (&)[4][B], double*, double*, uint32_t*,
                        uint8_t*);
QUADSUN_TARGET_AVX512 void BodyAvx512(const Flight& f, size_t n, const double (&s)[4][B], double* x,
                                      double* y, uint32_t* flags, uint8_t* ok) {
  Body(f, n, s, x, y, flags, ok);
}
QUADSUN_TARGET_AVX2 void BodyAvx2(const Flight& f, size_t n, const double (&s)[4][B], double* x,
                                  double* y, uint32_t* flags, uint8_t* ok) {
  Body(f, n, s, x, y, flags, ok);
}
void BodyBaseline(const Flight& f, size_t n, const double (&s)[4][B], double* x, double* y,
                  uint32_t* flags, uint8_t* ok) {
  Body(f, n, s, x, y, flags, ok);
}

}  // namespace

void ProcessBlock(const Calibration& cal, size_t n, const double (&signals)[4][B],
                  EstimateBlock& out) {
  const bool vectorised =
      !cal.compensation.enabled && RatioFormulaOf(cal.family) == RatioFormula::kQuadrant &&
      (cal.algorithm == Algorithm::kPoly || cal.algorithm == Algorithm::kPoly2D);
  if (!vectorised) {
    for (size_t k = 0; k < n; ++k) {
      const Estimate e = Process(cal, {signals[0][k], signals[1][k], signals[2][k], signals[3][k]});
      out.valid[k] = e.valid;
      out.flags[k] = e.flags;
      out.sun[k] = e.sun;
    }
    return;
  }
  Flight f{};
  f.poly2d = cal.algorithm == Algorithm::kPoly2D;
  f.coeffs = cal.poly.coeffs.data();
  f.n_coeffs = cal.poly.coeffs.size();
  f.order2d = cal.poly2d.order;
  f.ax = cal.poly2d.ax.data();
  f.ay = cal.poly2d.ay.data();
  f.U_sat = cal.compensation.U_sat_V;
  f.lit_threshold = cal.lit_threshold_V;
  double x[B], y[B];
  uint8_t ok[B];
  static const BodyFn kBodies[] = {BodyBaseline, BodyAvx2, BodyAvx512};
  kBodies[static_cast<int>(ActiveSimd())](f, n, signals, x, y, out.flags, ok);
  for (size_t k = 0; k < n; ++k) {  // step 5 (EstimateFromSignals' tail)
    out.valid[k] = false;
    out.sun[k] = Eigen::Vector3d::UnitZ();
    if (!ok[k]) continue;
    out.sun[k] = Eigen::Vector3d(-x[k] / cal.height_mm, -y[k] / cal.height_mm, 1.0).normalized();
    out.valid[k] = std::isfinite(x[k]) && std::isfinite(y[k]);
  }
}

}  // namespace quadsun
