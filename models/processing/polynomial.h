#pragma once
// Ratio -> spot position maps fitted by linear least squares (Eigen, column-pivoting QR).
//   OddPolynomial (paper eq. 13-14): x = p1 x0 + p3 x0^3 + ... + p_n x0^n, n odd (default 7); the
//     same coefficients serve both axes (the paper's curves for X and Y "can be considered one").
//   Poly2D (baseline): x = sum_{i+j<=n} a_ij x0^i y0^j, and y likewise, with cross terms.
// Fit quality: RMS of the residual [mm] and the 2-norm condition number of the (column-scaled)
// design matrix. Fitting throws std::invalid_argument when the data cannot support the order
// (fewer than 2 samples or 2 distinct ratio values per coefficient, or condition number above
// 1e12).
#include <cstddef>
#include <vector>

namespace quadsun {

struct FitReport {
  double rms_mm = 0;
  double condition = 0;
  size_t samples = 0;
};

struct OddPolynomial {
  std::vector<double> coeffs;  // coeffs[k] multiplies x^(2k+1)
  int Order() const { return static_cast<int>(2 * coeffs.size() - 1); }
  double Eval(double x) const;
};

// Fits position = P(ratio) on pooled samples.
OddPolynomial FitOddPolynomial(const std::vector<double>& ratio, const std::vector<double>& pos,
                               int order, FitReport* report = nullptr);

struct Poly2D {
  int order = 0;
  std::vector<double> ax, ay;  // coefficients in term order (i, j) with i + j <= order, i outer
  void Eval(double x0, double y0, double& x, double& y) const;
  static int NumTerms(int order) { return (order + 1) * (order + 2) / 2; }
};

Poly2D FitPoly2D(const std::vector<double>& x0, const std::vector<double>& y0,
                 const std::vector<double>& x, const std::vector<double>& y, int order,
                 FitReport* report = nullptr);

}  // namespace quadsun
