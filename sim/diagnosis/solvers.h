#pragma once
// The two solvers of the diagnosis.
//  - Fit: Levenberg-Marquardt over the model parameters (Eigen's MINPACK port,
//    unsupported/Eigen/NonLinearOptimization), forward-difference Jacobian in scaled parameters;
//    covariance sigma^2 (J^T J)^-1 from the SVD of J, scaled by max(1, chi^2/dof).
//  - SolveSampleDirection: damped Gauss-Newton for one sample's nuisance (u, v[, a]) in truthless
//    mode, run inside every residual evaluation (variable projection).
#include <Eigen/Core>
#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "sim/diagnosis/problem.h"

namespace quadsun::diagnosis {

struct FitOutcome {
  std::vector<double> v, sigma;
  FitQuality q;
  double chi2 = 0;
  std::vector<Eigen::Vector3d> nuisance;
  Eigen::MatrixXd cov;  // natural units
};

FitOutcome Fit(Problem& p);

// The chi^2 a Gauss-Newton step from p's start predicts, |r|^2 - r^T J (J^T J)^-1 J^T r, from one
// forward-difference Jacobian (n + 1 residual evaluations, where a fit takes ~20): the early
// rejection of candidates that cannot gain (sim/diagnosis/diagnose.cpp, SelectionRound).
double PredictedChi2(const Problem& p);

// Minimises |e(q)|^2 over the first `np` of q's three components from `q`; res(q, e) writes the
// four residuals e(q). Returns the solution; `e` holds its residuals.
template <class Res>
Eigen::Vector3d SolveSampleDirection(const Res& res, Eigen::Vector3d q, int np,
                                     Eigen::Vector4d& e) {
  Eigen::Vector4d et;
  res(q, e);
  double cost = e.squaredNorm(), lambda = 1e-3;
  const double h[3] = {1e-7, 1e-7, 1e-7};
  for (int it = 0; it < 40; ++it) {
    Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
    for (int j = 0; j < np; ++j) {
      Eigen::Vector3d qp = q;
      qp[j] += h[j];
      res(qp, et);
      J.col(j) = (et - e) / h[j];
    }
    const Eigen::Matrix3d JtJ = J.transpose() * J;
    const Eigen::Vector3d g = J.transpose() * e;
    bool accepted = false;
    for (int tries = 0; tries < 12 && !accepted; ++tries) {
      Eigen::Matrix3d A = JtJ;
      for (int j = 0; j < 3; ++j) A(j, j) = j < np ? A(j, j) * (1 + lambda) + 1e-12 : 1.0;
      Eigen::Vector3d delta = -A.ldlt().solve(g);
      if (np < 3) delta[2] = 0;
      if (np < 2) delta[1] = 0;
      Eigen::Vector3d qn = q + delta;
      res(qn, et);
      const double cn = et.squaredNorm();
      if (cn <= cost) {
        const double step = delta.norm();
        q = qn;
        e = et;
        const bool done = cost - cn < 1e-10 * (1 + cost) || step < 1e-10;
        cost = cn;
        lambda = std::max(lambda * 0.2, 1e-9);
        accepted = true;
        if (done) it = 1000;
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
  }
  return q;
}

// The fitted parameters of effect `e`, whose first parameter is at `first` in p, with their
// uncertainties (and the dependent element of a mean-1 array).
std::vector<FittedParameter> Params(const Problem& p, const FitOutcome& f, size_t first,
                                    const Candidate* e);

}  // namespace quadsun::diagnosis
