#include "sim/diagnosis/fit/problem.h"

#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "sim/diagnosis/fit/path.h"
#include "sim/diagnosis/fit/solvers.h"

namespace quadsun::diagnosis {
namespace {
constexpr int kCoarseSteps = 2;          // Gauss-Newton steps of a coarse sample's direction
constexpr double kDirectionStep = 1e-7;  // forward difference in a nuisance component
}  // namespace

double ClipMean(double mu, double s, double fs) {
  if (mu > 8 * s && mu < fs - 8 * s) return mu;
  const double a = -mu / s, b = (fs - mu) / s;
  return fs * (1 - Phi(b)) + mu * (Phi(b) - Phi(a)) + s * (phi(a) - phi(b));
}

std::vector<double> Problem::Natural(const Eigen::VectorXd& x) const {
  std::vector<double> v(v0.size());
  for (size_t j = 0; j < v.size(); ++j) v[j] = std::clamp(v0[j] + scale[j] * x[j], lo[j], hi[j]);
  return v;
}

SensorConfig Problem::Build(const std::vector<double>& v) const {
  SensorConfig c = base;
  c.irradiance.G_V = v[0];
  size_t o = 1;
  for (const Candidate* e : active) {
    Apply(*e, c, v.data() + o);
    o += e->params.size();
  }
  return c;
}

double Problem::Dof() const {
  const double nuis = double(NuisancePerSample()) * d->FreeSamples();
  return std::max(1.0, double(d->M) - n() - nuis);
}

void Problem::Residuals(const Eigen::VectorXd& x, const Nuisance& warm, Eigen::VectorXd& r,
                        Nuisance* solved_out, size_t* unconverged) const {
  const SensorConfig c = Build(Natural(x));
  const size_t N = d->y.size();
  r.resize(Values());
  if (d->truthless) {
    r.setZero();
    // The samples that fix their own direction, from the warm start, kept in the sensor's field.
    std::vector<size_t> fine;
    for (size_t k = 0; k < N; ++k)
      if (d->coarse.empty() || !d->coarse[k]) fine.push_back(k);
    Nuisance solved = warm;  // unplaced coarse samples keep theirs (their entries are unused)
    const size_t stopped = SolveDirections(c, fine, solved, nullptr, d->tan_bound, r);
    // The coarse ones from their pass's path through the fine directions, with its prior.
    if (!d->passes.empty()) CoarseDirections(c, solved, r);  // stopped by design: not counted
    if (solved_out) *solved_out = solved;
    if (unconverged) *unconverged = stopped;
    return;
  }
  constexpr size_t kChunk = 256;
  const long chunks = static_cast<long>((N + kChunk - 1) / kChunk);
#pragma omp parallel num_threads(d->threads)
  {
    SampleBlock b;  // the forward model's blocks, read in place
#pragma omp for schedule(static)
    for (long ch = 0; ch < chunks; ++ch) {
      const size_t k0 = ch * kChunk, m = std::min(kChunk, N - k0);
      for (size_t b0 = 0; b0 < m; b0 += kBlockPoints) {
        const size_t bn = std::min(kBlockPoints, m - b0), kb = k0 + b0;
        SimulateBlock(c, d->sun.data() + kb, bn, 0, b0, d->at.data() + kb, b);  // as before
        for (size_t k = 0; k < bn; ++k)
          for (int i = 0; i < 4; ++i) {
            const size_t e = 4 * (kb + k) + i;
            r[e] =
                d->use[e] ? (d->y[kb + k][i] - Expect(b.electronics.volts[i][k])) / d->sigma : 0.0;
          }
      }
    }
  }
}

void Problem::CoarseDirections(const SensorConfig& c, Nuisance& solved, Eigen::VectorXd& r) const {
  // A coarse sample starts from its prior's mean, in every evaluation: its solution is then a
  // smooth function of the parameters (started from the last evaluation's solution where that
  // lay within 5 sigma of the prior, the fit took twice the evaluations: dev_saturation 2859
  // against 1284). It takes kCoarseSteps Gauss-Newton steps (SolveDirections), which by design
  // stop there: they are not counted as unconverged.
  const size_t N = d->y.size();
  const int np = NuisancePerSample();
  const bool global = d->path.HasGlobal();
  std::vector<size_t> placed;
  const std::vector<DirectionPrior> priors = PathPriors(*d, d->path, solved, placed);
  for (size_t j = 0; j < placed.size(); ++j) solved[placed[j]] = priors[j].mean;
  std::vector<SampleJacobian> J(global ? placed.size() : 0);
  SolveDirections(c, placed, solved, priors.data(), INFINITY, r, global ? &J : nullptr);
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  std::vector<Eigen::Matrix3d> G(placed.size(), Eigen::Matrix3d::Zero());
  if (global) {
    // The shared spin's axis and rate x, profiled with the coarse directions to second order:
    // each sample's cost about its solution q* is |e* + J dq|^2 + |p* + P dq - P dmu|^2, dmu = G x
    // the move of its prior's mean; minimised over dq (H dq = P'P dmu, H = J'J + P'P) it is
    // -2 p*' P dmu + dmu' W dmu, W = P'P - P'P H^-1 P'P, so x solves
    // (sum G'WG + U'U) x = sum G'P'p* + U'U c, U the prior of the fine fit and c its centre: where
    // the fine directions as now solved put the axis and rate (SharedSpinShift; centred on the
    // path's own values, fitted under the model of its time, the prior held a fit to that model:
    // a detector offset fitted from 0 stopped at dy -0.017 mm for -0.02 planted, 900 in chi^2 short).
    constexpr double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      std::vector<size_t> again;
      const std::vector<DirectionPrior> moved =
          PathPriors(*d, d->path.Moved(h * Eigen::Vector3d::Unit(i)), solved, again);
      for (size_t j = 0; j < placed.size(); ++j) G[j].col(i) = (moved[j].mean - priors[j].mean) / h;
    }
    // The prior's centre where the fine directions, as now solved, put the axis and rate.
    const Eigen::Matrix3d& U = d->path.cov_U;
    const Eigen::Vector3d centre = SharedSpinShift(*d, solved);
    Eigen::Matrix3d A = U.transpose() * U;
    Eigen::Vector3d b = A * centre;
    std::vector<Eigen::Matrix3d> PtP(placed.size());
    std::vector<Eigen::LDLT<Eigen::Matrix3d>> H(placed.size());
    for (size_t j = 0; j < placed.size(); ++j) {
      const Eigen::Matrix3d P = priors[j].Over(np);
      PtP[j] = P.transpose() * P;
      Eigen::Matrix3d Hj = J[j].transpose() * J[j] + PtP[j];
      for (int i = np; i < 3; ++i) Hj(i, i) = 1;
      H[j].compute(Hj);
      const Eigen::Matrix3d W = PtP[j] - PtP[j] * H[j].solve(PtP[j]);
      A += G[j].transpose() * W * G[j];
      b += G[j].transpose() * P.transpose() * priors[j].Residual(solved[placed[j]], np);
    }
    x = A.ldlt().solve(b);
    if (!x.allFinite()) x.setZero();
    // Each sample's direction and residuals moved with it, to first order.
    for (size_t j = 0; j < placed.size(); ++j) {
      const size_t k = placed[j];
      const Eigen::Vector3d dmu = G[j] * x, dq = H[j].solve(PtP[j] * dmu);
      const Eigen::Vector4d e = r.segment<4>(4 * k) + J[j] * dq;
      for (int i = 0; i < 4; ++i)
        if (d->use[4 * k + i]) r[4 * k + i] = e[i];
      solved[k] += dq;
    }
    r.tail<3>() = U * (x - centre);
  }
  for (size_t j = 0; j < placed.size(); ++j) {
    const Eigen::Vector3d e = priors[j].Over(np) * (solved[placed[j]] - priors[j].mean - G[j] * x);
    for (int i = 0; i < np; ++i) r[4 * N + np * j + i] = e[i];
  }
}

size_t Problem::SolveDirections(const SensorConfig& c, const std::vector<size_t>& ks, Nuisance& qs,
                                const DirectionPrior* priors, double tan_bound, Eigen::VectorXd& r,
                                std::vector<SampleJacobian>* jac) const {
  // In blocks of 64 through the forward model's own noiseless chain (models/sensor_model.h), as
  // simulate runs it, vectorised over the block's points.
  const int np = NuisancePerSample();
  constexpr size_t kBlock = 64;
  const long blocks = static_cast<long>((ks.size() + kBlock - 1) / kBlock);
  size_t stopped = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(d->threads) reduction(+ : stopped)
  for (long b = 0; b < blocks; ++b) {
    const size_t j0 = b * kBlock, m = std::min(kBlock, ks.size() - j0);
    const size_t* idx = ks.data() + j0;
    std::vector<Eigen::Vector3d> q(m), sun;
    std::vector<Eigen::Vector4d> e(m);
    std::vector<double> scale;
    std::vector<Conditions> at;
    std::vector<Channels> V;
    for (size_t j = 0; j < m; ++j) q[j] = qs[idx[j]];
    auto res = [&](const Eigen::Vector3d* pts, const size_t* js, size_t n, Eigen::Vector4d* es) {
      sun.resize(n), scale.resize(n), at.resize(n), V.resize(n);
      for (size_t a = 0; a < n; ++a) {
        sun[a] = SunFromTan(pts[a][0], pts[a][1]);
        scale[a] = pts[a][2];
        at[a] = d->at[idx[js[a]]];
      }
      NoiselessSignalsMany(c, sun.data(), scale.data(), at.data(), n, V.data());
      for (size_t a = 0; a < n; ++a) {
        const size_t k = idx[js[a]];
        for (int i = 0; i < 4; ++i)
          es[a][i] = d->use[4 * k + i] ? (d->y[k][i] - Expect(V[a][i])) / d->sigma : 0.0;
      }
    };
    DirectionSolveOptions o;
    o.tan_bound = tan_bound;
    // A coarse sample: two Gauss-Newton steps from its prior's mean (within the prior the cost is
    // nearly quadratic; converged to 1e-10 they took ~5 and cost 1.5x the whole diagnosis).
    if (priors) o.max_iterations = kCoarseSteps;
    stopped +=
        SolveSampleDirections(res, q.data(), m, np, e.data(), o, priors ? priors + j0 : nullptr)
            .stopped;
    for (size_t j = 0; j < m; ++j) {
      const size_t k = idx[j];
      for (int i = 0; i < 4; ++i) r[4 * k + i] = e[j][i];
      qs[k] = q[j];
    }
    // The residuals' Jacobian at the solution, by forward differences as the solver's.
    if (jac) {
      constexpr double h = kDirectionStep;
      std::vector<Eigen::Vector3d> pts;
      std::vector<size_t> js;
      for (size_t j = 0; j < m; ++j)
        for (int i = 0; i < np; ++i) {
          Eigen::Vector3d p = q[j];
          p[i] += h;
          pts.push_back(p), js.push_back(j);
        }
      std::vector<Eigen::Vector4d> es(pts.size());
      res(pts.data(), js.data(), pts.size(), es.data());
      for (size_t a = 0; a < pts.size(); ++a) {
        SampleJacobian& J = (*jac)[j0 + js[a]];
        if (a % np == 0) J.setZero();
        J.col(int(a % np)) = (es[a] - e[js[a]]) / h;
      }
    }
  }
  return stopped;
}

Problem MakeProblem(const Data& d, const SensorConfig& base, double G,
                    const std::vector<const Candidate*>& active,
                    const std::vector<double>& values_or_empty, const SensorConfig& nominal) {
  Problem p;
  p.d = &d;
  p.base = base;
  p.active = active;
  p.keys = {kSignalKey};
  p.v0 = {G};
  p.scale = {0.01 * G};
  p.lo = {1e-6};
  p.hi = {1e6};
  for (const Candidate* e : active) {
    std::vector<double> init(e->params.size());
    if (!init.empty()) StartValues(*e, nominal, d.y_max, init.data());
    for (size_t j = 0; j < e->params.size(); ++j) {
      p.keys.push_back(e->params[j].key);
      p.v0.push_back(init[j]);
      p.scale.push_back(e->params[j].scale);
      p.lo.push_back(e->params[j].lo);
      p.hi.push_back(e->params[j].hi);
    }
  }
  for (size_t j = 0; j < values_or_empty.size(); ++j) p.v0[j] = values_or_empty[j];
  return p;
}

std::vector<Channels> ModelValues(const Problem& p, const std::vector<double>& v) {
  Eigen::VectorXd x(p.n());
  for (int j = 0; j < p.n(); ++j) x[j] = (v[j] - p.v0[j]) / p.scale[j];
  Eigen::VectorXd r;
  p.Residuals(x, r);
  std::vector<Channels> m(p.d->y.size());
  for (size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < 4; ++i) m[k][i] = p.d->y[k][i] - r[4 * k + i] * p.d->sigma;
  return m;
}

namespace {
// The expected values of every sample under c at q moved by h along component `moved` (-1: none),
// in blocks of 64 through the batched forward model.
std::vector<Channels> ValuesMoved(const Data& d, const SensorConfig& c, const Nuisance& q,
                                  int moved, double h) {
  const size_t N = d.y.size();
  std::vector<Channels> out(N);
  constexpr size_t kBlock = 64;
  const long blocks = static_cast<long>((N + kBlock - 1) / kBlock);
  auto expect = [&](double V) { return d.adc ? ClipMean(V, d.sigma, d.fs) : V; };
#pragma omp parallel for schedule(dynamic, 1) num_threads(d.threads)
  for (long b = 0; b < blocks; ++b) {
    const size_t k0 = b * kBlock, m = std::min(kBlock, N - k0);
    std::vector<Eigen::Vector3d> sun(m);
    std::vector<double> scale(m);
    for (size_t a = 0; a < m; ++a) {
      Eigen::Vector3d x = d.truthless ? q[k0 + a] : Eigen::Vector3d(0, 0, 1);
      if (moved >= 0) x[moved] += h;
      sun[a] = d.truthless ? SunFromTan(x[0], x[1]) : d.sun[k0 + a];
      scale[a] = d.truthless ? x[2] : 1.0;
    }
    NoiselessSignalsMany(c, sun.data(), scale.data(), d.at.data() + k0, m, out.data() + k0);
    for (size_t a = 0; a < m; ++a)
      for (double& v : out[k0 + a]) v = expect(v);
  }
  return out;
}
}  // namespace

std::vector<DirectionJacobian> DirectionJacobians(const Data& d, const SensorConfig& c,
                                                  const Nuisance& q) {
  std::vector<DirectionJacobian> J;
  if (!d.truthless) return J;
  const size_t N = d.y.size();
  J.assign(N, DirectionJacobian::Zero());
  constexpr double h = kDirectionStep;  // in tan alpha and in scale
  const std::vector<Channels> V0 = ValuesMoved(d, c, q, -1, 0);
  for (int c0 = 0; c0 < (d.intensity ? 3 : 2); ++c0) {
    const std::vector<Channels> V = ValuesMoved(d, c, q, c0, h);
    for (size_t k = 0; k < N; ++k) {
      if (!d.coarse.empty() && d.coarse[k]) continue;
      for (int i = 0; i < 4; ++i)
        if (d.use[4 * k + i]) J[k](i, c0) = (V[k][i] - V0[k][i]) / h;
    }
  }
  return J;
}

std::vector<Channels> ExpectedValuesAt(const Data& d, const SensorConfig& c, const Nuisance& q) {
  return ValuesMoved(d, c, q, -1, 0);
}

Nuisance SolveNuisance(const Data& d, const SensorConfig& c, const Nuisance& start) {
  Problem p = MakeProblem(d, c, c.irradiance.G_V, {}, {}, c);
  p.nuisance = start;
  Eigen::VectorXd r;
  Nuisance solved;
  p.Residuals(Eigen::VectorXd::Zero(1), start, r, &solved);
  return solved;
}

Nuisance NuisanceOf(const std::vector<Eigen::Vector3d>& s) {
  Nuisance q(s.size());
  for (size_t k = 0; k < s.size(); ++k) q[k] = {s[k].x() / s[k].z(), s[k].y() / s[k].z(), 1.0};
  return q;
}

// x0 = f(c/r), f(t) = (2/pi)(t sqrt(1 - t^2) + asin t), inverted by bisection.
Eigen::Vector3d StartDirection(const Channels& y, const SensorConfig& c) {
  const double sum = y[0] + y[1] + y[2] + y[3];
  const double x0 = ((y[1] + y[2]) - (y[0] + y[3])) / sum,
               y0 = ((y[0] + y[1]) - (y[2] + y[3])) / sum;
  auto inv = [](double q) {
    q = std::clamp(q, -0.999, 0.999);
    double a = -1, b = 1;
    for (int i = 0; i < 60; ++i) {
      const double m = 0.5 * (a + b);
      const double f = (2 / kPi) * (m * std::sqrt(1 - m * m) + std::asin(m));
      (f < q ? a : b) = m;
    }
    return 0.5 * (a + b);
  };
  const double r = 0.5 * c.optics.pinhole.diameter_mm, h = c.optics.pinhole.height_mm;
  return Eigen::Vector3d(-r * inv(x0) / h, -r * inv(y0) / h, 1.0);
}

void StartDirections(Problem& p, const std::vector<Channels>& y, const SensorConfig& c,
                     const std::function<Channels(const Channels&)>& light) {
  p.nuisance.resize(y.size());
  for (size_t k = 0; k < y.size(); ++k)
    p.nuisance[k] = StartDirection(light ? light(y[k]) : y[k], c);
}

double FineFieldTan(const SensorConfig& c) {
  const OpticsParams& o = c.optics;
  const double rho = o.pinhole.shape == PinholeShape::kRound
                         ? 0.5 * o.pinhole.diameter_mm
                         : 0.5 * std::sqrt(2.0) * o.pinhole.diameter_mm;
  double off = 0;
  if (o.detector_offset.enabled)
    off = std::max(std::abs(o.detector_offset.dx_mm), std::abs(o.detector_offset.dy_mm));
  double h = o.pinhole.height_mm;
  if (o.refraction.enabled) h -= o.refraction.window_thickness_mm * (1 - 1 / o.refraction.index);
  return kFineFieldMargin * (rho + c.layout.HalfGap() + off) / std::max(h, 1e-9);
}

}  // namespace quadsun::diagnosis
