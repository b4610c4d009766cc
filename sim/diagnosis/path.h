#pragma once
// Truthless mode with time stamps: the direction path in time of each pass (Data::Pass,
// Data::PathModel in sim/diagnosis/problem.h), on which the samples too dimly lit to fix their own
// direction are placed.
//   spin (omega > 0):  s(t) = c + A cos(omega tau) + B sin(omega tau),  tau = t - t_mid
//   otherwise a polynomial of order `order` in (t - t_mid) / t_half,
// fitted by least squares to the fine samples' solved directions (and signal scale), per pass.
#include <Eigen/Core>
#include <vector>

#include "sim/diagnosis/problem.h"

namespace quadsun::diagnosis {

// The path of a pass fitted to the fine samples' q = (tan alpha_x, tan alpha_y, scale):
// coefficients of s (and of the scale) per basis term. False with fewer fine samples than terms + 1.
bool PassPath(const Data& d, const Data::Pass& pass, const Nuisance& q,
              const Data::PathModel& model, std::vector<Eigen::Vector4d>& coef);
// q on the path at time t.
Eigen::Vector3d PathAt(const Data::Pass& pass, const Data::PathModel& model,
                       const std::vector<Eigen::Vector4d>& coef, double t);

// The passes (runs of samples without a gap over 3 median steps) and, in each, the coarse samples
// placed on its direction path: those within the fine samples' time span extended by a tenth each
// way, in a pass with at least 5 fine samples (a cubic path and one more). Other coarse samples are
// left out (their entries unused, their signals in d.untested). Without coarse samples: no passes.
void BuildPasses(Data& d);

// How well path model m extrapolates, which is its use (the coarse samples lie at the ends of the
// passes): in every pass the outer fifth of the fine samples at each end is held out, the path
// fitted to the rest, and the mean squared direction error (in tan alpha, both components) at the
// held-out samples returned; 1e300 when no pass can be tested.
double PathHoldOutError(const Data& d, const Nuisance& q, const Data::PathModel& m);

// The path model that extrapolates best: polynomials of order 1-3, and the spin path at the rate
// omega that predicts best (a scan of ln omega from a tenth of a turn to five turns per pass,
// refined by golden section).
Data::PathModel ChoosePath(const Data& d, const Nuisance& q);

// The coarse samples' per-entry sigma (Data::coarse_sigma) from the path's held-out direction
// variance per component `var_dir` and each sample's signal slopes in direction under model c.
void CoarseSigma(Data& d, const SensorConfig& c, const Nuisance& q, double var_dir);

// Locate weighs every entry with d.sigma: a coarse sample's residual is scaled to that unit,
// (y - m) sigma / sigma_entry, as a model value.
std::vector<Channels> ForLocate(const Data& d, std::vector<Channels> m);

}  // namespace quadsun::diagnosis
