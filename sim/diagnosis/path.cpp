#include "sim/diagnosis/path.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "models/golden_section.h"
#include "sim/diagnosis/noise.h"

namespace quadsun::diagnosis {
namespace {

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
              const Data::PathModel& model, std::vector<Eigen::Vector4d>& coef) {
  const int m = model.Terms();
  if (pass.fine.size() < size_t(m + 1)) return false;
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
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(B);
  coef.assign(m, Eigen::Vector4d::Zero());
  for (int o = 0; o < m; ++o) coef[o] = X.row(o).transpose();
  return true;
}

Eigen::Vector3d PathAt(const Data::Pass& pass, const Data::PathModel& model,
                       const std::vector<Eigen::Vector4d>& coef, double t) {
  double f[8];
  PathBasis(pass, model, t, f);
  Eigen::Vector4d v = Eigen::Vector4d::Zero();
  for (size_t o = 0; o < coef.size(); ++o) v += f[o] * coef[o];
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
    const double margin = 0.1 * (f1 - f0);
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

double PathHoldOutError(const Data& d, const Nuisance& q, const Data::PathModel& m) {
  double err = 0;
  size_t n = 0;
  for (const Data::Pass& pass : d.passes) {
    const size_t nf = pass.fine.size(), cut = nf / 5;
    Data::Pass inner = pass;
    inner.fine.assign(pass.fine.begin() + cut, pass.fine.end() - cut);
    std::vector<Eigen::Vector4d> coef;
    if (cut == 0 || !PassPath(d, inner, q, m, coef)) continue;
    for (size_t j = 0; j < nf; ++j) {
      if (j >= cut && j < nf - cut) continue;
      const size_t k = pass.fine[j];
      const Eigen::Vector3d e = PathAt(inner, m, coef, d.t[k]) - q[k];
      err += e[0] * e[0] + e[1] * e[1];
      ++n;
    }
  }
  return n ? err / n : 1e300;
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
  const double lo = std::log(0.2 * kPi / span), hi = std::log(10 * kPi / span);
  double best_ln = lo, best_scan = 1e300;
  for (int i = 0; i <= 60; ++i) {
    const double x = lo + (hi - lo) * i / 60, e = err_at(x);
    if (e < best_scan) best_scan = e, best_ln = x;
  }
  const double step = (hi - lo) / 60;
  const double ln_w = GoldenMin(err_at, best_ln - step, best_ln + step);
  if (err_at(ln_w) < best_err) best.omega = std::exp(ln_w);
  return best;
}

void CoarseSigma(Data& d, const SensorConfig& c, const Nuisance& qs, double var_dir) {
  d.coarse_sigma.assign(4 * d.y.size(), d.sigma);
  constexpr double h = 1e-6;
  for (const Data::Pass& pass : d.passes)
    for (size_t k : pass.coarse) {
      const Eigen::Vector3d& q = qs[k];
      const Conditions& at = d.at[k];
      const Channels V0 = NoiselessSignals(c, SunFromTan(q[0], q[1]), q[2], at),
                     Vu = NoiselessSignals(c, SunFromTan(q[0] + h, q[1]), q[2], at),
                     Vv = NoiselessSignals(c, SunFromTan(q[0], q[1] + h), q[2], at);
      for (int i = 0; i < 4; ++i) {
        const double gu = (Vu[i] - V0[i]) / h, gv = (Vv[i] - V0[i]) / h;
        d.coarse_sigma[4 * k + i] = std::sqrt(d.sigma * d.sigma + var_dir * (gu * gu + gv * gv));
      }
    }
}

std::vector<Channels> ForLocate(const Data& d, std::vector<Channels> m) {
  if (d.coarse_sigma.empty()) return m;
  for (size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < 4; ++i)
      m[k][i] = d.y[k][i] - (d.y[k][i] - m[k][i]) * d.sigma / d.coarse_sigma[4 * k + i];
  return m;
}

}  // namespace quadsun::diagnosis
