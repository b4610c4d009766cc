#pragma once
// The two solvers of the diagnosis.
//  - Fit: Levenberg-Marquardt over the model parameters (Eigen's MINPACK port,
//    unsupported/Eigen/NonLinearOptimization), forward-difference Jacobian in scaled parameters;
//    covariance sigma^2 (J^T J)^-1 from the SVD of J, scaled by max(1, chi^2/dof).
//  - SolveSampleDirections: damped Gauss-Newton for each sample's nuisance (u, v[, a]) in truthless
//    mode, run inside every residual evaluation (variable projection), samples batched.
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

// Minimises |e_k(q_k)|^2 over the first `np` of each q_k's three components, for n samples at
// once, from q[k]; res(qs, ks, m, es) writes the four residuals es[j] = e_{ks[j]}(qs[j]) of m
// (sample, point) pairs in one call, so that the forward model runs its vectorised kernel over them.
// Each sample takes its own damped Gauss-Newton steps (forward-difference Jacobian, Levenberg
// damping, up to 40 iterations of up to 12 tries), in lockstep with the others only in when its
// points are evaluated: its result is what it would be alone. e[k] holds the final residuals.
template <class Res>
void SolveSampleDirections(const Res& res, Eigen::Vector3d* q, size_t n, int np,
                           Eigen::Vector4d* e) {
  std::vector<double> cost(n), lambda(n, 1e-3);
  std::vector<uint8_t> active(n, 1), accepted(n);
  std::vector<Eigen::Matrix3d> JtJ(n);
  std::vector<Eigen::Vector3d> g(n), qn(n);
  std::vector<Eigen::Vector3d> pts;
  std::vector<size_t> ks;
  std::vector<Eigen::Vector4d> es;
  auto eval = [&]() {
    es.resize(pts.size());
    if (!pts.empty()) res(pts.data(), ks.data(), pts.size(), es.data());
  };
  pts.assign(q, q + n);
  ks.resize(n);
  for (size_t k = 0; k < n; ++k) ks[k] = k;
  eval();
  for (size_t k = 0; k < n; ++k) e[k] = es[k], cost[k] = es[k].squaredNorm();
  constexpr double h = 1e-7;
  for (int it = 0; it < 40; ++it) {
    // The Jacobians of the active samples.
    pts.clear(), ks.clear();
    for (size_t k = 0; k < n; ++k)
      if (active[k])
        for (int j = 0; j < np; ++j) {
          Eigen::Vector3d qp = q[k];
          qp[j] += h;
          pts.push_back(qp), ks.push_back(k);
        }
    if (pts.empty()) break;
    eval();
    for (size_t a = 0, k = 0; k < n; ++k) {
      if (!active[k]) continue;
      Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
      for (int j = 0; j < np; ++j) J.col(j) = (es[a++] - e[k]) / h;
      JtJ[k] = J.transpose() * J;
      g[k] = J.transpose() * e[k];
      accepted[k] = 0;
    }
    for (int tries = 0; tries < 12; ++tries) {
      pts.clear(), ks.clear();
      for (size_t k = 0; k < n; ++k) {
        if (!active[k] || accepted[k]) continue;
        Eigen::Matrix3d A = JtJ[k];
        for (int j = 0; j < 3; ++j) A(j, j) = j < np ? A(j, j) * (1 + lambda[k]) + 1e-12 : 1.0;
        Eigen::Vector3d delta = -A.ldlt().solve(g[k]);
        if (np < 3) delta[2] = 0;
        if (np < 2) delta[1] = 0;
        qn[k] = q[k] + delta;
        pts.push_back(qn[k]), ks.push_back(k);
      }
      if (pts.empty()) break;
      eval();
      for (size_t a = 0; a < pts.size(); ++a) {
        const size_t k = ks[a];
        const double cn = es[a].squaredNorm();
        if (cn <= cost[k]) {
          const double step = (qn[k] - q[k]).norm();
          const bool done = cost[k] - cn < 1e-10 * (1 + cost[k]) || step < 1e-10;
          q[k] = qn[k];
          e[k] = es[a];
          cost[k] = cn;
          lambda[k] = std::max(lambda[k] * 0.2, 1e-9);
          accepted[k] = 1;
          if (done) active[k] = 0;
        } else {
          lambda[k] *= 10;
        }
      }
    }
    for (size_t k = 0; k < n; ++k)
      if (active[k] && !accepted[k]) active[k] = 0;  // no step gains: converged
  }
}

// The fitted parameters of effect `e`, whose first parameter is at `first` in p, with their
// uncertainties (and the dependent element of a mean-1 array).
std::vector<FittedParameter> Params(const Problem& p, const FitOutcome& f, size_t first,
                                    const Candidate* e);

}  // namespace quadsun::diagnosis
