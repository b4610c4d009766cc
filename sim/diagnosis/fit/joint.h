#pragma once
// The diagnosis's fit stated once, as one least-squares problem solved by Ceres with the sample
// directions eliminated by the Schur complement (docs/diagnosis_truthless.md, "The joint
// problem"). The part of the estimator it states: a Problem (sim/diagnosis/fit/problem.h) whose
// samples fix their own directions -- no coarse samples placed on direction paths -- with or
// without a fitted intensity, and truth mode (the recording's sun vectors: no direction blocks,
// the residuals of x alone, solved by a dense QR). Fit (sim/diagnosis/fit/solvers.h) minimises
// by variable projection, and with FitMinimizer::kJointFirst starts with this solve and finishes
// by variable projection; the two are checked against each other
// (tests/sim/diagnosis/fit/joint_test.cpp).
//
// Unknowns, in two kinds of parameter blocks:
//   q_k = (u_k, v_k) = (tan alpha_x, tan alpha_y) of sample k, one block per sample that has a used
//       entry (the "e-blocks" Ceres eliminates); u, v is the chart of the sun hemisphere on the
//       tangent plane at the boresight, s = (u, v, 1)/|(u, v, 1)|, valid for every direction with
//       s_z > 0, so no manifold is needed; bounded by Data::tan_bound per component; with a fitted
//       intensity (Data::intensity) a third component a_k, the sample's signal scale;
//   x = the Problem's scaled parameters (G and the active effects', v = v0 + scale x), bounded by
//       the Problem's lo, hi.
// Residuals, one block of 4 per sample (the channels A..D):
//   r_ki = use_ki (y_ki - E[a_k V_i(s(q_k); x, conditions_k)]) / sigma   (a_k = 1 without),
// E the ADC's clip expectation when the nominal has an ADC (Problem::Expect), exactly the entries of
// Problem::Residuals; chi^2 = sum r_ki^2 is minimised over (q, x) jointly. Each residual block
// depends on its own q_k and on x only, so the normal equations have the arrow shape
//   [ E^T E   E^T F ] [dq]     E block-diagonal (one 4 x 2 or 4 x 3 block per sample),
//   [ F^T E   F^T F ] [dx],    F the 4 n x p columns of the global parameters,
// and Ceres solves the reduced system S dx = ..., S = F^T F - F^T E (E^T E)^-1 E^T F (DENSE_SCHUR),
// then back-substitutes every dq_k: the same elimination the variable projection does by hand.
//
// The residuals and Jacobians of all samples are computed together before Ceres asks for them
// (ceres::EvaluationCallback): the batched forward model (NoiselessSignalsMany, 64 points per call,
// OpenMP over blocks) at the point, then forward differences -- one batched evaluation with every
// u_k moved (sample k's residuals depend on q_k alone, so one evaluation gives all n columns of
// du), one with every v_k (and a_k) moved, one per global parameter: 3 + p (4 + p) evaluations per
// Jacobian instead of 2 n + p. The per-sample cost functions copy their block from that cache.
// Ceres's linear algebra runs on one thread (its parallel Schur elimination sums in the order the
// threads arrive, so the result would depend on the thread count); the forward model on
// Data::threads.
#include <Eigen/Core>
#include <string>

#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

struct JointOptions {
  int max_iterations = 100;           // Levenberg-Marquardt iterations
  double function_tolerance = 1e-10;  // relative change of chi^2 at which it stops
  double chi2_tolerance = 0;          // ... or the absolute gain of a successful step (0: none)
  double parameter_tolerance = 1e-10;
  double direction_step = 1e-7;  // forward-difference step in tan alpha
  double parameter_step = 1e-6;  // forward-difference step in scaled parameters
};

struct JointResult {
  Eigen::VectorXd x;      // the scaled parameters at the minimum
  std::vector<double> v;  // their natural values (Problem::Natural)
  Nuisance directions;    // every sample's (u, v, 1); the start for samples without a used entry
  double chi2 = 0;        // sum of the squared weighted residuals at the minimum
  int iterations = 0;
  int evaluations = 0, jacobians = 0;  // of the residuals, and of their Jacobian
  bool converged = false;              // by a tolerance
  bool iteration_limit = false;        // stopped at max_iterations
  std::string report;                  // Ceres's one-line summary
};

// Minimises chi^2 of p over its parameters and (truthless) every sample's nuisance jointly, from
// x0 and the nuisances q0 (truthless: one per sample, e.g. StartDirection's or a previous fit's;
// ignored in truth mode). p must have no placed coarse samples (throws std::invalid_argument
// otherwise: the coarse samples' direction paths are not stated here yet).
JointResult SolveJointly(const Problem& p, const Eigen::VectorXd& x0, const Nuisance& q0,
                         const JointOptions& options = {});

}  // namespace quadsun::diagnosis
