#pragma once
// The two solvers of the diagnosis, each with a stated contract in the manner of Ceres'
// tiny_solver: options in (tolerances, limits), a summary out (why it stopped, how far it went),
// warm starts an explicit input and output. They minimise; choosing between models (the BIC) is
// the caller's (sim/diagnosis/select/state.h).
//  - Fit: Levenberg-Marquardt over the model parameters (Eigen's MINPACK port,
//    unsupported/Eigen/NonLinearOptimization), forward-difference Jacobian in scaled parameters
//    (truthless: each column with the directions solved again at the stepped point, the
//    derivative of the profiled chi^2 the fit minimises; the LM's last evaluation reused at the
//    point it accepts); optionally (FitMinimizer::kJointFirst) started by Ceres over the
//    parameters and every sample's direction jointly (joint.h). The
//    covariance either way sigma^2 (J^T J)^-1 from the SVD of the profiled J at the minimum,
//    scaled by max(1, chi^2/dof).
//  - SolveSampleDirections: damped Gauss-Newton for each sample's nuisance (u, v[, a]) in truthless
//    mode, run inside every residual evaluation (variable projection), samples batched.
#include <Eigen/Core>
#include <Eigen/Dense>
#include <algorithm>
#include <string>
#include <vector>

#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

// How Fit minimises.
enum class FitMinimizer {
  // Eigen's MINPACK Levenberg-Marquardt, each evaluation (truthless) solving every sample's
  // direction: the diagnosis's.
  kVariableProjection,
  // The joint problem (SolveJointly, sim/diagnosis/fit/joint.h) first where it states the problem
  // (no coarse samples placed on direction paths), then variable projection from where it stops:
  // about two thirds of the time per fit (build/bench/joint_bench), but not the diagnosis's: on
  // a gross misfit it can lead a fit into another minimum (a spin with channel C dead at 0.9 V
  // without attitude: the best model 68.1 mV instead of 46.6 mV, and the description no longer
  // on channel C; docs/diagnosis_truthless.md, "The joint problem").
  kJointFirst,
};

struct FitOptions {
  FitMinimizer minimizer = FitMinimizer::kVariableProjection;
  int max_evaluations = 60;  // residual evaluations (Jacobians not counted)
  double ftol = 1e-9;        // relative reduction of chi^2 under which it stops
  // ... or the reduction of chi^2 itself, whichever is larger: each step is judged at the relative
  // tolerance max(ftol, chi2_tolerance / chi^2), chi^2 where the step starts. 1e-3 in chi^2 is
  // 0.03 sigma in any parameter, far under every decision margin (delta BIC 10); with ftol alone
  // the fits crawled along valleys for gains of 1e-5 (the 60 000-sample spin without attitude:
  // an angular_response2 fit on every sample run to its bound took 18.9 s, the whole diagnosis
  // 64.5 s; with the absolute tolerance 44.1 s, the same verdict).
  double chi2_tolerance = 1e-3;
  double xtol = 1e-9;           // relative step under which it stops
  double jacobian_step = 1e-6;  // forward difference, in scaled parameters
  // Truthless, every column re-solves the directions, whose convergence error a step of 1e-6
  // would divide into the column: the step is larger (on the 60 000-sample spin without time
  // stamps a detector offset's sigma from J^T J moved by 1 % from 1e-3 to 1e-1; where the
  // directions absorb a parameter it need not settle at all: ProfileSigma below).
  double truthless_jacobian_step = 1e-2;
};

enum class FitTermination {
  kConverged,        // the relative reduction or step fell under its tolerance
  kNoFurtherGain,    // a tolerance too small for the machine: no better point can be found
  kEvaluationLimit,  // stopped at max_evaluations, still gaining
  kImproperInput,    // no parameters, or more parameters than residuals
};

struct FitSummary {
  FitTermination termination = FitTermination::kConverged;
  int iterations = 0, evaluations = 0, jacobians = 0;
  int fits = 1;           // FitContinued: the fits, each from where the last stopped
  double final_cost = 0;  // chi^2
  // Truthless: the sample direction solves of the final evaluation that stopped at their limit.
  size_t unconverged_directions = 0;
  bool Converged() const {
    return termination == FitTermination::kConverged ||
           termination == FitTermination::kNoFurtherGain;
  }
  // Why it stopped, in words ("stopped at the limit of 60 evaluations, still gaining").
  std::string Describe() const;
};

struct FitOutcome {
  std::vector<double> v, sigma;  // natural units, G first
  double chi2 = 0;
  Nuisance nuisance;    // truthless: the solved directions (the next fit's warm start)
  Eigen::MatrixXd cov;  // natural units
  FitSummary summary;
  // Truthless: |J_j| over the samples' entries of the Jacobian the covariance is taken from (each
  // column with the directions solved again), for AbsorbedFractions; empty in truth mode.
  std::vector<double> profiled_column_norms;
};

// Minimises chi^2 from p.v0 (and, truthless, p.nuisance as the warm start of the directions).
FitOutcome Fit(const Problem& p, const FitOptions& options = {});
// Fit, and while it stops at its evaluation limit still gaining, up to `continuations` more fits
// each from where the last stopped (its values and directions); the summary counts them all.
FitOutcome FitContinued(const Problem& p, int continuations, const FitOptions& options = {});

// The chi^2 a Gauss-Newton step from p's start predicts, |r|^2 - r^T J (J^T J)^-1 J^T r, from one
// forward-difference Jacobian (n + 1 residual evaluations, where a fit takes ~20): the early
// rejection of candidates that cannot gain (sim/diagnosis/select/selection.cpp). `solved` (may be null)
// receives the directions solved at the start.
double PredictedChi2(const Problem& p, Nuisance* solved, const FitOptions& options = {});

// Truthless: how much of each parameter's effect the directions absorb, per parameter
// 1 - |J_j| / |H_j| over the samples' entries: J_j the fit's column at f (every direction solved
// again; f.profiled_column_norms when f has them, computed again otherwise), H_j the column with
// every direction held at its solution. A detector's dx seen only through cos theta (a pass
// along y) absorbs 0.99; G none.
std::vector<double> AbsorbedFractions(const Problem& p, const FitOutcome& f,
                                      const FitOptions& options = {});

// A parameter the directions nearly absorb (AbsorbedFractions above this) has its sigma from the
// profiled chi^2, not from J^T J: along that valley each sample's first-order move is exact, but
// the residuals' curvature, which J^T J leaves out, adds up over the samples to the size of what
// is left (on 20 000 samples of one pass, sigma_dx from J^T J was a quarter of the profile's).
inline constexpr double kProfiledAbsorption = 0.9;

// Truthless: f's sigma of parameter j (and its row and column of f.cov) from the profiled chi^2:
// the fit repeated with parameter j held at f.v[j] +- s, every other parameter and direction
// fitted (FitContinued with `continuations`), s = f.sigma[j] at first; sigma = s sqrt(inflation /
// rise), rise the mean chi^2 rise of the two sides and inflation max(1, chi^2/dof) as in Fit's
// covariance; once more at that sigma when the first rise is under 0.1 or over 10 (the quadratic
// model checked where it is used). Returns the number of fits it took; f unchanged when the sides
// fit better than f on average (f was not at the minimum: the caller's fit stopped early).
int ProfileSigma(const Problem& p, FitOutcome& f, int j, int continuations,
                 const FitOptions& options = {});

struct DirectionSolveOptions {
  int max_iterations = 40;  // Gauss-Newton steps per sample
  int max_tries = 12;       // damping increases (x10) per step before the sample is converged
  double step = 1e-7;       // forward difference in u, v, a
  double lambda0 = 1e-3;    // initial Levenberg damping
  double ftol = 1e-10;      // relative cost reduction under which a sample is converged
  double xtol = 1e-10;      // step length under which a sample is converged
  // |u|, |v| <= tan_bound: the start and every step are projected onto the box (the field a
  // sample can be seen in, Data::tan_bound); infinite: unbounded.
  double tan_bound = INFINITY;
};

// A Gaussian prior on a sample's nuisance: the extra residuals L (q - mean) over the first np
// components (L's top-left np x np block: the inverse square root of the prior's covariance).
// Truthless coarse samples' directions from the direction path of their pass (Data::Pass).
struct DirectionPrior {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  // L with the rows and columns past np zeroed.
  Eigen::Matrix3d Over(int np) const {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    m.topLeftCorner(np, np) = L.topLeftCorner(np, np);
    return m;
  }
  Eigen::Vector3d Residual(const Eigen::Vector3d& q, int np) const { return Over(np) * (q - mean); }
};

struct DirectionSolveSummary {
  size_t converged = 0;  // by a tolerance, or no step that gains
  size_t stopped = 0;    // at max_iterations, still gaining
  int iterations = 0;    // the most any sample took
};

// Minimises |e_k(q_k)|^2 over the first `np` of each q_k's three components, for n samples at
// once, from q[k]; res(qs, ks, m, es) writes the four residuals es[j] = e_{ks[j]}(qs[j]) of m
// (sample, point) pairs in one call, so that the forward model runs its vectorised kernel over them.
// Each sample takes its own damped Gauss-Newton steps (forward-difference Jacobian, Levenberg
// damping, up to max_iterations of up to max_tries tries), in lockstep with the others only in when
// its points are evaluated: its result is what it would be alone. e[k] holds the final residuals.
// With `prior` (n of them, or null) sample k minimises |e_k(q)|^2 + |prior[k].Residual(q, np)|^2
// (the prior's residuals are linear in q: its Jacobian is added exactly).
template <class Res>
DirectionSolveSummary SolveSampleDirections(const Res& res, Eigen::Vector3d* q, size_t n, int np,
                                            Eigen::Vector4d* e, const DirectionSolveOptions& o = {},
                                            const DirectionPrior* prior = nullptr) {
  DirectionSolveSummary summary;
  std::vector<double> cost(n), lambda(n, o.lambda0);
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
  const double b = o.tan_bound;
  auto bound = [b](Eigen::Vector3d& x) {
    x[0] = std::clamp(x[0], -b, b);
    x[1] = std::clamp(x[1], -b, b);
  };
  if (std::isfinite(b))
    for (size_t k = 0; k < n; ++k) bound(q[k]);
  pts.assign(q, q + n);
  ks.resize(n);
  for (size_t k = 0; k < n; ++k) ks[k] = k;
  // The prior's part of the cost, over the solved components.
  auto prior_cost = [&](size_t k, const Eigen::Vector3d& x) {
    return prior ? prior[k].Residual(x, np).squaredNorm() : 0.0;
  };
  eval();
  for (size_t k = 0; k < n; ++k) e[k] = es[k], cost[k] = es[k].squaredNorm() + prior_cost(k, q[k]);
  const double h = o.step;
  for (int it = 0; it < o.max_iterations; ++it) {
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
    summary.iterations = it + 1;
    eval();
    for (size_t a = 0, k = 0; k < n; ++k) {
      if (!active[k]) continue;
      Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
      for (int j = 0; j < np; ++j) J.col(j) = (es[a++] - e[k]) / h;
      JtJ[k] = J.transpose() * J;
      g[k] = J.transpose() * e[k];
      if (prior) {
        const Eigen::Matrix3d L = prior[k].Over(np);
        JtJ[k] += L.transpose() * L;
        g[k] += L.transpose() * prior[k].Residual(q[k], np);
      }
      accepted[k] = 0;
    }
    for (int tries = 0; tries < o.max_tries; ++tries) {
      pts.clear(), ks.clear();
      for (size_t k = 0; k < n; ++k) {
        if (!active[k] || accepted[k]) continue;
        Eigen::Matrix3d A = JtJ[k];
        for (int j = 0; j < 3; ++j) A(j, j) = j < np ? A(j, j) * (1 + lambda[k]) + 1e-12 : 1.0;
        Eigen::Vector3d delta = -A.ldlt().solve(g[k]);
        if (np < 3) delta[2] = 0;
        if (np < 2) delta[1] = 0;
        qn[k] = q[k] + delta;
        if (std::isfinite(b)) bound(qn[k]);
        pts.push_back(qn[k]), ks.push_back(k);
      }
      if (pts.empty()) break;
      eval();
      for (size_t a = 0; a < pts.size(); ++a) {
        const size_t k = ks[a];
        const double cn = es[a].squaredNorm() + prior_cost(k, qn[k]);
        if (cn <= cost[k]) {
          const double step = (qn[k] - q[k]).norm();
          const bool done = cost[k] - cn < o.ftol * (1 + cost[k]) || step < o.xtol;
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
  for (size_t k = 0; k < n; ++k) (active[k] ? summary.stopped : summary.converged) += 1;
  return summary;
}

// The fitted parameters of effect `e`, whose first parameter is at `first` in p, with their
// uncertainties (and the dependent element of a mean-1 array).
std::vector<FittedParameter> Params(const Problem& p, const FitOutcome& f, size_t first,
                                    const Candidate* e);

}  // namespace quadsun::diagnosis
