#include "sim/diagnosis/fit/solvers.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>
#include <utility>

#include "sim/diagnosis/fit/joint.h"

namespace quadsun::diagnosis {
namespace {

// The residuals f0 at x and their forward-difference Jacobian in scaled parameters. The directions
// are solved from `warm` and stored back there at x (the accepted point: later evaluations start
// from it, as the fit moves), unless `solved` says f0 and warm already hold them. Truthless, every
// column solves the directions again at its stepped point (from x's): the exact derivative of the
// profiled residuals. A Gauss-Newton step of the directions in their place (E^T E for their
// Hessian, the residuals' curvature in them left out) is first-order exact for each sample, yet
// its error adds up over the samples along a parameter the directions nearly absorb: for a
// detector's dx without attitude (the spot moved as a change of direction moves it, told apart
// only through cos theta and the paths) it gave sigma 0.0031 mm on a 60 000-sample spin without
// time stamps where the profiled chi^2 rises by 1 at 0.06-0.07 mm, and an LM that crawled along
// that valley to its evaluation limit.
void ForwardJacobian(const Problem& p, const Eigen::VectorXd& x, const FitOptions& o,
                     Nuisance& warm, Eigen::VectorXd& f0, Eigen::MatrixXd& J, bool solved = false) {
  Eigen::VectorXd f1;
  if (!solved) p.Residuals(x, warm, f0, &warm);
  const bool truthless = p.d->truthless;
  const double step = truthless ? o.truthless_jacobian_step : o.jacobian_step;
  J.resize(f0.size(), x.size());
  for (int j = 0; j < x.size(); ++j) {
    Eigen::VectorXd xp = x;
    double h = step;
    if (p.v0[j] + p.scale[j] * (x[j] + h) > p.hi[j]) h = -h;
    xp[j] += h;
    if (truthless) {
      Nuisance w = warm;
      p.Residuals(xp, w, f1, &w);
    } else {
      p.Residuals(xp, warm, f1);
    }
    J.col(j) = (f1 - f0) / h;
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
    ForwardJacobian(*p, x, *o, *warm, last_f, J, kept);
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
  if (fits > 1) s += " in " + std::to_string(fits) + " fits, each from where the last stopped";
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
  if (options.minimizer == FitMinimizer::kJointFirst && p.d->Placed() == 0 && p.n() > 0 &&
      p.Values() > size_t(p.n())) {
    // The joint problem first: parameters and directions in one trust-region solve, which moves
    // them together from a start far from the minimum at 3 + p forward evaluations per Jacobian.
    // Variable projection then finishes from there (below): along a parameter the directions
    // nearly absorb, the joint steps, damped in the directions too, shrink before the minimum (on
    // 20 000 samples of one pass with a detector's dx free the joint solve stopped 0.4 in chi^2
    // above it, the profile's sides then fitting better than the fit), where the projected
    // problem's Jacobian is the profiled chi^2's own. A solve that fails numerically leaves the
    // start as it was.
    JointOptions jo;
    jo.max_iterations = options.max_evaluations;
    jo.function_tolerance = options.ftol;
    jo.chi2_tolerance = options.chi2_tolerance;
    // From every direction solved under the start's parameters: started from directions solved
    // under other parameters (a profile's side, a parameter moved by its sigma), the joint solve
    // could stop far from the minimum, its trust region shrunk (on 20 000 samples of one pass with
    // dx held 0.16 mm off, at chi^2 2.8e6 for 4e4).
    if (p.d->truthless) {
      Eigen::VectorXd r0;
      p.Residuals(x, out.nuisance, r0, &out.nuisance);
    }
    JointResult j = SolveJointly(p, x, out.nuisance, jo);
    if (j.converged || j.iteration_limit) {
      x = j.x;
      out.nuisance = std::move(j.directions);
      out.summary.iterations = j.iterations;
      out.summary.evaluations = j.evaluations;
      out.summary.jacobians = j.jacobians;
    }
  }
  {  // the solver (its M x n Jacobian and QR) freed before the covariance's Jacobian
    Eigen::LevenbergMarquardt<LmFunctor> lm(f);
    lm.parameters.maxfev = options.max_evaluations;
    lm.parameters.ftol = options.ftol;
    lm.parameters.xtol = options.xtol;
    // Eigen's minimize(), step by step: the relative tolerance each step is judged by is the
    // larger of ftol and chi2_tolerance over the chi^2 it starts from.
    Eigen::LevenbergMarquardtSpace::Status status = lm.minimizeInit(x);
    if (status != Eigen::LevenbergMarquardtSpace::ImproperInputParameters) do {
        const double chi2 = lm.fnorm * lm.fnorm;
        lm.parameters.ftol = std::max(options.ftol, chi2 > 0 ? options.chi2_tolerance / chi2 : 0.0);
        status = lm.minimizeOneStep(x);
      } while (status == Eigen::LevenbergMarquardtSpace::Running);
    out.summary.termination = Termination(status);
    out.summary.iterations += static_cast<int>(lm.iter);
    out.summary.evaluations += static_cast<int>(lm.nfev);
    out.summary.jacobians += static_cast<int>(lm.njev);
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
    ForwardJacobian(p, x, options, out.nuisance, r, J, true);  // r, directions at x
    r.resize(0);
    if (p.d->truthless)
      for (int j = 0; j < p.n(); ++j)
        out.profiled_column_norms.push_back(J.col(j).head(4 * Eigen::Index(p.d->y.size())).norm());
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

namespace {
// p started where fit f ended: its values and (truthless) its directions.
Problem StartedAt(const Problem& p, const FitOutcome& f) {
  Problem q = p;
  q.v0 = f.v;
  q.nuisance = f.nuisance;
  return q;
}
}  // namespace

FitOutcome FitContinued(const Problem& p, int continuations, const FitOptions& options) {
  FitOutcome f = Fit(p, options);
  for (int i = 0; i < continuations && f.summary.termination == FitTermination::kEvaluationLimit;
       ++i) {
    FitOutcome g = Fit(StartedAt(p, f), options);
    if (!(g.chi2 <= f.chi2)) break;
    g.summary.iterations += f.summary.iterations;
    g.summary.evaluations += f.summary.evaluations;
    g.summary.jacobians += f.summary.jacobians;
    g.summary.fits = f.summary.fits + 1;
    f = std::move(g);
  }
  return f;
}

double PredictedChi2(const Problem& p, Nuisance* solved, const FitOptions& options) {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  Nuisance warm = p.nuisance;
  ForwardJacobian(p, Eigen::VectorXd::Zero(p.n()), options, warm, r, J);
  if (solved) *solved = std::move(warm);
  const Eigen::VectorXd step = J.colPivHouseholderQr().solve(r);
  return (r - J * step).squaredNorm();
}

std::vector<double> AbsorbedFractions(const Problem& p, const FitOutcome& f,
                                      const FitOptions& options) {
  std::vector<double> out(p.n(), 0.0);
  if (!p.d->truthless) return out;
  Eigen::VectorXd x(p.n());
  for (int j = 0; j < p.n(); ++j) x[j] = (f.v[j] - p.v0[j]) / p.scale[j];
  Nuisance warm = f.nuisance;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  const Eigen::Index rows = 4 * Eigen::Index(p.d->y.size());
  // |J_j|: the fit's own, from the Jacobian its covariance was taken from, when it has them.
  std::vector<double> profiled = f.profiled_column_norms;
  if (profiled.size() != size_t(p.n())) {
    ForwardJacobian(p, x, options, warm, r, J);
    profiled.clear();
    for (int j = 0; j < p.n(); ++j) profiled.push_back(J.col(j).head(rows).norm());
  }
  // Held: the same model in truth mode at the solved directions (scale 1 without an intensity).
  Data held = *p.d;
  held.truthless = false;
  for (size_t k = 0; k < held.y.size(); ++k) held.sun[k] = SunFromTan(warm[k][0], warm[k][1]);
  held.passes.clear(), held.coarse.clear();
  Problem ph = p;
  ph.d = &held;
  Eigen::MatrixXd H;
  Eigen::VectorXd rh;
  ForwardJacobian(ph, x, options, warm, rh, H);
  for (int j = 0; j < p.n(); ++j) {
    const double h = H.col(j).head(rows).norm();
    if (h > 0) out[j] = std::max(0.0, 1 - profiled[j] / h);
  }
  return out;
}

int ProfileSigma(const Problem& p, FitOutcome& f, int j, int continuations,
                 const FitOptions& options) {
  const double inflation = std::max(1.0, f.chi2 / p.Dof());
  double s = f.sigma[j];
  int fits = 0;
  for (int pass = 0; pass < 2 && s > 0 && std::isfinite(s); ++pass) {
    double rise = 0;
    for (double side : {-1.0, 1.0}) {
      Problem held = StartedAt(p, f);
      held.v0[j] = held.lo[j] = held.hi[j] = std::clamp(f.v[j] + side * s, p.lo[j], p.hi[j]);
      // The others start where the covariance puts them with j held there (the Gauss-Newton
      // prediction along the valley).
      for (int i = 0; i < p.n(); ++i)
        if (i != j && f.cov(j, j) > 0)
          held.v0[i] = std::clamp(f.v[i] + f.cov(i, j) / f.cov(j, j) * (held.v0[j] - f.v[j]),
                                  p.lo[i], p.hi[i]);
      rise += 0.5 * (FitContinued(held, continuations, options).chi2 - f.chi2);
      ++fits;
    }
    if (!(rise > 0)) return fits;  // f is not at the minimum
    s *= std::sqrt(inflation / std::max(rise, 1e-12));
    if (rise >= 0.1 * inflation && rise <= 10 * inflation) break;
  }
  const double k = s / f.sigma[j];
  f.cov.row(j) *= k;
  f.cov.col(j) *= k;
  f.sigma[j] = s;
  return fits;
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
