#pragma once
// The least-squares problem of the diagnosis: the data as the fit sees it, the model of the recorded
// values and the weighted residuals (sim/diagnosis/diagnosis.h gives the equations). The solvers
// that minimise it are in sim/diagnosis/fit/solvers.h.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "models/sensor_model.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/model/library.h"

namespace quadsun::diagnosis {

inline constexpr double kPi = 3.14159265358979323846;

// A channel above this fraction of G is lit; below it, dark (the ADC clips its noise at 0, so
// dark channels are left out of noise estimates and of level bands).
inline constexpr double kLitFraction = 0.05;
inline double DarkLevel_V(double G_V) { return kLitFraction * G_V; }

// Truthless: each sample's nuisance (tan alpha_x, tan alpha_y, signal scale).
using Nuisance = std::vector<Eigen::Vector3d>;

struct Data {
  std::vector<Eigen::Vector3d> sun;  // truth (truth mode) or the start directions (truthless)
  std::vector<Channels> y;
  std::vector<double> t;  // empty without a t column
  // Each sample's conditions (time, and the temperature of the temp_C column or the default).
  std::vector<Conditions> at;
  bool has_temperature = false;  // the recording has a temp_C column
  double t_span = 0;             // last minus first time stamp [s] (0 without)
  std::vector<uint8_t> use;      // 4 per sample: residual entry used
  size_t M = 0;                  // used entries
  double sigma = 0;              // noise per entry [V]
  bool adc = false;
  double fs = 0;
  bool truthless = false, intensity = false;
  int threads = 1;
  double y_max = 0;  // largest recorded value (saturation start value)
  // Truthless with time stamps: samples too dimly lit to fix their own direction ("coarse": one or
  // two lit channels, e.g. the saturated ones) are placed on the direction path in time through the
  // solved directions of the fine samples of their pass (a run of samples without a gap). The path
  // of the sun unit vector s(t) is, per pass, a least-squares fit in a basis of time functions:
  //   shared spin: s(t) = R(axis, omega tau) s_p, axis and omega one for the recording (PathModel);
  //   spin (omega > 0):  s(t) = c + A cos(omega tau) + B sin(omega tau),  tau = t - t_mid
  //     (a rotation about any fixed axis at the rate omega, which extrapolates to the pass ends
  //     where the coarse samples are), omega one for the recording;
  //   otherwise a polynomial of order `order` in (t - t_mid) / t_half.
  // The model is chosen by how well it extrapolates the fine samples' directions (ChoosePath). A
  // coarse sample's direction is then solved as a fine one is, with the path's prediction as a
  // Gaussian prior (its covariance Data::path_var, path_kappa, path_drift): the component its own
  // channels fix (across the lit pair's gap line) comes from its signals, the one they barely see
  // (along it: only through cos theta) from the path.
  struct Pass {
    std::vector<size_t> fine, coarse;
    double t_mid = 0, t_half = 1;
  };
  struct PathModel {
    double omega = 0;  // [rad/s]; 0: polynomial
    int order = 2;
    // Spin about one axis for the whole recording (omega and axis common to every pass, a unit
    // vector in the sensor frame): per pass only the direction s_p at t_mid,
    //   s(t) = R(axis, omega tau) s_p,
    // so that the pass ends are predicted as well as the middle (a spinning satellite's sun, a
    // turntable), where a pass's own spin or polynomial path extrapolates its noise.
    bool shared = false;
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    // The inverse square root U (cov^-1 = U^T U) of the covariance of (the axis tilts and omega of
    // Moved) from the least-squares fit to the fine directions; zero when it cannot be had. The axis and rate are one for
    // the recording, so their error is common to every coarse sample: in every residual
    // evaluation they are nuisances profiled with the coarse directions, U x their prior's
    // residuals (Problem::CoarseDirections), not an independent error of each sample (which a
    // model parameter would absorb as if it were coherent evidence).
    Eigen::Matrix3d cov_U = Eigen::Matrix3d::Zero();
    bool HasGlobal() const { return shared && !cov_U.isZero(); }
    // The model with the axis tilted by x[0], x[1] (along two unit vectors normal to it) and omega
    // moved by x[2].
    PathModel Moved(const Eigen::Vector3d& x) const {
      PathModel m = *this;
      const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
      m.axis = (axis + x[0] * e1 + x[1] * e2).normalized();
      m.omega += x[2];
      return m;
    }
    int Terms() const { return shared ? 1 : omega > 0 ? 3 : order + 1; }
  };
  std::vector<uint8_t> coarse;  // per sample (empty: none)
  std::vector<Pass> passes;
  PathModel path;
  // The error model of the path's prediction at a coarse sample (PathErrors, sim/diagnosis/fit/path.h):
  // per component (tan alpha_x, tan alpha_y, scale) the fine directions' variance about their
  // pass's path, pooled; the prediction's variance at t is kappa var f(t)^T (A^T A)^-1 f(t) +
  // D tau^2, A the pass's basis at its fine samples, tau = t - t_mid; kappa >= 1 (the fine
  // directions' errors are not independent within a pass) and the drift D [1/s^2] (the path
  // model's own error, growing with tau) from the held-out ends of the passes.
  Eigen::Vector3d path_var = Eigen::Vector3d::Constant(1e-6);
  Eigen::Vector3d path_kappa = Eigen::Vector3d::Ones();
  Eigen::Vector3d path_drift = Eigen::Vector3d::Zero();
  // Truthless: the largest |tan alpha_x|, |tan alpha_y| a fine sample's direction is solved at (the
  // field where 3-4 elements can be lit, FineFieldTan); infinite in truth mode.
  double tan_bound = INFINITY;
  // Lit samples the fit could not use (truthless: no time stamps, or not placeable on a path).
  std::vector<Channels> untested;
  // Drops every sample (and what is built on them: passes, coarse weights, untested), keeping the
  // settings (sigma, ADC, modes, threads, y_max): for a new selection of the same recording.
  void ClearSamples() {
    sun.clear(), y.clear(), t.clear(), at.clear(), use.clear();
    coarse.clear(), passes.clear(), untested.clear();
    M = 0;
  }
  // Coarse samples placed on a pass's path (each has a prior: NuisancePerSample extra residuals).
  size_t Placed() const {
    size_t n = 0;
    for (const Pass& p : passes) n += p.coarse.size();
    return n;
  }
  size_t FreeSamples() const {
    size_t n = y.size();
    for (uint8_t c : coarse) n -= c;
    return n;
  }
};

// Standard normal distribution and density.
inline double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
inline double phi(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * kPi); }

// E[clip(mu + n, 0, fs)], n ~ N(0, s^2): the expected value an ADC records.
double ClipMean(double mu, double s, double fs);

inline Eigen::Vector3d SunFromTan(double u, double v) {
  return Eigen::Vector3d(u, v, 1).normalized();
}

struct DirectionPrior;  // sim/diagnosis/fit/solvers.h

struct Problem {
  const Data* d = nullptr;
  SensorConfig base;  // nominal without noise and ADC, G given
  std::vector<const Candidate*> active;
  std::vector<double> v0, scale, lo, hi;  // natural units, G first
  std::vector<std::string> keys;          // scenario keys, irradiance.G_V first
  // Truthless: each sample's nuisance (u, v, a) to start its direction solve from (an input; the
  // solved values are an output of Residuals and of the solvers).
  Nuisance nuisance;

  int n() const { return static_cast<int>(v0.size()); }
  int NuisancePerSample() const { return d->truthless ? (d->intensity ? 3 : 2) : 0; }
  // Degrees of freedom of a fit: used entries minus parameters and nuisance (at least 1); a
  // placed coarse sample's nuisance is offset by its prior's residuals.
  double Dof() const;
  // Length of the residual vector: 4 per sample, then the placed coarse samples' prior residuals
  // and, with a shared spin path, the prior of its axis and rate (Data::PathModel::cov_U).
  size_t Values() const {
    const size_t placed = d->Placed();
    return 4 * d->y.size() + size_t(NuisancePerSample()) * placed +
           (placed && d->path.HasGlobal() ? 3 : 0);
  }

  // Natural values of scaled parameters x (clamped to the bounds).
  std::vector<double> Natural(const Eigen::VectorXd& x) const;
  // The model configuration for natural values v.
  SensorConfig Build(const std::vector<double>& v) const;
  // The expected recorded value of a noiseless signal V (the ADC's clip when the nominal has one).
  double Expect(double V) const { return d->adc ? ClipMean(V, d->sigma, d->fs) : V; }
  // Weighted residuals at scaled parameters x (length Values(); unused entries 0). Truthless:
  // each sample's direction is solved first, started from `warm` (the solved ones written to
  // `solved` when given, which may be `warm` itself; `unconverged` counts the direction solves that
  // stopped at their iteration limit).
  void Residuals(const Eigen::VectorXd& x, const Nuisance& warm, Eigen::VectorXd& r,
                 Nuisance* solved = nullptr, size_t* unconverged = nullptr) const;
  void Residuals(const Eigen::VectorXd& x, Eigen::VectorXd& r) const { Residuals(x, nuisance, r); }

 private:
  // Truthless: solves the directions of samples `ks` from q (in: the start, out: the solved),
  // with priors when given, in blocks through the vectorised forward model; writes their residual
  // entries and returns the number of solves that stopped at their iteration limit.
  // (jac, when given: each sample's residuals' Jacobian at its solution, ks.size() of them.)
  using SampleJacobian = Eigen::Matrix<double, 4, 3>;
  size_t SolveDirections(const SensorConfig& c, const std::vector<size_t>& ks, Nuisance& q,
                         const DirectionPrior* priors, double tan_bound, Eigen::VectorXd& r,
                         std::vector<SampleJacobian>* jac = nullptr) const;
  // Truthless with passes: the placed coarse samples' directions from `solved` (the fine ones
  // solved), their residual entries and their priors' residuals; with a shared spin path its axis
  // and rate profiled with them (Data::PathModel::cov_U), U x the last three residuals.
  void CoarseDirections(const SensorConfig& c, Nuisance& solved, Eigen::VectorXd& r) const;
};

// G and the parameters of `active`, starting from the nominal model (or the given values).
Problem MakeProblem(const Data& d, const SensorConfig& base, double G,
                    const std::vector<const Candidate*>& active,
                    const std::vector<double>& values_or_empty, const SensorConfig& nominal);

// The model's expected recorded values at natural values v (truthless: directions solved from
// p.nuisance).
std::vector<Channels> ModelValues(const Problem& p, const std::vector<double>& v);

// Truthless: the derivatives of every fine sample's expected recorded values [V] (the ADC's clip
// expectation included) with respect to its nuisance q_k = (tan alpha_x, tan alpha_y, scale) --
// the first two and, with a fitted intensity, the scale -- under c, by forward differences through
// the batched forward model: the E_k of the joint problem's direction blocks
// (sim/diagnosis/fit/joint.h), for the first-order move of a sample's solved direction when the
// model changes (the signatures', sim/diagnosis/signature/signature.h). Rows of unused entries,
// columns past the nuisance's and the whole matrix of a coarse sample (its direction is its
// path's, not its own signals') are zero; empty in truth mode.
using DirectionJacobian = Eigen::Matrix<double, 4, 3>;
std::vector<DirectionJacobian> DirectionJacobians(const Data& d, const SensorConfig& c,
                                                  const Nuisance& q);
// The expected recorded values [V] of every sample under c at nuisance q (truthless) or at the
// recording's sun vectors (truth mode, q ignored).
std::vector<Channels> ExpectedValuesAt(const Data& d, const SensorConfig& c, const Nuisance& q);
// Truthless: every sample's nuisance solved under c (no parameter fitted), from `start`: the fine
// samples' by their own signals, the placed coarse ones' on their pass's path (Problem::Residuals).
Nuisance SolveNuisance(const Data& d, const SensorConfig& c, const Nuisance& start);
// (u, v, 1) of unit vectors s: a start nuisance from directions.
Nuisance NuisanceOf(const std::vector<Eigen::Vector3d>& s);

// Initial directions for truthless mode from the ratios of a round spot (gap ignored).
Eigen::Vector3d StartDirection(const Channels& y, const SensorConfig& c);
// Every sample's start direction (p.nuisance) from its recorded values y, each first mapped by
// `light` (the wiring step's: the light a wiring hypothesis reads from them; default as they are).
void StartDirections(Problem& p, const std::vector<Channels>& y, const SensorConfig& c,
                     const std::function<Channels(const Channels&)>& light = {});

// Margin on the fine field for the geometry the search may change (height, diameter, offset).
inline constexpr double kFineFieldMargin = 1.5;
// The largest |tan alpha| per axis at which a spot can light elements on both sides of a gap line
// (3-4 lit: a fine sample) under c, with the margin: the spot's centre, at -h_eff tan alpha minus the
// detector offset, must lie within its half-extent rho (r, or the square's half diagonal) plus g/2
// of the line:
//   |tan alpha| <= kFineFieldMargin (rho + g/2 + |offset|) / h_eff,
// h_eff = h - w (1 - 1/n) with a window (refraction; small-angle).
double FineFieldTan(const SensorConfig& c);

}  // namespace quadsun::diagnosis
