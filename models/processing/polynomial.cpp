#include "models/processing/polynomial.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadsun {
namespace {

constexpr double kMaxCondition = 1e12;

// Solves min |M c - b| with column scaling; fills the report.
Eigen::VectorXd Solve(Eigen::MatrixXd M, const Eigen::VectorXd& b, FitReport* report,
                      const char* what) {
  const Eigen::Index n = M.rows(), p = M.cols();
  if (n < 2 * p) {
    std::ostringstream m;
    m << what << ": " << n << " calibration samples cannot support " << p
      << " coefficients (need at least " << 2 * p << ")";
    throw std::invalid_argument(m.str());
  }
  Eigen::VectorXd scale(p);
  for (Eigen::Index j = 0; j < p; ++j) {
    scale[j] = M.col(j).norm();
    if (!(scale[j] > 0)) scale[j] = 1;
    M.col(j) /= scale[j];
  }
  // Condition number from the small triangular factor: M = Q R P^T has M's singular values in R.
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
  const Eigen::MatrixXd R =
      qr.matrixR().topLeftCorner(p, p).template triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(R);
  const auto& sv = svd.singularValues();
  const double cond = sv[p - 1] > 0 ? sv[0] / sv[p - 1] : INFINITY;
  if (!(cond < kMaxCondition)) {
    std::ostringstream m;
    m << what << ": the calibration data cannot support this order (condition number " << cond
      << ")";
    throw std::invalid_argument(m.str());
  }
  Eigen::VectorXd c = qr.solve(b);
  const Eigen::VectorXd res = M * c - b;
  for (Eigen::Index j = 0; j < p; ++j) c[j] /= scale[j];
  if (report) {
    report->rms_mm = std::sqrt(res.squaredNorm() / n);
    report->condition = cond;
    report->samples = static_cast<size_t>(n);
  }
  return c;
}

}  // namespace

double OddPolynomial::Eval(double x) const {
  const double x2 = x * x;
  double acc = 0;
  for (size_t k = coeffs.size(); k-- > 0;) acc = acc * x2 + coeffs[k];
  return acc * x;
}

OddPolynomial FitOddPolynomial(const std::vector<double>& ratio, const std::vector<double>& pos,
                               int order, FitReport* report) {
  if (order < 1 || order % 2 == 0 || order > 21)
    throw std::invalid_argument("polynomial order must be odd and in [1, 21] (got " +
                                std::to_string(order) + ")");
  const int p = (order + 1) / 2;
  const Eigen::Index n = static_cast<Eigen::Index>(ratio.size());
  // Spread: each coefficient needs two distinct ratio values (binned at 1e-4) to rest on.
  std::vector<long long> bins;
  for (double r : ratio) bins.push_back(std::llround(r * 1e4));
  std::sort(bins.begin(), bins.end());
  const size_t distinct = static_cast<size_t>(std::unique(bins.begin(), bins.end()) - bins.begin());
  if (distinct < static_cast<size_t>(2 * p))
    throw std::invalid_argument("odd polynomial fit: the calibration data cannot support order " +
                                std::to_string(order) + " (" + std::to_string(distinct) +
                                " distinct ratio values, need " + std::to_string(2 * p) + ")");
  Eigen::MatrixXd M(n, p);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double t = ratio[i];
    const double x2 = ratio[i] * ratio[i];
    for (int k = 0; k < p; ++k, t *= x2) M(i, k) = t;
    b[i] = pos[i];
  }
  const Eigen::VectorXd c = Solve(M, b, report, "odd polynomial fit");
  return OddPolynomial{std::vector<double>(c.data(), c.data() + p)};
}

void Poly2D::Eval(double x0, double y0, double& x, double& y) const {
  x = y = 0;
  int t = 0;
  double xi = 1;
  for (int i = 0; i <= order; ++i, xi *= x0) {
    double yj = 1;
    for (int j = 0; i + j <= order; ++j, yj *= y0, ++t) {
      x += ax[t] * xi * yj;
      y += ay[t] * xi * yj;
    }
  }
}

Poly2D FitPoly2D(const std::vector<double>& x0, const std::vector<double>& y0,
                 const std::vector<double>& x, const std::vector<double>& y, int order,
                 FitReport* report) {
  if (order < 1 || order > 15)
    throw std::invalid_argument("2-D polynomial order must be in [1, 15] (got " +
                                std::to_string(order) + ")");
  const int p = Poly2D::NumTerms(order);
  const Eigen::Index n = static_cast<Eigen::Index>(x0.size());
  Eigen::MatrixXd M(n, p);
  Eigen::VectorXd bx(n), by(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    int t = 0;
    double xi = 1;
    for (int i = 0; i <= order; ++i, xi *= x0[r]) {
      double yj = 1;
      for (int j = 0; i + j <= order; ++j, yj *= y0[r], ++t) M(r, t) = xi * yj;
    }
    bx[r] = x[r];
    by[r] = y[r];
  }
  FitReport rx, ry;
  const Eigen::VectorXd cx = Solve(M, bx, &rx, "2-D polynomial fit");
  const Eigen::VectorXd cy = Solve(M, by, &ry, "2-D polynomial fit");
  if (report) {
    report->rms_mm = std::sqrt(0.5 * (rx.rms_mm * rx.rms_mm + ry.rms_mm * ry.rms_mm));
    report->condition = rx.condition;
    report->samples = rx.samples;
  }
  Poly2D out;
  out.order = order;
  out.ax.assign(cx.data(), cx.data() + p);
  out.ay.assign(cy.data(), cy.data() + p);
  return out;
}

}  // namespace quadsun
