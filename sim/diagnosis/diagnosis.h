#pragma once
// Diagnosis: compare a recording with a nominal model, locate where they disagree, name the physics
// the model left out, fit it and show the fit improve (`quadsun diagnose`, docs/diagnosis.md).
//
// Model of the recording. For sample k with sun vector s_k (truth) the model predicts the expected
// recorded value of channel i,
//   m_ki(theta) = E[ clip(V_ki(theta) + n, 0, FS) ],  n ~ N(0, sigma^2)
// where V_ki is the forward model of models/sensor_model.h without noise and ADC (its electronics
// chain up to saturation and crosstalk, eq. 18) and the clip expectation is applied only when the
// nominal model has the adc switch on (a dark channel's noise is clipped at 0, which would
// otherwise look like a dark offset). theta = (G, parameters of the effects added so far).
// Weighted residuals r_ki = (y_ki - m_ki) / sigma; chi^2 = sum r^2 over the M used entries.
//
// 1. Baseline: fit G alone (Levenberg-Marquardt, Eigen's MINPACK port, forward-difference
//    Jacobian in scaled parameters; covariance sigma^2 (J^T J)^-1 scaled by max(1, chi^2/dof)).
//    Noise sigma from the data: pooled variance of repeated sun vectors where at least 10 sun
//    vectors repeat, otherwise the second differences d_k = r_{k-1} - 2 r_k + r_{k+1} of the
//    baseline residuals along the recording's order (time or scan order; triples with uneven or
//    large steps left out): sigma = 1.4826 MAD(d) / sqrt(6). A smooth model error cancels in d to
//    first order and the MAD ignores the few triples at kinks (saturation onsets, gap crossings).
// 2. Locate: per channel (chi^2 excess), against signal level (quantile bins of the measured level,
//    a bin flagged when its mean residual exceeds 5 standard errors and sigma), over attitude (RMS
//    residual in sigma on a 15 x 15 map over alpha_x, alpha_y) and over time (20 bins).
// 3. Name: every candidate of the library (EffectLibrary) is fitted together with what is already
//    in the model (G and all added effects refitted), and scored by
//      BIC = chi^2 + p ln M,  delta_BIC = BIC(current) - BIC(with candidate).
//    The best is added when delta_BIC > significance_bic (10: "very strong" on Kass and Raftery's
//    scale); candidates whose BIC lies within ambiguity_bic of the best are reported with it as
//    ambiguous. Repeat until no candidate is significant (or max_effects).
// 4. Truthless mode (no sun vectors): each sample's direction (tan alpha_x, tan alpha_y) and, with
//    fit_intensity, a signal scale are nuisance parameters solved per sample by damped Gauss-Newton
//    at every evaluation (variable projection); samples with at least three channels above
//    max(10 sigma, 1 % G) are used (four with fit_intensity), and effects that only move the spot
//    (offset, rotation, height, refraction) are not candidates: a direction absorbs them exactly
//    or to first order — except the detector offset when the cosine factor is on and the
//    intensity is not fitted (Candidate::truthless_via_cosine: the cosine of the direction that
//    puts the spot back differs to first order in the offset). The noise comes from --noise or
//    the nominal model's noise switch: without sun vectors it cannot be told from model error
//    sample by sample. With time stamps, samples with fewer lit channels are placed on the direction path in time of their pass (problem.h, Data),
//    their weights carrying the path's own error.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"

namespace quadsun {

// Names of the candidate effects, in the order they are tried (sim/diagnosis/model/library.h).
const std::vector<std::string>& EffectLibrary();

struct DiagnosisOptions {
  std::vector<std::string> library;  // candidates to try; empty: the whole library
  double significance_bic = 10;      // delta_BIC needed to add an effect
  double ambiguity_bic = 10;         // BIC gap under which two candidates are "equally good"
  int max_effects = 4;
  // An effect is named only when it removes at least this share of the mismatch (the chi^2 excess
  // over the noise), whenever that excess is detectable (above 3 sqrt(2 dof)).
  double material_fraction = 0.1;
  double noise_sigma_V = 0;    // > 0: given (quantisation added when the adc is on); 0: estimated
  bool truthless = false;      // ignore the sun vectors; fit each sample's direction
  bool fit_intensity = false;  // truthless: also a per-sample signal scale
  // The recording was inverted on reading (--invert / --reference-V): inverted_output is then in
  // the nominal model and not a candidate.
  bool inverted_given = false;
  // The row selection the recording was read with (RowSelection::Describe: "--where '...'
  // --split ..."; empty: every row), recorded in the report and fitted.toml.
  std::string selection;
  int threads = 0;  // 0: OpenMP default
  // Recordings of more samples than this have each selection round screened on a subsample
  // (sim/diagnosis/select/selection.cpp), and truthless ones above 3000 samples on ~1500; 0:
  // never (every candidate fitted on every sample).
  size_t screen_above_samples = 8000;
  // Called with the current stage ("round 2: fitting detector_offset (3/14)") from the calling
  // thread, for a progress line; may be empty.
  std::function<void(const std::string&)> progress;
};

struct FittedParameter {
  std::string key;  // the scenario key, e.g. "effects.detector_offset.dx_mm" (models/effects.h)
  double value = 0, sigma = 0;
  // The uncertainty of the model choice: half the range of the parameter over the final model and
  // the `variants` the search fitted on every sample that fit as well (chi^2 within
  // DiagnosisOptions::ambiguity_bic of the final's: the final model with one more effect, or with
  // an ambiguous one instead). 0 with no such variant; sigma is the final fit's curvature alone.
  double model_spread = 0;
  int variants = 0;
  // Truthless: sigma from the profiled chi^2 (a parameter the directions nearly absorb,
  // ProfileSigma in sim/diagnosis/fit/solvers.h), not from the fit's J^T J.
  bool profiled = false;
};

struct FitQuality {
  double rms_V = 0;     // RMS of the unweighted residuals over the used entries
  double chi2_dof = 0;  // chi^2 / (M - p - nuisance)
  double dof = 0;       // M - p - nuisance (at least 1)
  double bic = 0;
  int n_params = 0;
};

struct CandidateScore {
  std::string name;
  double delta_bic = 0;  // screened: the delta BIC a Gauss-Newton step predicts
  FitQuality fit;
  std::vector<FittedParameter> params;
  // Rejected early without a fit: the predicted chi^2 gain was under a tenth of what naming needs.
  bool screened = false;
  // Fitted (or predicted) only on the round's screening subsample of this many samples (a
  // recording above DiagnosisOptions::screen_above_samples, or a truthless one above 3000,
  // sim/diagnosis/select/selection.cpp):
  // delta_bic and the fit quality are then the subsample's, on its scale. 0: on every sample.
  size_t screened_on = 0;
};

struct AddedEffect {
  std::string name;
  std::vector<FittedParameter> params;
  double rms_after_V = 0, chi2_dof_after = 0, delta_bic = 0;
  // Share of the mismatch it removed: (chi^2 before - chi^2 after) / (chi^2 before - dof), the
  // excess over the noise when it was added.
  double mismatch_removed = 0;
  std::string explanation;
  std::vector<std::string> ambiguous_with;
  std::string
      setting;  // a discrete setting found, e.g. effects.channel_swap.mapping = "A=A,B=D,..."
  // Found in one fit with the effect before it (a combination of the wiring step): its
  // mismatch_removed is the combination's, counted once.
  bool with_previous = false;
  // Named beside the description of what the library leaves (a candidate the selection set aside
  // as immaterial, docs/diagnosis_signatures.md, "Beside the description"): how much the
  // described score -- held-out chi^2 plus ln M per parameter, the model's own signatures
  // found again on what it leaves -- fell when it was added; 0 for an effect the selection named.
  double described_gain = 0;
};

// A candidate the data favour (delta_BIC above the significance) that is not named as found: its
// best fit needs implausible parameters, ends on a search bound, or removes too little of the
// mismatch. `reason` says which, with the values.
struct RejectedCandidate {
  std::string name, reason;
  double delta_bic = 0, mismatch_removed = 0;
  // The data preferred it to what was named in its round (or nothing was named then): the verdict
  // lists these.
  bool preferred = false;
  // Set aside for removing too small a share of the mismatch (significant and plausible): the
  // candidates tried again beside the description of what the library leaves.
  bool immaterial = false;
  std::vector<FittedParameter> params;
};

// Where a region of disagreement lies: one channel, a band of a channel's level, a part of the
// field, a span of time, a span of temperature.
enum class RegionKind { kChannel, kLevel, kAttitude, kTime, kTemperature };
const char* RegionKindName(RegionKind k);  // "channel", "level", "attitude", "time", "temperature"

struct Region {
  RegionKind kind = RegionKind::kChannel;
  std::string text;         // in words and numbers
  double significance = 0;  // how many standard errors (or sigma) the residual is off
  char channel = 0;         // 'A'..'D' for channel and level regions, else 0
};

// Per-sample RMS residual / sigma binned over the attitude: a 15 x 15 map over (alpha_x, alpha_y),
// or, for a line scan (the samples' extent across the line under 2 % of the extent along it, or
// both under 0.001 deg), bins along the line's axis (dims 1: ny = 1 along alpha_x, nx = 1 along
// alpha_y), or one cell for a single direction (dims 0).
struct ResidualMap {
  int dims = 2;
  int nx = 0, ny = 0;
  double ax0 = 0, ax1 = 0, ay0 = 0, ay1 = 0;  // [deg] extent (widened to 1 deg where it is ~0)
  std::vector<double> value;                  // ny x nx, NaN where empty
};

// What the library leaves, modelled from the data (sim/diagnosis/signature/signature.h): the residual as a
// smooth function of one variable, chosen and scored on held-out samples.
struct SignatureFound {
  std::string variable;  // level | direction | time | temperature | rate | other_channel
  std::string form;      // additive | multiplicative
  std::string channels;  // the channels it applies to, e.g. "C" or "ABCD"
  bool common = false;   // one function for all its channels (else one each)
  std::string source;    // other_channel: the channel whose modelled signal it follows
  // Held-out figures on the report's scale (the final model's used entries, noise and dof, so a
  // model at the noise reads chi^2/dof ~ 1): the share of the model's excess chi^2 it removes, in
  // [0, 1], and chi^2/dof before and after, on held-out blocks that are whole regions of the
  // recording (`validation`: whole lines or passes, tiles of the direction field, spans of the
  // order; `blocks` of them) and, beside them, on interleaved blocks of 16 consecutive samples.
  double held_out_removed = 0;
  double chi2_dof_held_out_before = 0, chi2_dof_held_out_after = 0;
  double held_out_removed_interleaved = 0, chi2_dof_held_out_after_interleaved = 0;
  std::string validation;
  size_t blocks = 0;
  double parameters = 0;          // its coefficients (and the common gain when fitted)
  double size_V = 0;              // RMS of its values over its entries
  double channel_size_V[4] = {};  // the same per channel A-D (0 outside it)
  std::string text;               // in words
  // The function itself, for its figure: 1-D, its x values and each function's values (V when
  // additive, a fraction of the model when multiplicative), labelled by channel; direction, a map
  // over (alpha_x, alpha_y) of the first function.
  std::string x_label;
  std::vector<double> x;
  std::vector<std::pair<std::string, std::vector<double>>> curves;
  ResidualMap map;
};

// Mean angle errors [deg] over the fine-mode samples of the poly algorithm, calibrated on a model's
// noise-free signals at the recording's sun vectors (truth mode only).
struct AngleAccuracy {
  bool computed = false;
  std::string note;                     // why not, or how (compensation left out ...)
  double nominal_predicted = NAN;       // nominal calibration on the nominal model's signals
  double recording_nominal = NAN;       // nominal calibration on the recording (what the user gets)
  double fitted_predicted = NAN;        // nominal calibration on the fitted model's signals
  double recording_recalibrated = NAN;  // calibration on the fitted model, on the recording
  // With signatures: the fitted model with them as its empirical effect (models/empirical.h).
  double empirical_predicted = NAN;  // nominal calibration on the empirical model's signals
  double recording_empirical = NAN;  // calibration on the empirical model, on the recording
  size_t n = 0;
};

// Where the noise sigma came from.
enum class NoiseMethod {
  kGiven,              // --noise (quantisation added)
  kNominalSwitch,      // truthless: the nominal model's noise switch
  kRepeats,            // pooled variance of repeated sun vectors
  kSecondDifferences,  // second differences of residuals along the recording
};

// One stage of a diagnosis run and what it cost: wall time and peak memory (not deterministic:
// the command's summary only, DiagnosisCostSummary) and the samples its fits used (report.json,
// report.md).
struct StageCost {
  std::string stage;
  double seconds = 0;
  size_t samples = 0;  // 0: not recorded
  double peak_MB = 0;  // the process's peak resident memory at the stage's end
};

struct Diagnosis {
  std::string recording, model;
  std::string selection;        // DiagnosisOptions::selection
  std::vector<StageCost> cost;  // every stage, in order
  double peak_memory_MB = 0;    // the process's peak resident memory at the end
  bool truthless = false;
  double noise_sigma_V = 0;
  NoiseMethod noise_source = NoiseMethod::kGiven;
  std::string noise_method;  // in words, with the counts
  size_t samples_total = 0, samples_used = 0, samples_skipped = 0;
  // Truthless: lit samples that could not be tested (no time stamps, or too far from the fine
  // samples of their pass to be placed on its direction path); the verdict says how many.
  size_t untested = 0;
  // Truthless: fine samples whose final direction is held at the edge of the field where 3-4
  // elements can be lit (Data::tan_bound): the model cannot place them inside it.
  size_t at_field_edge = 0;
  double field_edge_tan = 0;         // that bound on |tan alpha| (0 in truth mode)
  std::vector<std::string> skipped;  // reasons (first 20)
  FitQuality baseline, final;
  FittedParameter G_baseline, G_final;
  // explained: the final model fits to the noise (chi^2/dof within 1 + 5 sqrt(2/dof) + 0.05, no
  // region left) with plausible parameters. Then `effects` are the effects found; otherwise they
  // are found only when each removes at least 90 % of the mismatch (a remainder is left, described
  // by `signatures`); the others are moved to `partial` (what the library explains of it).
  bool explained = false;
  // The verdict's tier (sim/diagnosis/report/classify.h): explained, found, partial, described or
  // unexplained.
  std::string classification;
  std::vector<AddedEffect> effects, partial;
  std::vector<RejectedCandidate> rejected;  // first reason per candidate
  // Library candidates that were not tried on this recording, each with the reason (a temperature
  // effect without a temp_C column, an orbit law on a recording shorter than the period, ...).
  std::vector<std::pair<std::string, std::string>> not_tried;
  std::string pattern;  // what the unexplained residual looks like, in words (explained: empty)
  // Not explained: what is left, modelled from the data, best first (at most two; none when no
  // smooth function of one variable gains on held-out samples). `pattern` then says the same.
  std::vector<SignatureFound> signatures;
  // The signatures are those of what the nominal model leaves, which they model better on held-out
  // samples than the library's partial fits with signatures of their own: the verdict then drops
  // the partial explanations (still listed in `partial`).
  bool signatures_replace_partial = false;
  std::vector<std::vector<std::string>> ambiguous;
  std::vector<std::vector<CandidateScore>> rounds;  // every candidate's score, round by round
  // The fits the result relies on (baseline, each named effect's, the final) that did not
  // converge, with how they stopped (sim/diagnosis/fit/solvers.h, FitSummary).
  std::vector<std::string> fit_notes;
  std::vector<Region> regions, regions_after;
  ResidualMap map_before, map_after;
  ResidualMap map_signature;  // with signatures: what the model with them leaves (else empty)
  AngleAccuracy accuracy;
  Scenario fitted;
  std::string verdict;
};

// The figures of a report: (file, "" when written, else why it was skipped), in the order drawn.
using ReportFigures = std::vector<std::pair<std::string, std::string>>;

// Throws InputError for a recording the diagnosis cannot use (dark, saturated throughout, too few
// samples, no sun vectors where they are needed).
Diagnosis Diagnose(const Scenario& nominal, const Recording& rec, const DiagnosisOptions& opt);

// report.json and report.md: functions of the result and of which figures were drawn (none: the
// figures object empty, each image line as if drawn).
std::string DiagnosisJson(const Diagnosis& d, const ReportFigures& figures = {});
std::string DiagnosisMarkdown(const Diagnosis& d, const ReportFigures& figures = {});
// The run's cost in one line: total wall time, peak memory and the `slowest` stages with their
// times ("61.6 s, peak memory 963 MB; slowest stages: round 4: gap_width on every sample 9.4 s, ...").
std::string DiagnosisCostSummary(const Diagnosis& d, size_t slowest = 3);
// report.json, report.md, fitted.toml, residuals_before.png, residuals_after.png into `dir`
// (created), each file written atomically; returns which figures were drawn (report.json is
// DiagnosisJson(d, the returned figures)). Changes nothing of `d`.
ReportFigures WriteDiagnosisReport(const std::string& dir, const Diagnosis& d);

// The concealed-effect generator: the nominal scenario with `effects` planted at the library's
// example magnitudes (values that leave the processed angles plausible, docs/diagnosis.md).
// InputError for an unknown name.
Scenario ConcealEffects(const Scenario& nominal, const std::vector<std::string>& effects);
// The planted parameters of ConcealEffects, as the diagnosis reports them.
std::vector<FittedParameter> PlantedParameters(const Scenario& truth, const std::string& effect);

}  // namespace quadsun
