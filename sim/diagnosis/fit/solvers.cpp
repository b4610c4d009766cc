#include "sim/diagnosis/fit/solvers.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>
#include <utility>

namespace quadsun::diagnosis {
namespace {

// The residuals f0 at x and their forward-difference Jacobian in scaled parameters. The directions
// are solved from `warm` and stored back there at x (the accepted point: later evaluations start
// from it, as the fit moves), unless `solved` says f0 and warm already hold them. Truthless, every
// column is taken on the residuals' first-order model in the directions about that solution, each
// fine direction one Gauss-Newton step on it (Problem::Residuals' `step`), and the difference from
// the same step at x, in which the solution's own convergence error cancels.
void ForwardJacobian(const Problem& p, const Eigen::VectorXd& x, double step, Nuisance& warm,
                     Eigen::VectorXd& f0, Eigen::MatrixXd& J, bool solved = false) {
  Eigen::VectorXd f1, fs;
  if (!solved) p.Residuals(x, warm, f0, &warm);
  const bool steps = p.d->truthless;
  if (steps) p.Residuals(x, warm, fs, nullptr, nullptr, true);
  J.resize(f0.size(), x.size());
  for (int j = 0; j < x.size(); ++j) {
    Eigen::VectorXd xp = x;
    double h = step;
    if (p.v0[j] + p.scale[j] * (x[j] + h) > p.hi[j]) h = -h;
    xp[j] += h;
    p.Residuals(xp, warm, f1, nullptr, nullptr, steps);
    J.col(j) = (f1 - (steps ? fs : f0)) / h;
  }
}

// Eigen's LM evaluates the residuals at a point and, when it accepts it, asks for the Jacobian
// there next: the last evaluation (its residuals and, truthless, its directions, solved from the
// same warm start) is kept and reused, not recomputed.
struct LmFunctor {
  typedef double Scalar;
  const Problem* p;
  const FitOptions* o;
  Nuisance* warm;  // the working warm start, moved to each Jacobian's point
  int m_values;
  mutable Eigen::VectorXd last_x, last_f;
  mutable Nuisance last_solved;
  int values() const { return m_values; }
  int inputs() const { return p->n(); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    p->Residuals(x, *warm, f, p->d->truthless ? &last_solved : nullptr);
    last_x = x, last_f = f;
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    const bool kept = last_x.size() == x.size() && last_x == x;
    if (kept && p->d->truthless) std::swap(*warm, last_solved);  // last_solved is rewritten next
    ForwardJacobian(*p, x, o->jacobian_step, *warm, last_f, J, kept);
    last_x.resize(0);  // warm has moved: a later evaluation starts from it
    return 0;
  }
};

FitTermination Termination(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall:
    case RelativeErrorTooSmall:
    case RelativeErrorAndReductionTooSmall:
    case CosinusTooSmall:
      return FitTermination::kConverged;
    case TooManyFunctionEvaluation:
      return FitTermination::kEvaluationLimit;
    case FtolTooSmall:
    case XtolTooSmall:
    case GtolTooSmall:
      return FitTermination::kNoFurtherGain;
    default:
      return FitTermination::kImproperInput;
  }
}

}  // namespace

std::string FitSummary::Describe() const {
  std::string s;
  switch (termination) {
    case FitTermination::kConverged:
      s = "converged";
      break;
    case FitTermination::kNoFurtherGain:
      s = "converged to machine precision";
      break;
    case FitTermination::kEvaluationLimit:
      s = "stopped at the limit of " + std::to_string(evaluations) + " evaluations, still gaining";
      break;
    case FitTermination::kImproperInput:
      s = "not run: improper input (no parameters, or more parameters than residuals)";
      break;
  }
  s += " after " + std::to_string(iterations) + " iterations";
  if (unconverged_directions > 0)
    s += "; " + std::to_string(unconverged_directions) +
         " sample directions stopped at their iteration limit";
  return s;
}

FitOutcome Fit(const Problem& p, const FitOptions& options) {
  FitOutcome out;
  out.nuisance = p.nuisance;
  LmFunctor f{
      .p = &p, .o = &options, .warm = &out.nuisance, .m_values = static_cast<int>(p.Values())};
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.n());
  {  // the solver (its M x n Jacobian and QR) freed before the covariance's Jacobian is made
    Eigen::LevenbergMarquardt<LmFunctor> lm(f);
    lm.parameters.maxfev = options.max_evaluations;
    lm.parameters.ftol = options.ftol;
    lm.parameters.xtol = options.xtol;
    out.summary.termination = Termination(lm.minimize(x));
    out.summary.iterations = static_cast<int>(lm.iter);
    out.summary.evaluations = static_cast<int>(lm.nfev);
    out.summary.jacobians = static_cast<int>(lm.njev);
  }
  Eigen::VectorXd r;
  p.Residuals(x, out.nuisance, r, &out.nuisance, &out.summary.unconverged_directions);
  out.v = p.Natural(x);
  out.chi2 = r.squaredNorm();
  out.summary.final_cost = out.chi2;
  // Covariance from the SVD of J (scaled units), inflated when the fit is worse than the noise.
  // J's singular values and right vectors are R's, J = QR by Householder in place (no second M x n
  // copy: at 6e5 samples J is ~200 MB).
  const Eigen::MatrixXd R = [&] {
    Eigen::MatrixXd J;
    ForwardJacobian(p, x, options.jacobian_step, out.nuisance, r, J, true);  // r, directions at x
    r.resize(0);
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(J);
    return Eigen::MatrixXd(qr.matrixQR()
                               .topRows(std::min<Eigen::Index>(J.rows(), p.n()))
                               .template triangularView<Eigen::Upper>());
  }();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  Eigen::VectorXd inv(s.size());
  for (int i = 0; i < s.size(); ++i) inv[i] = s[i] > 1e-9 * s[0] ? 1 / (s[i] * s[i]) : 1e30;
  const Eigen::MatrixXd cs = svd.matrixV() * inv.asDiagonal() * svd.matrixV().transpose() *
                             std::max(1.0, out.chi2 / p.Dof());
  const Eigen::VectorXd sc = Eigen::Map<const Eigen::VectorXd>(p.scale.data(), p.n());
  out.cov = sc.asDiagonal() * cs * sc.asDiagonal();
  for (int j = 0; j < p.n(); ++j) out.sigma.push_back(std::sqrt(out.cov(j, j)));
  return out;
}

double PredictedChi2(const Problem& p, Nuisance* solved, const FitOptions& options) {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  Nuisance warm = p.nuisance;
  ForwardJacobian(p, Eigen::VectorXd::Zero(p.n()), options.jacobian_step, warm, r, J);
  if (solved) *solved = std::move(warm);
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
