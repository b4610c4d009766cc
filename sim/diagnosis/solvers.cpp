#include "sim/diagnosis/solvers.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>

namespace quadsun::diagnosis {
namespace {

// The residuals f0 at x (stored: the accepted point, warm starts come from here) and their
// forward-difference Jacobian in scaled parameters.
void ForwardJacobian(const Problem& p, const Eigen::VectorXd& x, Eigen::VectorXd& f0,
                     Eigen::MatrixXd& J) {
  Eigen::VectorXd f1;
  p.Residuals(x, f0, /*store=*/true);
  J.resize(f0.size(), x.size());
  for (int j = 0; j < x.size(); ++j) {
    Eigen::VectorXd xp = x;
    double h = 1e-6;
    if (p.v0[j] + p.scale[j] * (x[j] + h) > p.hi[j]) h = -h;
    xp[j] += h;
    p.Residuals(xp, f1);
    J.col(j) = (f1 - f0) / h;
  }
}

struct LmFunctor {
  typedef double Scalar;
  const Problem* p;
  int m_values;
  int values() const { return m_values; }
  int inputs() const { return p->n(); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    p->Residuals(x, f);
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    Eigen::VectorXd f0;
    ForwardJacobian(*p, x, f0, J);
    return 0;
  }
};

}  // namespace

FitOutcome Fit(Problem& p) {
  const Data& d = *p.d;
  LmFunctor f{&p, static_cast<int>(4 * d.y.size())};
  Eigen::LevenbergMarquardt<LmFunctor> lm(f);
  lm.parameters.maxfev = 60;
  lm.parameters.ftol = 1e-9;
  lm.parameters.xtol = 1e-9;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.n());
  lm.minimize(x);
  FitOutcome out;
  Eigen::VectorXd r;
  p.Residuals(x, r, /*store=*/true);
  Eigen::MatrixXd J;
  f.df(x, J);
  out.v = p.Natural(x);
  out.chi2 = r.squaredNorm();
  const double nuis = double(p.NuisancePerSample()) * d.FreeSamples();
  const double dof = std::max(1.0, double(d.M) - p.n() - nuis);
  out.q.n_params = p.n();
  out.q.chi2_dof = out.chi2 / dof;
  out.q.dof = dof;
  out.q.rms_V = d.sigma * std::sqrt(out.chi2 / double(d.M));
  out.q.bic = out.chi2 + p.n() * std::log(double(d.M));
  // Covariance from the SVD of J (scaled units), inflated when the fit is worse than the noise.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  Eigen::VectorXd inv(s.size());
  for (int i = 0; i < s.size(); ++i) inv[i] = s[i] > 1e-9 * s[0] ? 1 / (s[i] * s[i]) : 1e30;
  const Eigen::MatrixXd cs =
      svd.matrixV() * inv.asDiagonal() * svd.matrixV().transpose() * std::max(1.0, out.q.chi2_dof);
  const Eigen::VectorXd sc = Eigen::Map<const Eigen::VectorXd>(p.scale.data(), p.n());
  out.cov = sc.asDiagonal() * cs * sc.asDiagonal();
  for (int j = 0; j < p.n(); ++j) out.sigma.push_back(std::sqrt(out.cov(j, j)));
  out.nuisance = p.nuisance;
  return out;
}

double PredictedChi2(const Problem& p) {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  ForwardJacobian(p, Eigen::VectorXd::Zero(p.n()), r, J);
  const Eigen::VectorXd g = J.transpose() * r;
  const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(g);
  return r.squaredNorm() - g.dot(step);
}

std::vector<FittedParameter> Params(const Problem& p, const FitOutcome& f, size_t first,
                                    const Candidate* e) {
  std::vector<FittedParameter> out;
  for (size_t j = 0; j < e->params.size(); ++j)
    out.push_back({p.keys[first + j], f.v[first + j], f.sigma[first + j]});
  if (e->dependent_key) {  // (n + 1) - the sum of the others: its variance is the sum of the block
    const size_t n = e->params.size();
    double var = 0;
    for (size_t a = 0; a < n; ++a)
      for (size_t b = 0; b < n; ++b) var += f.cov(first + a, first + b);
    out.push_back({e->dependent_key, DependentValue(*e, f.v.data() + first), std::sqrt(var)});
  }
  return out;
}

}  // namespace quadsun::diagnosis
