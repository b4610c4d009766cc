#include "sim/diagnosis/fit/joint.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace quadsun::diagnosis {
namespace {

using Block4 = Eigen::Matrix<double, 4, 1>;
using Block4x3 = Eigen::Matrix<double, 4, 3>;

// Every sample's residuals and Jacobian blocks at the current point, computed together before
// Ceres evaluates the residual blocks (which copy theirs from here).
class Batch : public ceres::EvaluationCallback {
 public:
  Batch(const Problem& p, const JointOptions& o, const std::vector<size_t>& samples,
        std::vector<Eigen::Vector3d>& q, Eigen::VectorXd& x)
      : p_(p), o_(o), samples_(samples), q_(q), x_(x), np_(p.NuisancePerSample()) {
    const size_t m = samples.size();
    r_.resize(m);
    dq_.resize(m);
    dx_.assign(m, Eigen::Matrix<double, 4, Eigen::Dynamic>(4, p.n()));
  }

  void PrepareForEvaluation(bool jacobians, bool new_point) override {
    if (new_point || !have_values_) {
      Residuals(x_, 0, 0.0, r_);
      have_values_ = true;
      have_jacobians_ = false;
    }
    if (!jacobians || have_jacobians_) return;
    std::vector<Block4> moved(samples_.size());
    for (int c = 0; c < np_; ++c) {  // d r_k / d q_k: every sample's nuisance moved at once
      Residuals(x_, c + 1, o_.direction_step, moved);
      for (size_t j = 0; j < samples_.size(); ++j)
        dq_[j].col(c) = (moved[j] - r_[j]) / o_.direction_step;
    }
    for (int i = 0; i < p_.n(); ++i) {  // d r / d x_i, one batched evaluation each
      Eigen::VectorXd xi = x_;
      xi[i] += o_.parameter_step;
      Residuals(xi, 0, 0.0, moved);
      for (size_t j = 0; j < samples_.size(); ++j)
        dx_[j].col(i) = (moved[j] - r_[j]) / o_.parameter_step;
    }
    have_jacobians_ = true;
  }

  const Block4& R(size_t j) const { return r_[j]; }
  const Block4x3& Dq(size_t j) const { return dq_[j]; }
  const Eigen::Matrix<double, 4, Eigen::Dynamic>& Dx(size_t j) const { return dx_[j]; }

 private:
  // The weighted residuals of every sample at parameters x, with component `moved` - 1 of every
  // direction shifted by h (moved = 0: none).
  void Residuals(const Eigen::VectorXd& x, int moved, double h, std::vector<Block4>& out) const {
    const SensorConfig c = p_.Build(p_.Natural(x));
    const Data& d = *p_.d;
    constexpr size_t kBlock = 64;
    const long blocks = static_cast<long>((samples_.size() + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(dynamic, 1) num_threads(d.threads)
    for (long b = 0; b < blocks; ++b) {
      const size_t j0 = b * kBlock, m = std::min(kBlock, samples_.size() - j0);
      std::vector<Eigen::Vector3d> sun(m);
      std::vector<double> scale(m, 1.0);
      std::vector<Conditions> at(m);
      std::vector<Channels> V(m);
      for (size_t a = 0; a < m; ++a) {
        at[a] = d.at[samples_[j0 + a]];
        if (np_ == 0) {  // truth mode: the recording's sun vectors
          sun[a] = d.sun[samples_[j0 + a]];
          continue;
        }
        Eigen::Vector3d q = q_[j0 + a];
        if (moved) q[moved - 1] += h;
        sun[a] = SunFromTan(q[0], q[1]);
        if (np_ == 3) scale[a] = q[2];
      }
      NoiselessSignalsMany(c, sun.data(), scale.data(), at.data(), m, V.data());
      for (size_t a = 0; a < m; ++a) {
        const size_t k = samples_[j0 + a];
        for (int i = 0; i < 4; ++i)
          out[j0 + a][i] = d.use[4 * k + i] ? (d.y[k][i] - p_.Expect(V[a][i])) / d.sigma : 0.0;
      }
    }
  }

  const Problem& p_;
  const JointOptions& o_;
  const std::vector<size_t>& samples_;
  std::vector<Eigen::Vector3d>& q_;  // the parameter blocks Ceres moves (the first np_ of each)
  Eigen::VectorXd& x_;
  const int np_;  // nuisance per sample: direction, and the scale with a fitted intensity
  std::vector<Block4> r_;
  std::vector<Block4x3> dq_;
  std::vector<Eigen::Matrix<double, 4, Eigen::Dynamic>> dx_;
  bool have_values_ = false, have_jacobians_ = false;
};

// Sample j's residual block: 4 residuals over (q_j, x) -- over x alone in truth mode (np = 0) --
// copied from the batch.
class SampleCost : public ceres::CostFunction {
 public:
  SampleCost(const Batch& batch, size_t j, int np, int n) : batch_(batch), j_(j), np_(np) {
    set_num_residuals(4);
    if (np > 0) mutable_parameter_block_sizes()->push_back(np);
    mutable_parameter_block_sizes()->push_back(n);
  }
  bool Evaluate(double const* const* /*parameters: the batch's point*/, double* residuals,
                double** jacobians) const override {
    Eigen::Map<Block4> r(residuals);
    r = batch_.R(j_);
    if (jacobians) {
      const int xb = np_ > 0 ? 1 : 0;  // the x block's index
      if (np_ > 0 && jacobians[0]) {
        Eigen::Map<Eigen::Matrix<double, 4, Eigen::Dynamic, Eigen::RowMajor>> dq(jacobians[0], 4,
                                                                                 np_);
        dq = batch_.Dq(j_).leftCols(np_);
      }
      if (jacobians[xb]) {
        const auto& D = batch_.Dx(j_);
        Eigen::Map<Eigen::Matrix<double, 4, Eigen::Dynamic, Eigen::RowMajor>> dx(jacobians[xb], 4,
                                                                                 D.cols());
        dx = D;
      }
    }
    return true;
  }

 private:
  const Batch& batch_;
  size_t j_;
  int np_;
};

// Stops the solve when a successful step gains less than `chi2_tolerance` in chi^2 (twice
// Ceres's cost): the absolute tolerance of Fit (FitOptions::chi2_tolerance).
class AbsoluteTolerance : public ceres::IterationCallback {
 public:
  explicit AbsoluteTolerance(double chi2_tolerance) : tol_(chi2_tolerance) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration > 0 && s.step_is_successful && 2 * s.cost_change < tol_)
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  double tol_;
};

}  // namespace

JointResult SolveJointly(const Problem& p, const Eigen::VectorXd& x0, const Nuisance& q0,
                         const JointOptions& o) {
  const Data& d = *p.d;
  if (d.Placed() > 0)
    throw std::invalid_argument("SolveJointly: a problem without placed coarse samples");
  if ((d.truthless && q0.size() != d.y.size()) || x0.size() != p.n())
    throw std::invalid_argument(
        "SolveJointly: one start direction per sample (truthless), one x per parameter");
  // The samples with a used entry: one nuisance block each.
  std::vector<size_t> samples;
  for (size_t k = 0; k < d.y.size(); ++k)
    if (d.use[4 * k] || d.use[4 * k + 1] || d.use[4 * k + 2] || d.use[4 * k + 3])
      samples.push_back(k);
  const int np = p.NuisancePerSample();
  std::vector<Eigen::Vector3d> q(samples.size());
  for (size_t j = 0; j < samples.size(); ++j) {
    if (np == 0) break;  // truth mode: no direction blocks
    const Eigen::Vector3d& s = q0[samples[j]];
    q[j] = {std::clamp(s[0], -d.tan_bound, d.tan_bound),
            std::clamp(s[1], -d.tan_bound, d.tan_bound), np == 3 ? s[2] : 1.0};
  }
  Eigen::VectorXd x = x0;

  Batch batch(p, o, samples, q, x);
  ceres::Problem::Options po;
  po.evaluation_callback = &batch;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  auto order = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t j = 0; j < samples.size(); ++j) {
    if (np == 0) {  // truth mode: the residuals of x alone
      problem.AddResidualBlock(new SampleCost(batch, j, np, p.n()), nullptr, x.data());
      continue;
    }
    problem.AddResidualBlock(new SampleCost(batch, j, np, p.n()), nullptr, q[j].data(), x.data());
    order->AddElementToGroup(q[j].data(), 0);  // eliminated first: the Schur complement's E
    if (std::isfinite(d.tan_bound))
      for (int c = 0; c < 2; ++c) {
        problem.SetParameterLowerBound(q[j].data(), c, -d.tan_bound);
        problem.SetParameterUpperBound(q[j].data(), c, d.tan_bound);
      }
  }
  order->AddElementToGroup(x.data(), 1);
  std::vector<int> held;  // lo = hi: a parameter held (ProfileSigma's sides)
  for (int i = 0; i < p.n(); ++i)
    if (p.lo[i] == p.hi[i]) held.push_back(i);
  if (held.size() == size_t(p.n()))
    problem.SetParameterBlockConstant(x.data());
  else if (!held.empty())
    problem.SetManifold(x.data(), new ceres::SubsetManifold(p.n(), held));
  for (int i = 0; i < p.n(); ++i) {  // v = v0 + scale x within [lo, hi]
    if (p.lo[i] == p.hi[i]) continue;
    if (std::isfinite(p.lo[i]))
      problem.SetParameterLowerBound(x.data(), i, (p.lo[i] - p.v0[i]) / p.scale[i]);
    if (std::isfinite(p.hi[i]))
      problem.SetParameterUpperBound(x.data(), i, (p.hi[i] - p.v0[i]) / p.scale[i]);
  }

  ceres::Solver::Options so;
  if (np > 0) {
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.linear_solver_ordering = order;
  } else {  // truth mode, nothing to eliminate: a QR of the 4 n x p Jacobian
    so.linear_solver_type = ceres::DENSE_QR;
  }
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.gradient_tolerance = 1e-14;
  // The reduced system is accumulated on one thread: Ceres's parallel Schur elimination adds the
  // blocks' contributions in the order the threads reach them, which would make the result depend
  // on the thread count. The forward model, which is the cost, runs on d.threads (Batch).
  so.num_threads = 1;
  AbsoluteTolerance absolute(o.chi2_tolerance);
  if (o.chi2_tolerance > 0) so.callbacks.push_back(&absolute);
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  JointResult out;
  out.x = x;
  out.v = p.Natural(x);
  out.directions = q0;
  for (size_t j = 0; j < samples.size() && np > 0; ++j)
    out.directions[samples[j]] = {q[j][0], q[j][1], np == 3 ? q[j][2] : q0[samples[j]][2]};
  out.chi2 = 2 * summary.final_cost;  // Ceres's cost is half the sum of squares
  out.iterations = static_cast<int>(summary.iterations.size());
  out.evaluations = summary.num_residual_evaluations;
  out.jacobians = summary.num_jacobian_evaluations;
  out.converged = summary.termination_type == ceres::CONVERGENCE ||
                  summary.termination_type == ceres::USER_SUCCESS;
  out.iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE;
  out.report = summary.BriefReport();
  return out;
}

}  // namespace quadsun::diagnosis
