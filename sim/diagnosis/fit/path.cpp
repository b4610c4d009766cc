#include "sim/diagnosis/fit/path.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "models/golden_section.h"
#include "sim/diagnosis/fit/noise.h"

namespace quadsun::diagnosis {
namespace {

// v rotated by `angle` about the unit vector a (Rodrigues: v cos + (a x v) sin + a (a . v)(1 - cos)),
// without building the matrix (the shared spin's paths rotate every fine direction per evaluation).
Eigen::Vector3d Rotated(const Eigen::Vector3d& a, double cos_angle, double sin_angle,
                        const Eigen::Vector3d& v) {
  return v * cos_angle + a.cross(v) * sin_angle + a * (a.dot(v) * (1 - cos_angle));
}
Eigen::Vector3d Rotated(const Eigen::Vector3d& a, double angle, const Eigen::Vector3d& v) {
  return Rotated(a, std::cos(angle), std::sin(angle), v);
}

// The basis functions of a path at time t.
void PathBasis(const Data::Pass& pass, const Data::PathModel& model, double t, double* f) {
  if (model.omega > 0) {
    const double w = model.omega * (t - pass.t_mid);
    f[0] = 1, f[1] = std::cos(w), f[2] = std::sin(w);
    return;
  }
  const double x = (t - pass.t_mid) / pass.t_half;
  double p = 1;
  for (int o = 0; o <= model.order; ++o, p *= x) f[o] = p;
}

}  // namespace

bool PassPath(const Data& d, const Data::Pass& pass, const Nuisance& q,
              const Data::PathModel& model, std::vector<Eigen::Vector4d>& coef,
              Eigen::MatrixXd* inverse_normal) {
  const int m = model.Terms();
  if (pass.fine.size() < size_t(m + 1)) return false;
  if (model.shared) {  // s_p = mean of R(-omega tau_j) s_j; the scale's mean
    Eigen::Vector4d c = Eigen::Vector4d::Zero();
    for (size_t k : pass.fine) {
      c.head<3>() +=
          Rotated(model.axis, -model.omega * (d.t[k] - pass.t_mid), SunFromTan(q[k][0], q[k][1]));
      c[3] += q[k][2];
    }
    coef.assign(1, c / double(pass.fine.size()));
    if (inverse_normal) *inverse_normal = Eigen::MatrixXd::Constant(1, 1, 1.0 / pass.fine.size());
    return true;
  }
  Eigen::MatrixXd A(pass.fine.size(), m);
  Eigen::MatrixXd B(pass.fine.size(), 4);
  double f[8];
  for (size_t j = 0; j < pass.fine.size(); ++j) {
    const size_t k = pass.fine[j];
    PathBasis(pass, model, d.t[k], f);
    for (int o = 0; o < m; ++o) A(j, o) = f[o];
    const Eigen::Vector3d s = SunFromTan(q[k][0], q[k][1]);
    B.row(j) << s.x(), s.y(), s.z(), q[k][2];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd X = qr.solve(B);
  coef.assign(m, Eigen::Vector4d::Zero());
  for (int o = 0; o < m; ++o) coef[o] = X.row(o).transpose();
  if (inverse_normal) {  // (A^T A)^-1 = P R^-1 R^-T P^T, A P = Q R
    const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(m, m).triangularView<Eigen::Upper>();
    const Eigen::MatrixXd Ri =
        R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(m, m));
    const Eigen::MatrixXd P = qr.colsPermutation();
    *inverse_normal = P * Ri * Ri.transpose() * P.transpose();
  }
  return true;
}

double Leverage(const Data::Pass& pass, const Data::PathModel& model,
                const Eigen::MatrixXd& inverse_normal, double t) {
  if (model.shared) return inverse_normal(0, 0);
  double f[8];
  PathBasis(pass, model, t, f);
  const Eigen::Map<const Eigen::VectorXd> v(f, inverse_normal.rows());
  return v.dot(inverse_normal * v);
}

Eigen::Vector3d PathAt(const Data::Pass& pass, const Data::PathModel& model,
                       const std::vector<Eigen::Vector4d>& coef, double t) {
  Eigen::Vector4d v = Eigen::Vector4d::Zero();
  if (model.shared) {
    v.head<3>() = Rotated(model.axis, model.omega * (t - pass.t_mid), coef[0].head<3>());
    v[3] = coef[0][3];
  } else {
    double f[8];
    PathBasis(pass, model, t, f);
    for (size_t o = 0; o < coef.size(); ++o) v += f[o] * coef[o];
  }
  const double z = std::max(v[2], 1e-6);
  return Eigen::Vector3d(v[0] / z, v[1] / z, v[3]);
}

void BuildPasses(Data& d) {
  const size_t N = d.y.size();
  if (std::find(d.coarse.begin(), d.coarse.end(), 1) == d.coarse.end()) {
    d.coarse.clear();
    return;
  }
  std::vector<double> steps;
  for (size_t k = 1; k < N; ++k) steps.push_back(d.t[k] - d.t[k - 1]);
  const double gap = 3 * Median(steps);
  for (size_t k0 = 0; k0 < N;) {
    size_t k1 = k0 + 1;
    while (k1 < N && d.t[k1] - d.t[k1 - 1] <= gap && d.t[k1] >= d.t[k1 - 1]) ++k1;
    Data::Pass pass;
    double f0 = 1e300, f1 = -1e300;
    for (size_t k = k0; k < k1; ++k)
      if (!d.coarse[k])
        pass.fine.push_back(k), f0 = std::min(f0, d.t[k]), f1 = std::max(f1, d.t[k]);
    const double margin = kPathReach * (f1 - f0);
    for (size_t k = k0; k < k1; ++k) {
      if (!d.coarse[k]) continue;
      if (pass.fine.size() >= 5 && d.t[k] >= f0 - margin && d.t[k] <= f1 + margin)
        pass.coarse.push_back(k);
      else {
        for (int i = 0; i < 4; ++i) d.use[4 * k + i] = 0;
        d.untested.push_back(d.y[k]);
      }
    }
    pass.t_mid = 0.5 * (f0 + f1);
    pass.t_half = std::max(0.5 * (f1 - f0), 1e-9);
    if (!pass.coarse.empty()) d.passes.push_back(std::move(pass));
    k0 = k1;
  }
}

namespace {

// Every pass's outer fifth of fine samples at each end held out, the path fitted to the rest:
// fn(pass, inner, coef, inverse_normal, k) for each held-out sample k.
template <class Fn>
void ForEachHeldOut(const Data& d, const Nuisance& q, const Data::PathModel& m, Fn fn) {
  for (const Data::Pass& pass : d.passes) {
    const size_t nf = pass.fine.size(), cut = nf / 5;
    Data::Pass inner = pass;
    inner.fine.assign(pass.fine.begin() + cut, pass.fine.end() - cut);
    std::vector<Eigen::Vector4d> coef;
    Eigen::MatrixXd inv;
    if (cut == 0 || !PassPath(d, inner, q, m, coef, &inv)) continue;
    for (size_t j = 0; j < nf; ++j)
      if (j < cut || j >= nf - cut) fn(pass, inner, coef, inv, pass.fine[j]);
  }
}

}  // namespace

double PathHoldOutError(const Data& d, const Nuisance& q, const Data::PathModel& m) {
  double err = 0;
  size_t n = 0;
  ForEachHeldOut(d, q, m,
                 [&](const Data::Pass&, const Data::Pass& inner,
                     const std::vector<Eigen::Vector4d>& coef, const Eigen::MatrixXd&, size_t k) {
                   const Eigen::Vector3d e = PathAt(inner, m, coef, d.t[k]) - q[k];
                   err += e[0] * e[0] + e[1] * e[1];
                   ++n;
                 });
  return n ? err / n : 1e300;
}

namespace {

// The fine samples' unit directions and times, by pass.
struct PassDirections {
  std::vector<std::vector<Eigen::Vector3d>> s;
  std::vector<std::vector<double>> tau;
};
PassDirections Directions(const Data& d, const Nuisance& q) {
  PassDirections p;
  for (const Data::Pass& pass : d.passes) {
    p.s.emplace_back(), p.tau.emplace_back();
    for (size_t k : pass.fine) {
      p.s.back().push_back(SunFromTan(q[k][0], q[k][1]));
      p.tau.back().push_back(d.t[k] - pass.t_mid);
    }
  }
  return p;
}

// The residuals R(omega tau_j) s_p - s_j of every fine sample, s_p profiled per pass, at
// x = (axis perturbation about a0 in its tangent plane (2), omega).
struct SharedSpinFunctor {
  typedef double Scalar;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  typedef Eigen::VectorXd InputType, ValueType;
  typedef Eigen::MatrixXd JacobianType;
  const PassDirections* p;
  Eigen::Vector3d a0, e1, e2;
  int m;
  int inputs() const { return 3; }
  int values() const { return m; }
  Eigen::Vector3d Axis(const Eigen::VectorXd& x) const {
    return (a0 + x[0] * e1 + x[1] * e2).normalized();
  }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    const Eigen::Vector3d a = Axis(x);
    f.resize(m);
    int o = 0;
    std::vector<double> cs, sn;  // each sample's rotation's cosine and sine, once
    for (size_t i = 0; i < p->s.size(); ++i) {
      const auto& s = p->s[i];
      const auto& tau = p->tau[i];
      cs.resize(s.size()), sn.resize(s.size());
      Eigen::Vector3d sp = Eigen::Vector3d::Zero();
      for (size_t j = 0; j < s.size(); ++j) {
        cs[j] = std::cos(x[2] * tau[j]), sn[j] = std::sin(x[2] * tau[j]);
        sp += Rotated(a, cs[j], -sn[j], s[j]);
      }
      sp /= std::max<double>(1, s.size());
      for (size_t j = 0; j < s.size(); ++j) {
        f.segment<3>(o) = Rotated(a, cs[j], sn[j], sp) - s[j];
        o += 3;
      }
    }
    return 0;
  }
};

// The functor over all of p's fine directions, its axis perturbed about `axis`.
SharedSpinFunctor SpinAbout(const PassDirections& p, const Eigen::Vector3d& axis) {
  SharedSpinFunctor f;
  f.p = &p, f.a0 = axis, f.m = 0;
  for (const auto& s : p.s) f.m += 3 * int(s.size());
  f.e1 = axis.unitOrthogonal(), f.e2 = axis.cross(f.e1);
  return f;
}

// The residuals r and their forward-difference Jacobian J in PathModel::Moved's parameters at the
// spin (axis, omega).
void SpinLinearised(const PassDirections& p, const Eigen::Vector3d& axis, double omega,
                    Eigen::MatrixXd& J, Eigen::VectorXd& r) {
  const SharedSpinFunctor f = SpinAbout(p, axis);
  Eigen::VectorXd x0(3);
  x0 << 0, 0, omega;
  J.resize(f.m, 3);
  Eigen::NumericalDiff<SharedSpinFunctor> nd(f);
  nd.df(x0, J);
  f(x0, r);
}

}  // namespace

bool SharedSpin(const Data& d, const Nuisance& q, Data::PathModel& out) {
  const PassDirections p = Directions(d, q);
  // The axis: every pass's directions lie in a plane normal to it (a small circle about it).
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  int m = 0;
  for (const auto& s : p.s) {
    if (s.size() < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : s) mean += v;
    mean /= double(s.size());
    for (const auto& v : s) scatter += (v - mean) * (v - mean).transpose();
    m += 3 * int(s.size());
  }
  if (m < 30) return false;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter);
  Eigen::Vector3d a = es.eigenvectors().col(0);
  // The rate: ds/dt = omega a x s between neighbouring fine samples, by least squares.
  double num = 0, den = 0;
  for (size_t i = 0; i < p.s.size(); ++i)
    for (size_t j = 1; j < p.s[i].size(); ++j) {
      const double dt = p.tau[i][j] - p.tau[i][j - 1];
      const Eigen::Vector3d w = a.cross(0.5 * (p.s[i][j] + p.s[i][j - 1]));
      num += dt * w.dot(p.s[i][j] - p.s[i][j - 1]);
      den += dt * dt * w.squaredNorm();
    }
  if (!(den > 0) || num == 0) return false;
  double omega = num / den;
  if (omega < 0) a = -a, omega = -omega;
  // Refined on every fine direction (axis and rate common, s_p per pass).
  const SharedSpinFunctor f = SpinAbout(p, a);
  Eigen::VectorXd x(3);
  x << 0, 0, omega;
  Eigen::NumericalDiff<SharedSpinFunctor> nd(f);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<SharedSpinFunctor>> lm(nd);
  lm.parameters.maxfev = 200;
  lm.minimize(x);
  if (!(x[2] > 0) || !x.allFinite()) return false;
  out = Data::PathModel();
  out.shared = true;
  out.omega = x[2];
  out.axis = f.Axis(x);
  // The covariance of the fit, in Moved's parameters about the fitted axis (the residuals' own
  // variance, the passes' directions profiled: 3 per pass and the 3 parameters fitted).
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  SpinLinearised(p, out.axis, out.omega, J, r);
  // Unit vectors' residuals have 2 free components of their 3.
  const double dof = 2.0 / 3.0 * double(f.m) - 3.0 * double(p.s.size()) - 3;
  if (!(dof > 0)) return true;  // no prior for the axis and rate: they are not profiled
  const Eigen::Matrix3d cov = (r.squaredNorm() / dof) * (J.transpose() * J).inverse();
  const Eigen::LLT<Eigen::Matrix3d> llt(cov.inverse());
  if (cov.allFinite() && !cov.isZero() && llt.info() == Eigen::Success) out.cov_U = llt.matrixU();
  return true;
}

Eigen::Vector3d SharedSpinShift(const Data& d, const Nuisance& q) {
  if (!d.path.shared) return Eigen::Vector3d::Zero();
  const PassDirections p = Directions(d, q);
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  SpinLinearised(p, d.path.axis, d.path.omega, J, r);
  const Eigen::Vector3d step = -(J.transpose() * J).ldlt().solve(J.transpose() * r);
  return step.allFinite() ? step : Eigen::Vector3d::Zero();
}

Data::PathModel ChoosePath(const Data& d, const Nuisance& q) {
  Data::PathModel best;
  double best_err = 1e300;
  for (int order = 1; order <= 3; ++order) {
    Data::PathModel m;
    m.order = order;
    const double e = PathHoldOutError(d, q, m);
    if (e < best_err) best_err = e, best = m;
  }
  double span = 0;
  for (const Data::Pass& p : d.passes) span = std::max(span, 2 * p.t_half);
  if (!(span > 0)) return best;
  auto err_at = [&](double ln_w) {
    Data::PathModel m;
    m.omega = std::exp(ln_w);
    return PathHoldOutError(d, q, m);
  };
  const double lo = std::log(0.02 * kPi / span), hi = std::log(10 * kPi / span);
  double best_ln = lo, best_scan = 1e300;
  for (int i = 0; i <= 90; ++i) {
    const double x = lo + (hi - lo) * i / 90, e = err_at(x);
    if (e < best_scan) best_scan = e, best_ln = x;
  }
  const double step = (hi - lo) / 90;
  const double ln_w = GoldenMin(err_at, best_ln - step, best_ln + step), spin_err = err_at(ln_w);
  if (spin_err < best_err)
    best = Data::PathModel(), best.omega = std::exp(ln_w), best_err = spin_err;
  Data::PathModel shared;
  if (SharedSpin(d, q, shared) && PathHoldOutError(d, q, shared) < best_err) best = shared;
  return best;
}

namespace {

// Adds the squared residuals of a pass's fine directions about its path under m to sum, per
// component; false (nothing added) when the path cannot be fitted.
bool PassScatter(const Data& d, const Data::Pass& pass, const Nuisance& q, const Data::PathModel& m,
                 Eigen::Vector3d& sum) {
  std::vector<Eigen::Vector4d> coef;
  if (!PassPath(d, pass, q, m, coef)) return false;
  for (size_t k : pass.fine) sum += (PathAt(pass, m, coef, d.t[k]) - q[k]).cwiseAbs2();
  return true;
}

}  // namespace

bool DropPathlessPasses(Data& d, const Nuisance& q) {
  bool dropped = false;
  std::vector<Data::Pass> kept;
  for (Data::Pass& pass : d.passes) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    PassScatter(d, pass, q, d.path, sum);
    if (std::sqrt((sum[0] + sum[1]) / (2.0 * pass.fine.size())) <= kPathlessTan) {
      kept.push_back(std::move(pass));
      continue;
    }
    for (size_t k : pass.coarse) {
      for (int i = 0; i < 4; ++i) d.use[4 * k + i] = 0;
      d.untested.push_back(d.y[k]);
    }
    dropped = true;
  }
  d.passes = std::move(kept);
  d.M = std::count(d.use.begin(), d.use.end(), 1);
  return dropped;
}

void PathErrors(Data& d, const Nuisance& q) {
  const Data::PathModel& m = d.path;
  // The fine directions' scatter about their pass's path, pooled.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double dof = 0;
  for (const Data::Pass& pass : d.passes) {
    if (!PassScatter(d, pass, q, m, sum)) continue;
    dof += double(pass.fine.size()) - m.Terms();
  }
  if (!(dof > 0)) return;
  d.path_var = (sum / dof).cwiseMax(Eigen::Vector3d::Constant(1e-14));
  // The held-out ends against what the scatter and the leverage predict: per component the excess
  // y = e^2 - var (1 + lev) as a var lev + D tau^2, a, D >= 0 (least squares).
  Eigen::Matrix3d S[3];  // per component: the normal equations of (var lev, tau^2 | y)
  for (Eigen::Matrix3d& m3 : S) m3.setZero();
  ForEachHeldOut(
      d, q, m,
      [&](const Data::Pass& pass, const Data::Pass& inner, const std::vector<Eigen::Vector4d>& coef,
          const Eigen::MatrixXd& inv, size_t k) {
        const Eigen::Vector3d e = PathAt(inner, m, coef, d.t[k]) - q[k];
        const double lev = Leverage(inner, m, inv, d.t[k]), tau2 = std::pow(d.t[k] - pass.t_mid, 2);
        for (int c = 0; c < 3; ++c) {
          const Eigen::Vector3d row(d.path_var[c] * lev, tau2,
                                    e[c] * e[c] - d.path_var[c] * (1 + lev));
          S[c] += row * row.transpose();
        }
      });
  for (int c = 0; c < 3; ++c) {
    const Eigen::Matrix3d& N = S[c];
    double a = 0, D = 0;
    const double det = N(0, 0) * N(1, 1) - N(0, 1) * N(0, 1);
    if (det > 1e-12 * N(0, 0) * N(1, 1)) {
      a = (N(1, 1) * N(0, 2) - N(0, 1) * N(1, 2)) / det;
      D = (N(0, 0) * N(1, 2) - N(0, 1) * N(0, 2)) / det;
    }
    if (!(a >= 0 && D >= 0)) {  // one of them at its bound: the other alone
      const double a1 = N(0, 0) > 0 ? std::max(0.0, N(0, 2) / N(0, 0)) : 0,
                   D1 = N(1, 1) > 0 ? std::max(0.0, N(1, 2) / N(1, 1)) : 0;
      const auto sse = [&](double x, double z) {  // y'y omitted: the same for both
        return x * x * N(0, 0) + z * z * N(1, 1) + 2 * x * z * N(0, 1) - 2 * x * N(0, 2) -
               2 * z * N(1, 2);
      };
      if (sse(a1, 0) <= sse(0, D1))
        a = a1, D = 0;
      else
        a = 0, D = D1;
    }
    d.path_kappa[c] = 1 + a;
    d.path_drift[c] = D;
  }
}

std::vector<DirectionPrior> PathPriors(const Data& d, const Data::PathModel& m, const Nuisance& q,
                                       std::vector<size_t>& placed) {
  placed.clear();
  std::vector<DirectionPrior> priors;
  for (const Data::Pass& pass : d.passes) {
    std::vector<Eigen::Vector4d> coef;
    Eigen::MatrixXd inv;
    const bool path = PassPath(d, pass, q, m, coef, &inv);
    for (size_t k : pass.coarse) {
      placed.push_back(k);
      DirectionPrior p;
      if (!path) {  // not built so (BuildPasses): no prior, the sample's own start
        p.mean = q[k];
        priors.push_back(p);
        continue;
      }
      p.mean = PathAt(pass, m, coef, d.t[k]);
      if (!d.intensity) p.mean[2] = 1;
      const double lev = Leverage(pass, m, inv, d.t[k]), tau2 = std::pow(d.t[k] - pass.t_mid, 2);
      const Eigen::Vector3d var = d.path_kappa.cwiseProduct(d.path_var) * lev + d.path_drift * tau2;
      for (int c = 0; c < 3; ++c)
        p.L(c, c) = 1 / std::sqrt(std::max({var[c], d.path_var[c], 1e-30}));
      priors.push_back(p);
    }
  }
  return priors;
}

}  // namespace quadsun::diagnosis
