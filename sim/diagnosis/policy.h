#pragma once
// The diagnosis' decision thresholds, in one place with their reasons (docs/diagnosis.md gives the
// method each belongs to). Algorithmic constants that decide nothing (chunk sizes, grid steps of a
// figure, B-spline sizes) stay with their code. `kPolicy` is the one instance the stages read.
#include <cstddef>

namespace quadsun::diagnosis {

struct DiagnosisPolicy {
  // --- Data (diagnose.cpp) ---
  // Minimum samples that fix their own direction (more than the parameters of any model).
  size_t min_samples = 10, min_samples_truthless = 20;
  // Repeats that exceed the neighbouring samples' second differences by this factor hold a drift.
  double repeat_drift = 1.2;
  // The selection is run again when the re-estimated noise differs by more than this share.
  double noise_change = 0.03;

  // --- Wiring step (select/wiring.cpp) ---
  double gross_misfit = 0.02;     // baseline RMS over G that calls for the wiring step
  size_t wiring_subsample = 400;  // samples the alternatives are compared on
  double wiring_material = 0.5;   // share of the mismatch a wiring fault must remove
  int wiring_refits = 3;          // refits of the best from where the last one stopped

  // --- Greedy selection (select/selection.cpp) ---
  // A candidate whose first Gauss-Newton step predicts under this share of the chi^2 gain naming
  // needs is not fitted (its predicted delta BIC is reported, marked screened).
  double screen_fraction = 0.1;
  // Screening on a subsample (above DiagnosisOptions::screen_above_samples): each round's
  // candidates are fitted first on `screen_samples`, and at most `contenders` with a positive
  // delta BIC there are fitted on every sample.
  size_t screen_samples = 4000, contenders = 4;
  // A contender predicted to fall short of the best one fitted on every sample by more than this
  // share of its delta BIC is not fitted there.
  double contender_margin = 0.05;
  // Truthless rounds of a recording above twice `truthless_screen_samples` samples are screened
  // on that many (selection.cpp, ScreenSize: a direction solve per sample per evaluation makes
  // every fit on every sample 10x truth mode's).
  size_t truthless_screen_samples = 1500;
  // A fit that stops at its evaluation limit still gaining is continued from where it stopped, up
  // to this many times (FitContinued: the selection's FitAndAssess and the profiled sigmas of
  // diagnose.cpp): a truthless fit along a valley the directions nearly absorb (a curvature run
  // toward its bound) left named and stopped, the next round's every candidate gained 50-100 in
  // chi^2 by finishing its fit (the 6000-sample spin).
  int fit_continuations = 2;

  // --- Signatures (signature/signature.cpp) ---
  // A signature is reported only when its held-out chi^2 gain exceeds min_gain_base +
  // min_gain_per_root_entry sqrt(M) (the spread of the held-out chi^2 of noise alone over M
  // entries, with margin) and at least `signature_material` of the held-out excess.
  double min_gain_base = 25, min_gain_per_root_entry = 2;
  double signature_material = 0.1;

  // The final model refitted jointly with its signatures (diagnose.cpp, RefitWithDescription): at
  // most this many rounds (fit together, signatures sought again) while the described score falls,
  // for signatures of at most joint_max_coefficients coefficients.
  int joint_rounds = 3;
  int joint_max_coefficients = 40;
  // ... and not kept when an effect's parameter's sigma there exceeds this many times its own: the
  // description stands in for it (a degenerate direction the joint fit wanders along; G, which a
  // multiplicative description shares by design, is not checked).
  double joint_sigma_ratio = 10;
  // Beside the description (diagnose.cpp, EarnBesideTheDescription): each step tries at most this
  // many candidates (the named effects not found, those set aside as immaterial), the best by the
  // gain a Gauss-Newton step predicts, each with its own signatures found on what it leaves.
  int beside_candidates = 4;

  // --- Classification and words (report/) ---
  // A named effect that removes at least this share of the mismatch is found, whatever a free
  // description of the remainder scores.
  double decisive = 0.9;
  // The chi^2/dof the noise alone stays under: 1 + noise_sigmas sqrt(2 / dof) + model_margin (five
  // standard deviations of chi^2/dof and a 5 % margin for the model).
  double noise_sigmas = 5, model_margin = 0.05;
};

inline constexpr DiagnosisPolicy kPolicy{};

}  // namespace quadsun::diagnosis
