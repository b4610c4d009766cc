#pragma once
// Signatures: when the library leaves a mismatch, what is left described as a smooth function of
// one explanatory variable at a time, chosen on held-out samples (docs/diagnosis_signatures.md).
//
// For entry (sample k, channel i) with recorded value y_ki and the final model's expected value
// m_ki, the residual r_ki = y_ki - m_ki is modelled as
//   additive:        r_ki = f(x_ki)
//   multiplicative:  r_ki = l_ki f(x_ki),  l_ki = m_ki - V_0 the light's part of the model
// (V_0 the reference of an inverted output, else 0: models/empirical.h)
// over one variable x:
//   level          x = m_ki, the channel's own modelled signal (a transfer curve)
//   direction      x = (tan alpha_x, tan alpha_y) of sample k (the sun in the sensor frame)
//   time           x = t_k (the sample's order when there is no time)
//   temperature    x = T_k (a temp_C column)
//   rate           x = dm_ki/dt, the modelled signal's time derivative (central differences)
//   other_channel  x = m_kj, another channel's modelled signal (one channel i explained by j)
// in a scope: one function common to all channels, one channel alone, or each channel its own.
// f is a cubic B-spline (models/empirical.h, CubicBsplineBasis: the forward model evaluates the
// same) with nb coefficients on uniform knots over the range of x (direction: the
// tensor product of two, nb per axis), fitted by least squares with a light second-difference
// penalty; a one-channel f, or an additive f common to all channels, together with one common
// relative gain a (r_ki += a L_ki on every entry, L_ki = G dm_ki/dG the light's part of the model,
// SignatureData::light -- 0 on a saturated entry -- or m_ki - V_0 for a function of a modelled
// signal: the G the library fitted was pulled by the mismatch itself, so a dead channel would
// otherwise read as every channel's fault, and a glint beside saturation as each channel's own;
// with each channel its own f, or a common multiplicative one, the gain has no anchor and is not
// fitted). The complexity and the winner (variable, form, scope) are chosen by K-fold
// cross-validation, never by the in-sample chi^2, on held-out blocks that are whole regions of the
// recording (ValidationBlocks, chosen from its shape): whole scan lines or passes dealt round-robin
// when the samples form such runs, else contiguous tiles of the direction field (bands along a
// line), else contiguous spans of the sample order. A function that only interpolates between
// neighbouring samples does not predict a whole held-out line or tile; physics does. A candidate's
// score is the held-out chi^2 it removes,
//   gain = sum over held-out entries of (r^2 - (r - f_-fold)^2) / sigma^2.
// The winner's score on the interleaved blocks (kFoldBlock consecutive samples dealt round-robin,
// which measure interpolation) is kept beside it (docs/diagnosis_signatures.md).
// The trial chosen is the one with the fewest coefficients among those whose gain is within
// MinGain(M) of the best (the one-standard-error rule). It is reported when its gain exceeds
// MinGain(M) = 25 + 2 sqrt(M) (M used entries: the
// spread of the best of a few hundred candidates' gains on noise alone stays far under it) and
// removes at least kMaterial of the held-out excess; a second one is sought on what the first
// leaves under the same rules. With each channel its own function, the channels whose function
// gains less than MinGain on its own entries are dropped.
// Truthless (a recording without sun vectors), each sample's direction was solved with the model,
// and it moves with anything added to the model: a fault on one channel pulls the solved direction
// and so reads, in the residuals, spread over all four channels. To first order the direction
// moves by least squares on the sample's own entries, so that what the residuals show of a function
// f is Q_k f_k, Q_k = I - E_k (E_k^T E_k)^-1 E_k^T over sample k's used entries, E_k the derivatives
// of its expected values with respect to its direction (SignatureData::direction_jacobian): the
// Schur complement of the joint problem's direction blocks (sim/diagnosis/fit/joint.h). Every basis
// column is projected so and a trial's functions and common gain solved as one system (Q_k couples
// a sample's channels); the one-channel function of a one-channel fault then fits its residuals
// where, unprojected, only every channel's own could. The signature's values (SignatureValues) are
// the projected ones: the model's values with the directions re-solved with it, to first order.
// The held-out figures are on the report's scale: the model's chi^2 over the same entries, noise
// and degrees of freedom (SignatureData::dof), so a model at the noise reads chi^2/dof ~ 1.
#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "models/sensor_model.h"

namespace quadsun::diagnosis {

enum class SignatureVariable { kLevel, kDirection, kTime, kTemperature, kRate, kOtherChannel };
enum class SignatureForm { kAdditive, kMultiplicative };
// The held-out blocks of the cross-validation: whole runs of samples (scan lines, turntable lines,
// passes), contiguous tiles of the direction field (bands along a single line), or contiguous spans
// of the sample order (one direction throughout).
enum class ValidationBlocks { kLines, kTiles, kSpans };
const char* BlocksName(ValidationBlocks b);     // "whole lines or passes", ...
const char* VariableName(SignatureVariable v);  // "level", "direction", ...
const char* FormName(SignatureForm f);          // "additive", "multiplicative"

// What the signatures are sought in: the used samples and their final model.
struct SignatureData {
  std::vector<Channels> y, model;    // recorded values, the final model's expected values [V]
  std::vector<uint8_t> use;          // 4 per sample
  std::vector<Eigen::Vector2d> tan;  // (tan alpha_x, tan alpha_y) per sample
  std::vector<double> t;             // [s]; empty: none (time is then the sample order)
  std::vector<double> T;             // [deg C]; empty: no temperature
  double sigma = 0;                  // noise per entry [V]
  // V_0: the inverted output's reference [V] (0 without one); a multiplicative form and the
  // common gain scale m - V_0, the part of the model that follows the light.
  double reference_V = 0;
  // Per sample, the model's change for a relative change of the light, G dm/dG [V] (the common
  // gain's column: on a saturated entry 0, on a dark offset's part 0); empty: m - V_0.
  std::vector<Channels> light;
  // Degrees of freedom of the model's fit (used entries less its parameters): the held-out
  // figures' denominator, as the report's chi^2/dof; 0: the used entries.
  double dof = 0;
  int threads = 1;  // the search's (its result does not depend on them)
  // Truthless: per sample the derivatives of its four expected values [V] with respect to its
  // solved direction's components (DirectionJacobians, sim/diagnosis/fit/problem.h; the third
  // column the scale with a fitted intensity, else 0), for the projection above; a zero matrix
  // for a sample whose direction is not its own (placed on a path). Empty: the directions are
  // the truth (no projection).
  std::vector<Eigen::Matrix<double, 4, 3>> direction_jacobian;
};

struct Signature {
  SignatureVariable variable = SignatureVariable::kLevel;
  SignatureForm form = SignatureForm::kAdditive;
  // The channels it applies to (0-3 for A-D); `common`: one function shared by them all, else one
  // function per channel listed. other_channel: `source` is the channel j whose signal is x.
  std::vector<int> channels;
  bool common = false;
  int source = -1;
  int nb = 0;                         // B-spline coefficients (per axis for direction)
  double lo = 0, hi = 0;              // range of x (direction: alpha_x's tan)
  double lo2 = 0, hi2 = 0;            // direction: alpha_y's tan
  std::vector<Eigen::VectorXd> coef;  // per function (one when common)
  // The common relative gain fitted with a one-channel or a common additive function on every
  // used entry, in its channel or not: the residual model is scale * L_ki + f(x_ki) (the
  // baseline's G was fitted against the mismatch); 0 for each channel's own functions.
  double scale = 0;
  // Held-out figures on the report's scale: chi^2 / dof before and after (a second signature's
  // before is the first's after) and the share of the model's excess chi^2 over its dof that it
  // removes, in [0, 1]; on the blocks of `blocks` and, beside them, on interleaved blocks of
  // consecutive samples (which measure interpolation).
  double chi2_dof_held_out_before = 0, chi2_dof_held_out_after = 0, held_out_removed = 0;
  double chi2_dof_held_out_after_interleaved = 0, held_out_removed_interleaved = 0;
  ValidationBlocks blocks = ValidationBlocks::kLines;
  size_t block_count = 0;                 // lines, tiles or spans the recording was divided into
  double gain = 0, gain_interleaved = 0;  // held-out chi^2 removed
  double parameters = 0;                  // coefficients (and the common gain when fitted)
  // Its size: the RMS of its values over its entries, overall and per channel (0 outside it) [V].
  double size_V = 0;
  double channel_size_V[4] = {0, 0, 0, 0};
  std::string text;  // in words
};

// The signatures of `data`, best first: none, one or two (see the header comment).
std::vector<Signature> FindSignatures(const SignatureData& data);

// Truthless: the directions solved again, from those of `from`, with signatures in the model
// (their forward model's empirical effect) -- or, `without` >= 0 (signatures then empty), under
// the model alone from every channel's entries but that one's -- and the data at them: the model's
// values without the signatures, their derivatives with them, y, use, t, T and the settings as
// before; nothing when the signatures cannot be put in the forward model (the rate variable).
using Resolve = std::function<std::optional<SignatureData>(const std::vector<Signature>& signatures,
                                                           int without, const SignatureData& from)>;
// Truthless: FindSignatures with the directions re-solved with what it finds, as the joint problem
// solves them (the projection above is their first-order move; a fault of hundreds of mV moves a
// direction beyond it): found at the given directions, the directions solved again with the
// signatures in the model and the search repeated on the data there -- at most kResolveRounds
// times, until the same signatures (variable, form, channels, knots) come back. Returns the last
// set, `found_on` the data it was found on (its model, directions and derivatives: what
// SignatureValues of these signatures takes); their held-out figures "before" are the given data's
// (the model's own, at its own directions), "after" what they leave at the re-solved ones.
inline constexpr int kResolveRounds = 3;
std::vector<Signature> FindSignatures(const SignatureData& data, const Resolve& resolve,
                                      SignatureData& found_on);

// The signature's values [V] at every entry of `data`: scale * m, plus f on its channels (with
// direction derivatives, each sample's four projected by its Q_k: see above).
std::vector<Channels> SignatureValues(const Signature& s, const SignatureData& data);

// The model plus the signatures, as the residuals see them: m + their values; with direction
// derivatives y - Q_k (y - m - their unprojected values) per sample, the values with every
// direction moved to first order from where the data's were solved (m + the projected values
// where the model alone solved them).
std::vector<Channels> DescribedValues(const std::vector<Signature>& signatures,
                                      const SignatureData& data);

// `model` with the signatures in it: their functions as its empirical effect and their common
// gain as its G, G (1 + scale) -- the light's change, as the search fitted it (SignatureData::
// light), not a term after saturation. When one of them is a function of a modelled signal
// (level, other_channel, rate: a change of G would move its x) the gain stays the empirical
// effect's `scale` term, m - V_0 after the model, as that one's search fitted it.
// (A direction or time function's gain beside such a one is then applied the same way, exact
// where the model is linear in G.)
SensorConfig WithSignatures(const SensorConfig& model, const std::vector<Signature>& signatures);

// The signatures (one or two, best first) as the forward model's empirical effect, switched on
// (models/empirical.h): what diagnose writes into fitted.toml.
EmpiricalParams EmpiricalEffect(const std::vector<Signature>& signatures);

}  // namespace quadsun::diagnosis
