#pragma once
// Truthless mode with time stamps: the direction path in time of each pass (Data::Pass,
// Data::PathModel in sim/diagnosis/fit/problem.h), whose prediction is the prior of the directions of
// the samples too dimly lit to fix their own (DirectionPrior, sim/diagnosis/fit/solvers.h).
//   shared spin:       s(t) = R(axis, omega tau) s_p, axis and omega one for the recording
//   spin (omega > 0):  s(t) = c + A cos(omega tau) + B sin(omega tau),  tau = t - t_mid
//   otherwise a polynomial of order `order` in (t - t_mid) / t_half,
// fitted by least squares to the fine samples' solved directions (and signal scale), per pass.
#include <Eigen/Core>
#include <vector>

#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/fit/solvers.h"

namespace quadsun::diagnosis {

// The path of a pass fitted to the fine samples' q = (tan alpha_x, tan alpha_y, scale):
// coefficients of s (and of the scale) per basis term, and (when given) (A^T A)^-1 of the basis A
// at the fine samples. False with fewer fine samples than terms + 1.
bool PassPath(const Data& d, const Data::Pass& pass, const Nuisance& q,
              const Data::PathModel& model, std::vector<Eigen::Vector4d>& coef,
              Eigen::MatrixXd* inverse_normal = nullptr);
// f(t)^T (A^T A)^-1 f(t): the path's prediction variance at t in units of the fine samples' own.
double Leverage(const Data::Pass& pass, const Data::PathModel& model,
                const Eigen::MatrixXd& inverse_normal, double t);
// q on the path at time t.
Eigen::Vector3d PathAt(const Data::Pass& pass, const Data::PathModel& model,
                       const std::vector<Eigen::Vector4d>& coef, double t);

// How far past the fine samples' time span a coarse sample is placed, in spans each way.
inline constexpr double kPathReach = 1.0 / 3;

// The passes (runs of samples without a gap over 3 median steps) and, in each, the coarse samples
// placed on its direction path: those within the fine samples' time span extended by kPathReach
// spans each way, in a pass with at least 5 fine samples (a cubic path and one more). Other coarse
// samples are left out (their entries unused, their signals in d.untested). Without coarse
// samples: no passes.
void BuildPasses(Data& d);

// How well path model m extrapolates, which is its use (the coarse samples lie at the ends of the
// passes): in every pass the outer fifth of the fine samples at each end is held out, the path
// fitted to the rest, and the mean squared direction error (in tan alpha, both components) at the
// held-out samples returned; 1e300 when no pass can be tested.
double PathHoldOutError(const Data& d, const Nuisance& q, const Data::PathModel& m);

// A spin about one axis common to all passes (Data::PathModel::shared) fitted to the fine
// directions q: the axis as the normal of the planes the passes' directions lie in, the rate from
// ds/dt = omega axis x s, both refined by least squares on every fine direction (each pass's s_p
// profiled). False with fewer than 10 fine samples in passes of 3 or more, or no rotation.
bool SharedSpin(const Data& d, const Nuisance& q, Data::PathModel& out);

// The path model that extrapolates best: polynomials of order 1-3, the spin path per pass at the
// rate omega that predicts best (a scan of ln omega from a hundredth of a turn to five turns per
// pass, refined by golden section), and the spin shared by all passes (SharedSpin).
Data::PathModel ChoosePath(const Data& d, const Nuisance& q);

// A pass whose fine directions do not follow a path: their RMS about the pass's path under
// d.path above this, in tan alpha per component (0.6 deg, ~40 times a fine direction's noise).
// A raster scan with even time stamps is one "pass" whose direction jumps at every row's end.
inline constexpr double kPathlessTan = 0.01;
// Drops such passes (their coarse samples untested, entries unused, d.M recounted); true if any.
bool DropPathlessPasses(Data& d, const Nuisance& q);

// The path's error model (Data::path_var, path_kappa, path_drift) under d.path from the fine
// directions q: the variance of the fine directions about their pass's path per component, pooled
// over the passes (residual sum over fine samples minus terms); kappa and the drift D per component
// from the outer fifths of every pass's fine samples held out (the path fitted to the rest): their
// squared error beyond var (1 + f^T (A^T A)^-1 f), fitted as (kappa - 1) var f^T (A^T A)^-1 f +
// D tau^2 (least squares, kappa >= 1, D >= 0).
void PathErrors(Data& d, const Nuisance& q);

// The prior of every placed coarse sample (`placed`: their indices, passes in order, as the
// residuals' prior entries are laid out, Problem::Values): mean the path through the fine
// directions q at its time (scale 1 unless the intensity is fitted), covariance diagonal,
// kappa var f^T (A^T A)^-1 f + D tau^2 per component. A pass whose path cannot be fitted places nothing.
// Under path model m (d.path, or it Moved). A shared spin's axis and rate are not in these
// priors: a fit profiles them (Problem::CoarseDirections).
std::vector<DirectionPrior> PathPriors(const Data& d, const Data::PathModel& m, const Nuisance& q,
                                       std::vector<size_t>& placed);

// Where the fine directions q put a shared spin's axis and rate, relative to d.path's (in
// PathModel::Moved's parameters): one Gauss-Newton step of the spin's fit to them (SharedSpin's
// residuals, s_p per pass profiled) from d.path. d.path was fitted under the model of its time;
// a fit that moves the model moves the fine directions, and with them the centre of the prior that
// they give the axis and rate (Problem::CoarseDirections). Zero without a shared spin.
Eigen::Vector3d SharedSpinShift(const Data& d, const Nuisance& q);

}  // namespace quadsun::diagnosis
