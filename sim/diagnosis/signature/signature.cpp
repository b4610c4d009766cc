#include "sim/diagnosis/signature/signature.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/diagnosis/fit/noise.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/policy.h"
#include "sim/io/sun_angles.h"

namespace quadsun::diagnosis {
namespace {

constexpr int kFolds = 5;
constexpr size_t kFoldBlock = 16;  // consecutive samples per fold block
constexpr double kPenalty = 1e-4;  // second-difference penalty, relative to the mean diagonal
constexpr double kMinNorm =
    1e-6;  // truthless: weight of the function's own size (ProjectedAccumulations)
constexpr int kComplexity1[] = {4, 6, 9, 14};  // B-spline coefficients, 1-D
constexpr int kComplexity2[] = {4, 6, 9, 13};  // per axis, direction
// Runs of samples: a step longer than kJump median steps, a time gap over kJump median gaps or a
// turn sharper than kTurnCos (cosine between consecutive steps) starts a new run; runs make the
// held-out blocks when there are at least kMinRuns of them with a median length of kMinRunLength.
constexpr double kJump = 4, kTurnCos = 0.5;
constexpr size_t kMinRuns = 2 * kFolds, kMinRunLength = 4;
// Tiles per axis of the direction field (2-D), bands along a line (1-D), spans of the order.
constexpr int kTiles2 = 8, kBands = 20;

// Whether a function of variable v reads the modelled signals (so a change of G moves its x).
bool ReadsTheModel(SignatureVariable v) {
  return v == SignatureVariable::kLevel || v == SignatureVariable::kOtherChannel ||
         v == SignatureVariable::kRate;
}

// The common gain's column at entry (k, i) of a function of variable v: the light's part of the
// model (SignatureData::light); m - V_0 for a function that reads the modelled signals, whose
// gain stays a term after them (WithSignatures).
double Light(const SignatureData& d, SignatureVariable v, size_t k, int i) {
  return d.light.empty() || ReadsTheModel(v) ? d.model[k][i] - d.reference_V : d.light[k][i];
}

double MinGain(double M) {
  return kPolicy.min_gain_base + kPolicy.min_gain_per_root_entry * std::sqrt(M);
}

struct Folds {
  std::vector<int> of;  // per sample
  ValidationBlocks blocks = ValidationBlocks::kLines;
  size_t count = 0;
};

// The held-out blocks from the recording's shape (signature.h): runs, else tiles, else spans.
Folds ShapeFolds(const SignatureData& d) {
  const size_t N = d.y.size();
  Folds f;
  f.of.assign(N, 0);
  // Runs: consecutive samples along a smooth path.
  std::vector<double> steps, gaps;
  for (size_t k = 1; k < N; ++k) {
    const double s = (d.tan[k] - d.tan[k - 1]).norm();
    if (s > 1e-12) steps.push_back(s);
    if (!d.t.empty() && d.t[k] > d.t[k - 1]) gaps.push_back(d.t[k] - d.t[k - 1]);
  }
  const double step = Median(steps), gap = Median(gaps);
  std::vector<size_t> run(N, 0);
  size_t runs = N ? 1 : 0;
  Eigen::Vector2d last_step(0, 0);  // the run's last nonzero step (0: none yet)
  for (size_t k = 1; k < N; ++k) {
    const Eigen::Vector2d st = d.tan[k] - d.tan[k - 1];
    const double s = st.norm();
    bool jump = (step > 0 && s > kJump * step) ||
                (!d.t.empty() && gap > 0 && d.t[k] - d.t[k - 1] > kJump * gap);
    if (!jump && s > 1e-12 && last_step.norm() > 0)
      jump = st.dot(last_step) < kTurnCos * s * last_step.norm();
    if (jump)
      ++runs, last_step.setZero();
    else if (s > 1e-12)
      last_step = st;
    run[k] = runs - 1;
  }
  std::vector<double> lengths(runs, 0);
  for (size_t k = 0; k < N; ++k) ++lengths[run[k]];
  const double longest = runs ? *std::max_element(lengths.begin(), lengths.end()) : 0;
  if (runs >= kMinRuns && Median(lengths) >= kMinRunLength && longest <= double(N) / kFolds) {
    for (size_t k = 0; k < N; ++k) f.of[k] = int(run[k] % kFolds);
    f.blocks = ValidationBlocks::kLines, f.count = runs;
    return f;
  }
  // Tiles of the direction field: 2-D when it spans both axes, bands along the longer one else.
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Eigen::Vector2d& u : d.tan) lo = lo.cwiseMin(u), hi = hi.cwiseMax(u);
  const Eigen::Vector2d ext = N ? Eigen::Vector2d(hi - lo) : Eigen::Vector2d(0, 0);
  const double big = ext.maxCoeff();
  if (big > 1e-6) {
    const bool two_d = ext.minCoeff() > 0.02 * big;
    const int n = two_d ? kTiles2 : kBands;
    auto cell = [&](double x, int a) {
      return ext[a] > 0 ? std::min(n - 1, int((x - lo[a]) / ext[a] * n)) : 0;
    };
    std::vector<uint8_t> seen(size_t(n) * n, 0);
    for (size_t k = 0; k < N; ++k) {
      const int i = cell(d.tan[k][0], 0), j = cell(d.tan[k][1], 1);
      // Neighbouring tiles in different folds: (i + 2 j) mod 5 is a Latin pattern.
      f.of[k] = two_d ? (i + 2 * j) % kFolds : (ext[0] >= ext[1] ? i : j) % kFolds;
      seen[size_t(j) * n + i] = 1;
    }
    f.count = std::count(seen.begin(), seen.end(), 1);
    if (f.count >= size_t(kFolds)) {
      f.blocks = ValidationBlocks::kTiles;
      return f;
    }
  }
  // Spans of the sample order (time).
  for (size_t k = 0; k < N; ++k) f.of[k] = int((k * kBands / std::max<size_t>(N, 1)) % kFolds);
  f.blocks = ValidationBlocks::kSpans, f.count = std::min<size_t>(N, kBands);
  return f;
}

// Interleaved blocks of kFoldBlock consecutive samples dealt round-robin (interpolation).
std::vector<int> InterleavedFolds(size_t N) {
  std::vector<int> of(N);
  for (size_t k = 0; k < N; ++k) of[k] = int((k / kFoldBlock) % kFolds);
  return of;
}

// A basis row's nonzero entries: 4 in 1-D, 16 for direction.
struct SparseRow {
  int n = 0;
  int idx[16];
  double val[16];
  double Dot(const Eigen::VectorXd& c) const {
    double s = 0;
    for (int a = 0; a < n; ++a) s += val[a] * c[idx[a]];
    return s;
  }
};

// The explanatory variable of every entry, prepared once.
struct Prepared {
  const SignatureData* d = nullptr;
  size_t N = 0;
  std::vector<double> time, rate;  // time per sample; rate per entry (4 per sample)
  double range[6][2] = {};         // per variable: the range of x (direction: u)
  double v_range[2] = {};          // direction: the range of v
  Folds folds;                     // the held-out blocks (ShapeFolds)
  std::vector<int> interleaved;    // interleaved blocks, the winner's second score
  // Truthless: per sample Q_k = I - E_k (E_k^T E_k)^-1 E_k^T over its used entries (0 rows and
  // columns for the unused), what its residuals show of a function once its direction moves with
  // it (signature.h); empty when the directions are the truth.
  std::vector<Eigen::Matrix4d> Q;
  std::vector<Eigen::Matrix<double, 3, 4>> R;  // Q_k = D_k - R_k^T R_k, R_k = L^-1 E_k^T
  bool Projected() const { return !Q.empty(); }
};

double X(const Prepared& p, SignatureVariable v, size_t k, int i, int source) {
  const SignatureData& d = *p.d;
  switch (v) {
    case SignatureVariable::kLevel:
      return d.model[k][i];
    case SignatureVariable::kTime:
      return p.time[k];
    case SignatureVariable::kTemperature:
      return d.T[k];
    case SignatureVariable::kRate:
      return p.rate[4 * k + i];
    case SignatureVariable::kOtherChannel:
      return d.model[k][source];
    case SignatureVariable::kDirection:
      return d.tan[k][0];
  }
  return 0;
}

Prepared Prepare(const SignatureData& d) {
  Prepared p;
  p.d = &d;
  p.N = d.y.size();
  p.time.resize(p.N);
  for (size_t k = 0; k < p.N; ++k) p.time[k] = d.t.empty() ? double(k) : d.t[k];
  p.rate.assign(4 * p.N, 0.0);
  const std::vector<Channels> rate = SignalRatesAlong(d.model, d.t);  // models/empirical.h
  for (size_t k = 0; k < p.N; ++k)
    for (int i = 0; i < 4; ++i) p.rate[4 * k + i] = rate[k][i];
  for (auto& r : p.range) r[0] = 1e300, r[1] = -1e300;
  p.v_range[0] = 1e300, p.v_range[1] = -1e300;
  for (size_t k = 0; k < p.N; ++k)
    for (int i = 0; i < 4; ++i) {
      if (!d.use[4 * k + i]) continue;
      for (int v = 0; v < 6; ++v) {
        const auto var = SignatureVariable(v);
        if (var == SignatureVariable::kTemperature && d.T.empty()) continue;
        const double x = X(p, var, k, i, i);
        p.range[v][0] = std::min(p.range[v][0], x);
        p.range[v][1] = std::max(p.range[v][1], x);
      }
      p.v_range[0] = std::min(p.v_range[0], d.tan[k][1]);
      p.v_range[1] = std::max(p.v_range[1], d.tan[k][1]);
    }
  p.folds = ShapeFolds(d);
  p.interleaved = InterleavedFolds(p.N);
  if (!d.direction_jacobian.empty()) {
    p.Q.resize(p.N), p.R.resize(p.N);
    for (size_t k = 0; k < p.N; ++k) {
      const Eigen::Matrix<double, 4, 3>& E = d.direction_jacobian[k];
      Eigen::Matrix4d D = Eigen::Matrix4d::Zero();
      for (int i = 0; i < 4; ++i) D(i, i) = d.use[4 * k + i] ? 1.0 : 0.0;
      Eigen::Matrix3d EtE = E.transpose() * E;
      for (int c = 0; c < 3; ++c)  // a component the sample does not solve (zero column)
        if (!(EtE(c, c) > 0)) EtE.row(c).setZero(), EtE.col(c).setZero(), EtE(c, c) = 1;
      p.R[k] = EtE.llt().matrixL().solve(E.transpose());  // E^T E = L L^T
      p.Q[k] = D - p.R[k].transpose() * p.R[k];
    }
  }
  return p;
}

// A candidate: variable, form, scope (common; one channel; each its own) and complexity.
struct Trial {
  SignatureVariable variable;
  SignatureForm form;
  int channel = -1;  // >= 0: that channel alone
  bool common = false;
  int source = -1;
  int nb = 4;
  int P() const { return variable == SignatureVariable::kDirection ? nb * nb : nb; }
  int Functions() const { return common || channel >= 0 ? 1 : 4; }
  bool InScope(int i) const { return channel < 0 || i == channel; }
  int Function(int i) const { return common || channel >= 0 ? 0 : i; }
  // The common gain is fitted with a one-channel function, which the channels outside it anchor,
  // and with an additive function common to all, which is the same on every channel at a sample
  // where their light is not. With each channel its own function it has no anchor (each can take
  // any part of it), nor with a common multiplicative one (a constant function is a gain).
  bool FitsGain() const { return channel >= 0 || (common && form == SignatureForm::kAdditive); }
};

// Fitted coefficients of a trial (its functions' and the common gain when fitted).
double Parameters(const Trial& t) { return double(t.P()) * t.Functions() + (t.FitsGain() ? 1 : 0); }

// The basis row of entry (k, i), multiplied by the model for a multiplicative form; the ranges of
// x are the fitted signature's when given, else the data's.
SparseRow Row(const Prepared& p, const Trial& t, const Signature* fit, size_t k, int i) {
  const SignatureData& d = *p.d;
  const int v = int(t.variable);
  const double lo = fit ? fit->lo : p.range[v][0], hi = fit ? fit->hi : p.range[v][1];
  SparseRow row;
  if (t.variable == SignatureVariable::kDirection) {
    double bu[4], bv[4];
    const double lo2 = fit ? fit->lo2 : p.v_range[0], hi2 = fit ? fit->hi2 : p.v_range[1];
    const int ju = CubicBsplineBasis(d.tan[k][0], lo, hi, t.nb, bu);
    const int jv = CubicBsplineBasis(d.tan[k][1], lo2, hi2, t.nb, bv);
    for (int a = 0; a < 4; ++a)
      for (int c = 0; c < 4; ++c) {
        row.idx[row.n] = (ju + a) * t.nb + jv + c;
        row.val[row.n++] = bu[a] * bv[c];
      }
  } else {
    const int j = CubicBsplineBasis(X(p, t.variable, k, i, t.source), lo, hi, t.nb, row.val);
    row.n = 4;
    for (int a = 0; a < 4; ++a) row.idx[a] = j + a;
  }
  if (t.form == SignatureForm::kMultiplicative)
    for (int a = 0; a < row.n; ++a) row.val[a] *= d.model[k][i] - d.reference_V;
  return row;
}

void Accumulate(const SparseRow& row, double r, Eigen::MatrixXd& A, Eigen::VectorXd& b) {
  for (int a = 0; a < row.n; ++a) {
    b[row.idx[a]] += row.val[a] * r;
    for (int c = 0; c < row.n; ++c) A(row.idx[a], row.idx[c]) += row.val[a] * row.val[c];
  }
}

// The penalty: second differences of the coefficients (along both axes for direction).
Eigen::MatrixXd Penalty(const Trial& t) {
  const int P = t.P();
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(P, P);
  auto add = [&](int a, int b, int c) {  // (x_a - 2 x_b + x_c)^2
    const int idx[3] = {a, b, c};
    const double w[3] = {1, -2, 1};
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) R(idx[p], idx[q]) += w[p] * w[q];
  };
  if (t.variable == SignatureVariable::kDirection) {
    for (int a = 0; a < t.nb; ++a)
      for (int c = 0; c + 2 < t.nb; ++c) {
        add(a * t.nb + c, a * t.nb + c + 1, a * t.nb + c + 2);
        add(c * t.nb + a, (c + 1) * t.nb + a, (c + 2) * t.nb + a);
      }
  } else {
    for (int j = 0; j + 2 < P; ++j) add(j, j + 1, j + 2);
  }
  return R;
}

// The penalised system of one function, factorised once for its right-hand sides.
Eigen::LDLT<Eigen::MatrixXd> Factor(const Eigen::MatrixXd& A, const Eigen::MatrixXd& R) {
  const double mean_diag = std::max(A.trace() / A.rows(), 1e-300);
  Eigen::MatrixXd M = A + kPenalty * mean_diag * R;
  M.diagonal().array() += 1e-10 * mean_diag;
  return M.ldlt();
}

struct Scored {
  Trial t;
  double gain = -1e300;
};

// The normal equations of trial t on residuals r (4 per sample), per function and fold: index
// function * kFolds + fold. Besides the functions' coefficients a one-channel trial fits one
// common relative gain a (the column m_ki on every used entry, in scope or not: the baseline's G
// was pulled by the very mismatch the signature models, e.g. a dead channel's; Trial::FitsGain):
// c couples it to a function's coefficients, g = sum m^2 and h = sum m r per fold (all 0 without
// the gain, which is then 0). Every entry's basis row uses the
// data's ranges of x, which the fitted signature keeps.
struct NormalEquations {
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::VectorXd> b, c;
  double g[kFolds] = {}, h[kFolds] = {};
};
NormalEquations Accumulations(const Prepared& p, const Trial& t, const std::vector<double>& r,
                              const std::vector<int>& folds) {
  const SignatureData& d = *p.d;
  const int P = t.P(), F = t.Functions();
  NormalEquations n{std::vector<Eigen::MatrixXd>(F * kFolds, Eigen::MatrixXd::Zero(P, P)),
                    std::vector<Eigen::VectorXd>(F * kFolds, Eigen::VectorXd::Zero(P)),
                    std::vector<Eigen::VectorXd>(F * kFolds, Eigen::VectorXd::Zero(P))};
  for (size_t k = 0; k < p.N; ++k) {
    const int fold = folds[k];
    for (int i = 0; i < 4; ++i) {
      if (!d.use[4 * k + i]) continue;
      const double m = t.FitsGain() ? Light(d, t.variable, k, i) : 0.0, e = r[4 * k + i];
      n.g[fold] += m * m;
      n.h[fold] += m * e;
      if (!t.InScope(i)) continue;
      const int q = t.Function(i) * kFolds + fold;
      const SparseRow row = Row(p, t, nullptr, k, i);
      Accumulate(row, e, n.A[q], n.b[q]);
      for (int a = 0; a < row.n; ++a) n.c[q][row.idx[a]] += row.val[a] * m;
    }
  }
  return n;
}

// The trial's least-squares solution on the folds other than `skip` (-1: on all): each function's
// coefficients and the common gain, by the Schur complement of the block-arrow system
//   [A_f  c_f] [beta_f]   [b_f]
//   [c_f'  g ] [  a   ] = [ h ]   (the last row summed over the functions).
void SolveFolds(const NormalEquations& n, const Trial& t, const Eigen::MatrixXd& R, int skip,
                std::vector<Eigen::VectorXd>& beta, double& a) {
  const int P = t.P(), F = t.Functions();
  double g = 0, h = 0;
  for (int q = 0; q < kFolds; ++q)
    if (q != skip) g += n.g[q], h += n.h[q];
  std::vector<Eigen::VectorXd> u(F), w(F);
  double num = h, den = g;
  for (int f = 0; f < F; ++f) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(P, P);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(P), c = Eigen::VectorXd::Zero(P);
    for (int q = 0; q < kFolds; ++q) {
      if (q == skip) continue;
      A += n.A[f * kFolds + q];
      b += n.b[f * kFolds + q];
      c += n.c[f * kFolds + q];
    }
    const Eigen::LDLT<Eigen::MatrixXd> L = Factor(A, R);
    u[f] = L.solve(b);
    w[f] = L.solve(c);
    num -= c.dot(u[f]);
    den -= c.dot(w[f]);
  }
  // A form that can itself be a constant gain (multiplicative, common) makes the system singular:
  // the small ridge then gives the gain to the function.
  a = g > 0 ? num / std::max(den + 1e-6 * g, 1e-300) : 0.0;
  beta.resize(F);
  for (int f = 0; f < F; ++f) beta[f] = u[f] - a * w[f];
}

double ProjectedHeldOutGain(const Prepared& p, const Trial& t, const std::vector<double>& r,
                            const std::vector<int>& folds, std::vector<double>* per_function,
                            std::vector<Eigen::VectorXd>* coef, double* scale);

// The held-out gain of trial t, in units of sigma^2, on the blocks `folds`; `per_function`
// (when given) receives each function's share (the common gain's terms in none: with more than
// one function there is no common gain), and `coef` (when given) each function's coefficients and
// the common gain fitted on all entries.
double HeldOutGain(const Prepared& p, const Trial& t, const std::vector<double>& r,
                   const std::vector<int>& folds, std::vector<double>* per_function = nullptr,
                   std::vector<Eigen::VectorXd>* coef = nullptr, double* scale = nullptr) {
  if (p.Projected()) return ProjectedHeldOutGain(p, t, r, folds, per_function, coef, scale);
  const NormalEquations n = Accumulations(p, t, r, folds);
  const int F = t.Functions();
  const Eigen::MatrixXd R = Penalty(t);
  const double s2 = p.d->sigma * p.d->sigma;
  double gain = 0;
  if (per_function) per_function->assign(F, 0.0);
  std::vector<Eigen::VectorXd> beta;
  double a = 0;
  for (int q = 0; q < kFolds; ++q) {
    SolveFolds(n, t, R, q, beta, a);
    // sum over the fold's entries of 2 pred r - pred^2, pred = row . beta_f + a m
    gain += 2 * a * n.h[q] - a * a * n.g[q];
    for (int f = 0; f < F; ++f) {
      const Eigen::MatrixXd& Aq = n.A[f * kFolds + q];
      const double fit = beta[f].dot(n.b[f * kFolds + q]),
                   sq = beta[f].dot(Aq * beta[f]) + 2 * a * beta[f].dot(n.c[f * kFolds + q]);
      gain += 2 * fit - sq;
      if (per_function) (*per_function)[f] += (2 * fit - sq) / s2;
    }
  }
  if (coef) {
    SolveFolds(n, t, R, -1, *coef, a);
    if (scale) *scale = a;
  }
  return gain / s2;
}

// Truthless (Prepared::Projected): the trial's normal equations with every column projected by
// its sample's Q_k, per fold, as one system over all its unknowns (Q_k couples a sample's
// channels, and so the functions of each channel its own): function f's coefficients at f P ...
// f P + P - 1, the common gain last when fitted (Trial::FitsGain).
struct ProjectedEquations {
  int K = 0;
  std::vector<Eigen::MatrixXd> A;  // per fold
  std::vector<Eigen::VectorXd> b;
};

// Sample k's design: its used entries' basis values (rows: channels) over the unknowns they touch
// (idx), the common gain's column m_ki - V_0 included when fitted; the signature's ranges when
// `fit` is given (Row).
using SampleDesign = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 4 * 16 + 1>;
void DesignOf(const Prepared& p, const Trial& t, const Signature* fit, size_t k,
              std::vector<int>& idx, SampleDesign& B) {
  const SignatureData& d = *p.d;
  const int P = t.P(), gain = t.FitsGain() ? t.Functions() * P : -1;
  idx.clear();
  B.setZero(4, 4 * 16 + 1);
  auto col = [&](int j) {
    const auto at = std::find(idx.begin(), idx.end(), j);
    if (at != idx.end()) return int(at - idx.begin());
    idx.push_back(j);
    return int(idx.size()) - 1;
  };
  // A direction row is the sample's, whatever the channel (a multiplicative form's light apart):
  // its tensor basis computed once.
  const bool direction = t.variable == SignatureVariable::kDirection;
  Trial additive = t;
  additive.form = SignatureForm::kAdditive;
  SparseRow shared;
  if (direction) shared = Row(p, additive, fit, k, 0);
  for (int i = 0; i < 4; ++i) {
    if (!d.use[4 * k + i]) continue;
    if (gain >= 0) B(i, col(gain)) += Light(d, t.variable, k, i);
    if (!t.InScope(i)) continue;
    SparseRow row = direction ? shared : Row(p, t, fit, k, i);
    if (direction && t.form == SignatureForm::kMultiplicative)
      for (int a = 0; a < row.n; ++a) row.val[a] *= d.model[k][i] - d.reference_V;
    for (int a = 0; a < row.n; ++a) B(i, col(t.Function(i) * P + row.idx[a])) += row.val[a];
  }
  // In increasing unknown order (the accumulation then walks each column of A downwards).
  const int m = int(idx.size());
  int order[4 * 16 + 1];
  for (int a = 0; a < m; ++a) order[a] = a;
  std::sort(order, order + m, [&](int a, int c) { return idx[a] < idx[c]; });
  SampleDesign sorted(4, m);
  std::vector<int> sorted_idx(m);
  for (int a = 0; a < m; ++a) sorted.col(a) = B.col(order[a]), sorted_idx[a] = idx[order[a]];
  B = sorted;
  idx = std::move(sorted_idx);
}

ProjectedEquations ProjectedAccumulations(const Prepared& p, const Trial& t,
                                          const std::vector<double>& r,
                                          const std::vector<int>& folds) {
  ProjectedEquations n;
  n.K = t.Functions() * t.P() + (t.FitsGain() ? 1 : 0);
  n.A.assign(kFolds, Eigen::MatrixXd::Zero(n.K, n.K));
  n.b.assign(kFolds, Eigen::VectorXd::Zero(n.K));
  std::vector<int> idx;
  SampleDesign B;
  for (size_t k = 0; k < p.N; ++k) {
    DesignOf(p, t, nullptr, k, idx, B);
    if (idx.empty()) continue;
    const Eigen::Vector4d rk(r[4 * k], r[4 * k + 1], r[4 * k + 2], r[4 * k + 3]);
    // B^T Q B = B^T B - (R B)^T (R B) (Q = D - R^T R, B's unused rows 0), plus kMinNorm B^T B: a
    // function the directions can take whole (Q f = 0: each channel's own function of the
    // direction can be a move of every direction) is otherwise not fixed by the data; with it the
    // smallest such function is taken, and a function the data do fix is changed by a relative
    // kMinNorm. Written out (the matrices are at most 4 x 65: a general product's set-up costs
    // more than the sums).
    const int m = int(idx.size());
    const Eigen::Matrix<double, 3, 4>& R = p.R[k];
    double RB[3][4 * 16 + 1];
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < m; ++a)
        RB[j][a] = R(j, 0) * B(0, a) + R(j, 1) * B(1, a) + R(j, 2) * B(2, a) + R(j, 3) * B(3, a);
    const Eigen::Vector4d Qr = p.Q[k] * rk;
    Eigen::MatrixXd& A = n.A[folds[k]];
    Eigen::VectorXd& b = n.b[folds[k]];
    // The lower triangle only (idx increasing: row idx[a] >= column idx[c]); mirrored at the end.
    for (int c = 0; c < m; ++c) {
      b[idx[c]] += B(0, c) * Qr[0] + B(1, c) * Qr[1] + B(2, c) * Qr[2] + B(3, c) * Qr[3];
      double* col = A.col(idx[c]).data();
      for (int a = c; a < m; ++a)
        col[idx[a]] += (1 + kMinNorm) * (B(0, a) * B(0, c) + B(1, a) * B(1, c) + B(2, a) * B(2, c) +
                                         B(3, a) * B(3, c)) -
                       (RB[0][a] * RB[0][c] + RB[1][a] * RB[1][c] + RB[2][a] * RB[2][c]);
    }
  }
  for (Eigen::MatrixXd& A : n.A) A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
  return n;
}

// The penalised solution of a projected system A beta = b (each function's block penalised as
// Factor does it alone; the common gain's with SolveFolds' small ridge).
Eigen::VectorXd SolveProjected(const Trial& t, const Eigen::MatrixXd& R, Eigen::MatrixXd A,
                               const Eigen::VectorXd& b) {
  const int P = t.P();
  for (int f = 0; f < t.Functions(); ++f) {
    auto block = A.block(f * P, f * P, P, P);
    const double mean_diag = std::max(block.trace() / P, 1e-300);
    block += kPenalty * mean_diag * R;
    block.diagonal().array() += 1e-10 * mean_diag;
  }
  if (t.FitsGain()) {
    const long g = A.rows() - 1;
    A(g, g) += 1e-6 * A(g, g) + 1e-300;
  }
  return A.ldlt().solve(b);
}

// HeldOutGain's figures on the projected equations (same outputs).
double ProjectedHeldOutGain(const Prepared& p, const Trial& t, const std::vector<double>& r,
                            const std::vector<int>& folds, std::vector<double>* per_function,
                            std::vector<Eigen::VectorXd>* coef, double* scale) {
  const ProjectedEquations n = ProjectedAccumulations(p, t, r, folds);
  const int F = t.Functions(), P = t.P();
  const Eigen::MatrixXd R = Penalty(t);
  Eigen::MatrixXd A_all = Eigen::MatrixXd::Zero(n.K, n.K);
  Eigen::VectorXd b_all = Eigen::VectorXd::Zero(n.K);
  for (int q = 0; q < kFolds; ++q) A_all += n.A[q], b_all += n.b[q];
  const double s2 = p.d->sigma * p.d->sigma;
  double gain = 0;
  if (per_function) per_function->assign(F, 0.0);
  for (int q = 0; q < kFolds; ++q) {
    const Eigen::VectorXd beta = SolveProjected(t, R, A_all - n.A[q], b_all - n.b[q]);
    const Eigen::VectorXd Ab = n.A[q] * beta;
    gain += 2 * beta.dot(n.b[q]) - beta.dot(Ab);
    if (per_function)
      for (int f = 0; f < F; ++f)
        (*per_function)[f] += (2 * beta.segment(f * P, P).dot(n.b[q].segment(f * P, P)) -
                               beta.segment(f * P, P).dot(Ab.segment(f * P, P))) /
                              s2;
  }
  if (coef) {
    const Eigen::VectorXd beta = SolveProjected(t, R, A_all, b_all);
    coef->resize(F);
    for (int f = 0; f < F; ++f) (*coef)[f] = beta.segment(f * P, P);
    if (scale) *scale = t.FitsGain() ? beta[n.K - 1] : 0.0;
  }
  return gain / s2;
}

// The trial fitted on all entries; `per_function` (when given) its held-out gain per function, as
// HeldOutGain gives it on the recording's blocks.
// (`held_out`, when given: its held-out gain, from the same normal equations.)
Signature FitAll(const Prepared& p, const Trial& t, const std::vector<double>& r,
                 std::vector<double>* per_function = nullptr, double* held_out = nullptr) {
  Signature s;
  s.variable = t.variable;
  s.form = t.form;
  s.common = t.common;
  s.source = t.source;
  s.nb = t.nb;
  s.lo = p.range[int(t.variable)][0], s.hi = p.range[int(t.variable)][1];
  s.lo2 = p.v_range[0], s.hi2 = p.v_range[1];
  for (int i = 0; i < 4; ++i)
    if (t.InScope(i)) s.channels.push_back(i);
  const double gain = HeldOutGain(p, t, r, p.folds.of, per_function, &s.coef, &s.scale);
  if (held_out) *held_out = gain;
  s.parameters = Parameters(t);
  return s;
}

Trial TrialOf(const Signature& s);

// The signature's value at entry (k, i), prepared data p.
// Functions are in the order of s.channels (one when common), as the forward model reads them.
double Value(const Prepared& p, const Signature& s, size_t k, int i) {
  const auto at = std::find(s.channels.begin(), s.channels.end(), i);
  if (at == s.channels.end()) return 0;
  const Trial t = TrialOf(s);
  return Row(p, t, &s, k, i).Dot(s.coef[s.common ? 0 : size_t(at - s.channels.begin())]);
}

// The signature's value at entry (k, i) as the forward model adds it: the common gain's
// scale (m - V_0) plus its function (0 off its channels).
double FullValue(const Prepared& p, const Signature& s, size_t k, int i) {
  return s.scale * Light(*p.d, s.variable, k, i) + Value(p, s, k, i);
}

// The signature's values at every entry: scale (m - V_0) plus its function on its channels, each
// sample's four then projected by Q_k when the directions are solved (what they leave once the
// directions move with the signature, to first order).
std::vector<Channels> Values(const Prepared& p, const Signature& s) {
  const SignatureData& d = *p.d;
  std::vector<Channels> v(p.N, Channels{0, 0, 0, 0});
  for (size_t k = 0; k < p.N; ++k) {
    Eigen::Vector4d u = Eigen::Vector4d::Zero();
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i] || !p.Projected()) u[i] = FullValue(p, s, k, i);
    if (p.Projected()) u = p.Q[k] * u;
    for (int i = 0; i < 4; ++i) v[k][i] = u[i];
  }
  return v;
}

Trial TrialOf(const Signature& s) {
  Trial t{s.variable, s.form};
  t.common = s.common;
  t.source = s.source;
  t.nb = s.nb;
  if (!s.common && s.channels.size() == 1) t.channel = s.channels[0];
  return t;
}

// Every trial the data offer.
std::vector<Trial> Trials(const SignatureData& d) {
  std::vector<Trial> out;
  std::vector<SignatureVariable> vars = {SignatureVariable::kLevel, SignatureVariable::kDirection,
                                         SignatureVariable::kTime};
  if (!d.T.empty()) vars.push_back(SignatureVariable::kTemperature);
  if (!d.t.empty()) vars.push_back(SignatureVariable::kRate);
  for (SignatureVariable v : vars)
    for (SignatureForm f : {SignatureForm::kAdditive, SignatureForm::kMultiplicative}) {
      const bool two_d = v == SignatureVariable::kDirection;
      const std::vector<int> nbs =
          two_d ? std::vector<int>(std::begin(kComplexity2), std::end(kComplexity2))
                : std::vector<int>(std::begin(kComplexity1), std::end(kComplexity1));
      for (int nb : nbs)
        for (int scope = -2; scope < 4; ++scope) {  // -2 common, -1 each, 0-3 one channel
          Trial t{v, f};
          t.nb = nb;
          t.common = scope == -2;
          t.channel = scope >= 0 ? scope : -1;
          out.push_back(t);
        }
    }
  for (SignatureForm f : {SignatureForm::kAdditive, SignatureForm::kMultiplicative})
    for (int nb : kComplexity1)
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          if (i != j) {
            Trial t{SignatureVariable::kOtherChannel, f};
            t.nb = nb;
            t.channel = i;
            t.source = j;
            out.push_back(t);
          }
  return out;
}

// The residuals y - m of the used entries (4 per sample, 0 unused); with direction derivatives each
// sample's four projected by Q_k: what they are once its direction is solved by the model alone --
// themselves where it was (E_k^T r_k = 0), and, where it was solved with signatures in the model,
// the library's residuals as they would be without them, to first order.
std::vector<double> Residuals(const Prepared& p) {
  const SignatureData& d = *p.d;
  std::vector<double> r(4 * p.N, 0.0);
  for (size_t k = 0; k < p.N; ++k) {
    Eigen::Vector4d e = Eigen::Vector4d::Zero();
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) e[i] = d.y[k][i] - d.model[k][i];
    if (p.Projected()) e = p.Q[k] * e;
    for (int i = 0; i < 4; ++i) r[4 * k + i] = e[i];
  }
  return r;
}

// Every trial's held-out gain on the recording's blocks (in parallel; each one's does not depend on
// the thread count).
std::vector<double> TrialGains(const Prepared& p, const std::vector<Trial>& trials,
                               const std::vector<double>& r) {
  std::vector<double> gains(trials.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, p.d->threads))
  for (long j = 0; j < long(trials.size()); ++j)
    gains[j] = HeldOutGain(p, trials[j], r, p.folds.of);
  return gains;
}

const char* kCh = "ABCD";

std::string ChannelsWords(const Signature& s) {
  if (s.channels.size() == 4) return s.common ? "all channels alike" : "each channel its own";
  std::string c = s.channels.size() > 1 ? "channels " : "channel ";
  for (size_t a = 0; a < s.channels.size(); ++a)
    c += std::string(a == 0                       ? ""
                     : a + 1 == s.channels.size() ? " and "
                                                  : ", ") +
         kCh[s.channels[a]];
  if (s.channels.size() > 1) c += s.common ? " alike" : ", each its own";
  return c;
}

// The words of a signature: form, channels, variable, size, where it is largest.
std::string Words(const Signature& s, const Prepared& p) {
  const SignatureData& d = *p.d;
  // Where the signature is largest.
  double big = 0;
  size_t bk = 0;
  int bi = 0;
  for (size_t k = 0; k < p.N; ++k)
    for (int i : s.channels)
      if (d.use[4 * k + i]) {
        const double v = std::abs(Value(p, s, k, i));
        if (v > big) big = v, bk = k, bi = i;
      }
  std::string where;
  switch (s.variable) {
    case SignatureVariable::kLevel:
      where = "where the model gives " + Fmt(d.model[bk][bi], 3) + " V";
      break;
    case SignatureVariable::kDirection: {
      const Eigen::Vector3d sun = Eigen::Vector3d(d.tan[bk][0], d.tan[bk][1], 1).normalized();
      where =
          "toward alpha = (" + Fmt(AlphaX_deg(sun), 3) + ", " + Fmt(AlphaY_deg(sun), 3) + ") deg";
      break;
    }
    case SignatureVariable::kTime:
      where = d.t.empty() ? "at sample " + std::to_string(bk) : "at t = " + Fmt(d.t[bk], 5) + " s";
      break;
    case SignatureVariable::kTemperature:
      where = "at T = " + Fmt(d.T[bk], 3) + " deg C";
      break;
    case SignatureVariable::kRate:
      where = "where the signal changes by " + Fmt(p.rate[4 * bk + bi], 3) + " V/s";
      break;
    case SignatureVariable::kOtherChannel:
      where = std::string("where channel ") + kCh[s.source] + "'s model gives " +
              Fmt(d.model[bk][s.source], 3) + " V";
      break;
  }
  const std::string var =
      s.variable == SignatureVariable::kOtherChannel
          ? std::string("a function of channel ") + kCh[s.source] + "'s modelled signal"
      : s.variable == SignatureVariable::kLevel
          ? "a function of the channel's own signal level (a transfer curve)"
      : s.variable == SignatureVariable::kDirection ? "a function of the sun direction"
      : s.variable == SignatureVariable::kTime
          ? (d.t.empty() ? "a function of the sample order" : "a function of time")
      : s.variable == SignatureVariable::kTemperature ? "a function of the temperature"
                                                      : "a function of the signal's rate of change";
  std::string text;
  // A level signature on one channel: its transfer curve, recorded against modelled level.
  if (s.variable == SignatureVariable::kLevel && s.channels.size() == 1) {
    const int i = s.channels[0];
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0, lo = 1e300, hi = -1e300;
    for (size_t k = 0; k < p.N; ++k) {
      if (!d.use[4 * k + i]) continue;
      const double x = d.model[k][i],
                   y = x + s.scale * Light(d, s.variable, k, i) + Value(p, s, k, i);
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
    const double var_x = sxx - sx * sx / n;
    const double slope = var_x > 0 ? (sxy - sx * sy / n) / var_x : 0;
    if (std::abs(slope) < 0.1)
      text = std::string("channel ") + kCh[i] +
             "'s recorded level does not follow the light: slope " + FormatFixed(slope, 2) +
             " against the model's " + Fmt(lo, 2) + "-" + Fmt(hi, 2) + " V, near " +
             Fmt(sy / n, 4) + " V throughout";
    else
      text = std::string("channel ") + kCh[i] +
             "'s recorded level follows the model's with slope " + FormatFixed(slope, 3) +
             " over " + Fmt(lo, 2) + "-" + Fmt(hi, 2) + " V";
    return text + "; " + Fmt(1e3 * s.size_V, 3) + " mV RMS, largest (" + Fmt(1e3 * big, 3) +
           " mV) " + where;
  }
  return std::string(FormName(s.form)) + " on " + ChannelsWords(s) + ", " + var + ": " +
         Fmt(1e3 * s.size_V, 3) + " mV RMS, largest (" + Fmt(1e3 * big, 3) + " mV) " + where;
}

}  // namespace

const char* VariableName(SignatureVariable v) {
  switch (v) {
    case SignatureVariable::kLevel:
      return "level";
    case SignatureVariable::kDirection:
      return "direction";
    case SignatureVariable::kTime:
      return "time";
    case SignatureVariable::kTemperature:
      return "temperature";
    case SignatureVariable::kRate:
      return "rate";
    case SignatureVariable::kOtherChannel:
      return "other_channel";
  }
  return "";
}

const char* FormName(SignatureForm f) {
  return f == SignatureForm::kAdditive ? "additive" : "multiplicative";
}

std::vector<Channels> SignatureValues(const Signature& s, const SignatureData& d) {
  return Values(Prepare(d), s);
}

std::vector<Channels> DescribedValues(const std::vector<Signature>& signatures,
                                      const SignatureData& d) {
  const Prepared p = Prepare(d);
  std::vector<Channels> v = d.model;
  if (!p.Projected()) {
    for (const Signature& s : signatures)
      for (size_t k = 0; k < p.N; ++k)
        for (int i = 0; i < 4; ++i) v[k][i] += FullValue(p, s, k, i);
    return v;
  }
  for (size_t k = 0; k < p.N; ++k) {
    Eigen::Vector4d e;  // what is left of y
    for (int i = 0; i < 4; ++i) {
      e[i] = d.y[k][i] - d.model[k][i];
      for (const Signature& s : signatures) e[i] -= FullValue(p, s, k, i);
    }
    for (int i = 0; i < 4; ++i)
      if (!d.use[4 * k + i]) e[i] = 0;
    e = p.Q[k] * e;
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) v[k][i] = d.y[k][i] - e[i];
  }
  return v;
}

EmpiricalParams EmpiricalEffect(const std::vector<Signature>& signatures) {
  EmpiricalParams e;
  e.enabled = !signatures.empty();
  e.second = UnusedEmpiricalTerm();
  for (const Signature& g : signatures) e.scale += g.scale;
  for (size_t n = 0; n < signatures.size() && n < 2; ++n) {
    const Signature& g = signatures[n];
    EmpiricalTerm& t = n == 0 ? e.first : e.second;
    t.variable = VariableName(g.variable);
    t.form = FormName(g.form);
    t.channels.clear();
    for (int i : g.channels) t.channels += char('A' + i);
    t.common = g.common;
    t.source = g.source >= 0 ? std::string(1, char('A' + g.source)) : std::string();
    t.range = {g.lo, g.hi};
    if (g.variable == SignatureVariable::kDirection) t.range.insert(t.range.end(), {g.lo2, g.hi2});
    t.values.clear();
    for (const Eigen::VectorXd& c : g.coef)
      t.values.insert(t.values.end(), c.data(), c.data() + c.size());
  }
  return e;
}

SensorConfig WithSignatures(const SensorConfig& model, const std::vector<Signature>& signatures) {
  SensorConfig c = model;
  c.electronics.empirical = EmpiricalEffect(signatures);
  if (std::none_of(signatures.begin(), signatures.end(),
                   [](const Signature& g) { return ReadsTheModel(g.variable); })) {
    c.irradiance.G_V *= 1 + c.electronics.empirical.scale;
    c.electronics.empirical.scale = 0;
  }
  return c;
}

const char* BlocksName(ValidationBlocks b) {
  switch (b) {
    case ValidationBlocks::kLines:
      return "whole lines or passes";
    case ValidationBlocks::kTiles:
      return "contiguous tiles of the direction field";
    case ValidationBlocks::kSpans:
      return "contiguous spans of the sample order";
  }
  return "";
}

namespace {

// Removes signature s from the residuals r: its values, projected when the directions are solved.
void Subtract(const Prepared& p, const Signature& s, std::vector<double>& r) {
  const SignatureData& d = *p.d;
  const std::vector<Channels> projected = p.Projected() ? Values(p, s) : std::vector<Channels>();
  for (size_t k = 0; k < p.N; ++k)
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) r[4 * k + i] -= p.Projected() ? projected[k][i] : FullValue(p, s, k, i);
}

}  // namespace

std::vector<Signature> FindSignatures(const SignatureData& d) {
  std::vector<Signature> out;
  const Prepared p = Prepare(d);
  if (p.N < 2 * kFolds * kFoldBlock || !(d.sigma > 0)) return out;
  std::vector<double> r = Residuals(p);
  double M = 0, M_channel[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < p.N; ++k)
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) ++M, ++M_channel[i];
  const std::vector<Trial> trials = Trials(d);
  // The held-out chi^2 before the first signature (the model's own: its parameters were fitted on
  // every entry, as the report's chi^2 is) and after each: the previous one less its gain, on the
  // report's scale (its dof); a signature's share is of the model's excess over the dof.
  const double dof = d.dof > 0 ? d.dof : M;
  double held_out = 0, interleaved = 0;
  for (double v : r) held_out += v * v;
  held_out /= d.sigma * d.sigma;
  interleaved = held_out;
  const double excess = held_out - dof;
  auto share = [&](double gain) { return excess > 0 ? std::clamp(gain / excess, 0.0, 1.0) : 0.0; };
  for (int round = 0; round < 2; ++round) {
    // Every trial's held-out gain (in parallel; the winner then chosen in trial order, so the
    // result does not depend on the thread count).
    const std::vector<double> gains = TrialGains(p, trials, r);
    // The simplest trial whose gain is within the noise's spread (MinGain) of the best one's:
    // cross-validation's one-standard-error rule (a stuck channel's own function with the common
    // gain, not each channel's, when both model it).
    double top = -1e300;
    for (double g : gains) top = std::max(top, g);
    Scored best;
    double fewest = 1e300;
    for (size_t j = 0; j < trials.size(); ++j) {
      const double P = Parameters(trials[j]);
      if (gains[j] >= top - MinGain(M) && P < fewest) best = {trials[j], gains[j]}, fewest = P;
    }
    // Material and significant: above the noise's spread and a tenth of the excess.
    if (!(best.gain > MinGain(M)) || !(best.gain >= kPolicy.signature_material * excess)) break;
    std::vector<double> per;
    Signature s = FitAll(p, best.t, r, &per);
    // Each channel its own: the channels whose function does not matter are dropped.
    if (best.t.Functions() == 4) {
      std::vector<int> keep;
      for (int i = 0; i < 4; ++i)
        if (per[i] > MinGain(M_channel[i])) keep.push_back(i);
      if (keep.size() < 4 && !keep.empty()) {
        std::vector<Eigen::VectorXd> coef;
        double kept = 0;
        for (int i : keep) coef.push_back(s.coef[i]), kept += per[i];
        s.coef = std::move(coef);
        s.channels = keep;
        s.parameters = double(best.t.P()) * keep.size();
        best.gain = kept;
      }
    }
    s.gain = best.gain;
    s.blocks = p.folds.blocks;
    s.block_count = p.folds.count;
    s.chi2_dof_held_out_before = held_out / dof;
    held_out -= best.gain;
    s.chi2_dof_held_out_after = held_out / dof;
    s.held_out_removed = share(best.gain);
    // The interleaved score beside it (a kept subset of channels: their functions' share).
    std::vector<double> per_interleaved;
    s.gain_interleaved = HeldOutGain(p, best.t, r, p.interleaved, &per_interleaved);
    if (best.t.Functions() == 4 && s.channels.size() < 4) {
      s.gain_interleaved = 0;
      for (int i : s.channels) s.gain_interleaved += per_interleaved[i];
    }
    interleaved -= s.gain_interleaved;
    s.chi2_dof_held_out_after_interleaved = interleaved / dof;
    s.held_out_removed_interleaved = share(s.gain_interleaved);
    // What it leaves, and its size (its function's values, as the forward model's empirical
    // effect gives them).
    Subtract(p, s, r);
    double ss = 0, n = 0, ss_channel[4] = {0, 0, 0, 0}, n_channel[4] = {0, 0, 0, 0};
    for (size_t k = 0; k < p.N; ++k)
      for (int i = 0; i < 4; ++i) {
        if (!d.use[4 * k + i]) continue;
        if (std::find(s.channels.begin(), s.channels.end(), i) == s.channels.end()) continue;
        const double v = Value(p, s, k, i);
        ss += v * v, ++n;
        ss_channel[i] += v * v, ++n_channel[i];
      }
    s.size_V = n > 0 ? std::sqrt(ss / n) : 0;
    for (int i = 0; i < 4; ++i)
      s.channel_size_V[i] = n_channel[i] > 0 ? std::sqrt(ss_channel[i] / n_channel[i]) : 0;
    s.text = Words(s, p);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace quadsun::diagnosis

namespace quadsun::diagnosis {
namespace {

// The same trial: variable, form, scope, source and knots.
bool SameTrial(const Trial& a, const Trial& b) {
  return a.variable == b.variable && a.form == b.form && a.channel == b.channel &&
         a.common == b.common && a.source == b.source && a.nb == b.nb;
}

// The same signatures' shapes: their trials and the channels kept.
bool SameShapes(const std::vector<Signature>& a, const std::vector<Signature>& b) {
  if (a.size() != b.size()) return false;
  for (size_t n = 0; n < a.size(); ++n)
    if (!SameTrial(TrialOf(a[n]), TrialOf(b[n])) || a[n].channels != b[n].channels) return false;
  return true;
}

// The model's chi^2 over the used entries of d.
double Chi2Of(const SignatureData& d) {
  double chi2 = 0;
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) chi2 += std::pow((d.y[k][i] - d.model[k][i]) / d.sigma, 2);
  return chi2;
}

// The chi^2 that signature s removes from residuals r on the entries it was fitted on (its values,
// projected with direction derivatives).
double InSampleGain(const Prepared& q, const Signature& s, const std::vector<double>& r) {
  const std::vector<Channels> v = Values(q, s);
  double gain = 0;
  for (size_t k = 0; k < q.N; ++k)
    for (int i = 0; i < 4; ++i)
      if (q.d->use[4 * k + i])
        gain += r[4 * k + i] * r[4 * k + i] - std::pow(r[4 * k + i] - v[k][i], 2);
  return gain / (q.d->sigma * q.d->sigma);
}

// The joint chi^2 of data q and signatures: the model plus their functions' values (not
// projected: q's directions were solved with them in the model).
double JointChi2(const Prepared& q, const std::vector<Signature>& sigs) {
  const SignatureData& d = *q.d;
  double chi2 = 0;
  for (size_t k = 0; k < q.N; ++k)
    for (int i = 0; i < 4; ++i) {
      if (!d.use[4 * k + i]) continue;
      double e = d.y[k][i] - d.model[k][i];
      for (const Signature& s : sigs) e -= FullValue(q, s, k, i);
      chi2 += e * e;
    }
  return chi2 / (d.sigma * d.sigma);
}

// Truthless: where the search starts. The directions the model was solved at have absorbed part
// of any fault (a one-channel fault reads on every channel); the projection undoes that only to
// first order, and the second-order rest of a fault of hundreds of mV outweighs the noise's
// spread, so a function with more freedom wins on the linearised gains that the simplest would win
// with the directions re-solved. So the best trial of each scope (common, each channel its own,
// each channel alone: six), by its linearised gain above MinGain, is refitted with the directions
// re-solved with it (at most kRefineSteps Gauss-Newton steps of the joint problem, damped: fit at
// the directions, re-solve the directions with it, refit) and scored by what it leaves held out
// there: the joint chi^2 plus the fit's optimism (in-sample less held-out gain); the simplest
// within MinGain of the best wins. The data at its re-solved directions is the start; nothing when
// no trial gains above the noise.
constexpr int kRefined = 6, kRefineSteps = 6;
constexpr double kRefineTolerance = 1e-3;  // relative fall of the joint chi^2 that ends it
std::optional<SignatureData> RefinedStart(const SignatureData& data, const Resolve& resolve,
                                          Trial& winner) {
  const Prepared p = Prepare(data);
  if (p.N < 2 * kFolds * kFoldBlock || !(data.sigma > 0)) return std::nullopt;
  auto residuals = [](const Prepared& q, double& chi2, double& M) {
    std::vector<double> r = Residuals(q);
    chi2 = 0, M = 0;
    for (size_t e = 0; e < r.size(); ++e)
      if (q.d->use[e]) chi2 += std::pow(r[e] / q.d->sigma, 2), ++M;
    return r;
  };
  double chi2 = 0, M = 0;
  const std::vector<double> r = residuals(p, chi2, M);
  const std::vector<Trial> trials = Trials(data);
  const std::vector<double> gains = TrialGains(p, trials, r);
  // The best trial per scope.
  auto scope = [](const Trial& t) { return t.common ? -2 : t.channel; };
  std::vector<size_t> best;
  for (size_t j = 0; j < trials.size(); ++j) {
    if (!(gains[j] > MinGain(M))) continue;
    auto at = std::find_if(best.begin(), best.end(),
                           [&](size_t b) { return scope(trials[b]) == scope(trials[j]); });
    if (at == best.end())
      best.push_back(j);
    else if (gains[j] > gains[*at])
      *at = j;
  }
  if (best.empty()) return std::nullopt;
  std::stable_sort(best.begin(), best.end(),
                   [&](size_t a, size_t b) { return gains[a] > gains[b]; });
  if (best.size() > size_t(kRefined)) best.resize(kRefined);
  struct Refined {
    SignatureData at;
    double left = 1e300, parameters = 0;
  };
  // The candidates in parallel (each one's refinement is its own: the result does not depend on
  // the thread count; the direction solves inside run on one thread each then).
  std::vector<Refined> refined(best.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, data.threads))
  for (long n = 0; n < long(best.size()); ++n) {
    const size_t j = best[size_t(n)];
    const Trial& t = trials[j];
    // Damped Gauss-Newton on the joint problem: the step to the fit at the current directions,
    // halved while the joint chi^2 at the directions re-solved with it does not fall; each
    // re-solve starts from the last accepted directions. A one-channel trial has a second start,
    // its fit at the directions the other channels give (a dead channel pulls every direction far
    // beyond the first order); it takes the start whose first step leaves the smaller joint chi^2.
    // The re-solve of a start's first step is kept for it (`first`).
    Signature s = FitAll(p, t, r);
    Refined c{data, chi2 - gains[j], Parameters(t)};
    std::optional<SignatureData> first;
    if (t.channel >= 0)
      if (std::optional<SignatureData> without = resolve({}, t.channel, data)) {
        without->direction_jacobian.clear();  // its directions are not the model's solve
        const Prepared w = Prepare(*without);
        Signature other = FitAll(w, t, Residuals(w));
        std::optional<SignatureData> a = resolve({s}, -1, data), b = resolve({other}, -1, *without);
        if (a && b && JointChi2(Prepare(*b), {other}) < JointChi2(Prepare(*a), {s})) {
          s = std::move(other);
          c.at = std::move(*without);
          c.at.direction_jacobian = data.direction_jacobian;  // (replaced before it is read)
          first = std::move(b);
        } else {
          first = std::move(a);
        }
      }
    Signature accepted = s;
    for (Eigen::VectorXd& e : accepted.coef) e.setZero();
    accepted.scale = 0;
    double cost = chi2;
    for (int step = 0; step < kRefineSteps; ++step) {
      std::optional<SignatureData> next =
          step == 0 && first ? std::move(first) : resolve({s}, -1, c.at);
      if (!next) break;
      const Prepared q = Prepare(*next);
      const double joint = JointChi2(q, {s});
      if (!(joint < cost)) {  // halve the step
        for (size_t f = 0; f < s.coef.size(); ++f) s.coef[f] = 0.5 * (s.coef[f] + accepted.coef[f]);
        s.scale = 0.5 * (s.scale + accepted.scale);
        continue;
      }
      const bool small = cost - joint < kRefineTolerance * joint;
      cost = joint, accepted = s;
      double chi2_q = 0, M_q = 0;
      const std::vector<double> rq = residuals(q, chi2_q, M_q);
      // What it leaves held out: the joint chi^2 (exact, not linearised) plus the optimism of the
      // fit at these directions (its gain on the entries it was fitted on less its held-out one).
      double held_out = 0;
      const Signature all = FitAll(q, t, rq, nullptr, &held_out);
      c.left = joint + InSampleGain(q, all, rq) - held_out;
      if (!small) s = all;
      c.at = std::move(*next);  // (q points into it: last)
      if (small) break;
    }
    refined[size_t(n)] = std::move(c);
  }
  double least = 1e300;
  for (const Refined& c : refined) least = std::min(least, c.left);
  size_t win = 0;
  double fewest = 1e300;
  for (size_t n = 0; n < refined.size(); ++n)
    if (refined[n].left <= least + MinGain(M) && refined[n].parameters < fewest)
      win = n, fewest = refined[n].parameters;
  winner = trials[best[win]];
  return std::move(refined[win].at);
}

}  // namespace

std::vector<Signature> FindSignatures(const SignatureData& data, const Resolve& resolve,
                                      SignatureData& found_on) {
  found_on = data;
  if (!resolve || data.direction_jacobian.empty()) return FindSignatures(data);
  Trial winner{SignatureVariable::kLevel, SignatureForm::kAdditive};
  std::optional<SignatureData> start = RefinedStart(data, resolve, winner);
  if (!start) return FindSignatures(data);
  std::vector<Signature> sigs = FindSignatures(*start);
  if (sigs.empty()) return FindSignatures(data);
  found_on = std::move(*start);
  // The directions were refined with the winner's shape: when the search at them finds it again,
  // they are its directions already; else they are solved again with what it found.
  const bool refined = SameTrial(TrialOf(sigs[0]), winner);
  for (int round = 0; round < (refined ? 0 : kResolveRounds); ++round) {
    std::optional<SignatureData> next = resolve(sigs, -1, found_on);
    if (!next) break;
    std::vector<Signature> again = FindSignatures(*next);
    if (again.empty()) break;  // nothing found with the directions moved: keep what was
    const bool same = SameShapes(again, sigs);
    sigs = std::move(again);
    found_on = std::move(*next);
    if (same) break;
  }
  // The figures "before" on the given model (its own directions); "after" as found.
  double M = 0;
  for (uint8_t u : data.use) M += u;
  const double dof = data.dof > 0 ? data.dof : M;
  const double chi2 = Chi2Of(data), excess = chi2 - dof;
  double before = chi2 / dof, before_interleaved = before;
  for (Signature& s : sigs) {
    s.chi2_dof_held_out_before = before;
    s.gain = (before - s.chi2_dof_held_out_after) * dof;
    s.gain_interleaved = (before_interleaved - s.chi2_dof_held_out_after_interleaved) * dof;
    s.held_out_removed = excess > 0 ? std::clamp(s.gain / excess, 0.0, 1.0) : 0.0;
    s.held_out_removed_interleaved =
        excess > 0 ? std::clamp(s.gain_interleaved / excess, 0.0, 1.0) : 0.0;
    before = s.chi2_dof_held_out_after;
    before_interleaved = s.chi2_dof_held_out_after_interleaved;
  }
  return sigs;
}

}  // namespace quadsun::diagnosis
