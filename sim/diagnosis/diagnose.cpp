// Diagnose: the steps of sim/diagnosis/diagnosis.h in order (data, baseline and noise, the wiring
// step and the greedy selection by BIC, final model, accuracy, verdict). The steps live in files of
// their own (samples, path, wiring, selection); this driver knows no effect by name.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/locate.h"
#include "sim/diagnosis/fit/noise.h"
#include "sim/diagnosis/fit/path.h"
#include "sim/diagnosis/fit/samples.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/model/library.h"
#include "sim/diagnosis/policy.h"
#include "sim/diagnosis/report/classify.h"
#include "sim/diagnosis/report/report.h"
#include "sim/diagnosis/select/state.h"
#include "sim/diagnosis/signature/resolve.h"
#include "sim/diagnosis/signature/signature.h"
#include "sim/io/errors.h"

namespace quadsun {
namespace diagnosis {
namespace {

// The context, the data, the base model and the provisional sigma; fills the sample counts.
void Prepare(const Scenario& nominal, const Recording& rec, const DiagnosisOptions& opt,
             Context& ctx, State& s, Diagnosis& out) {
  const SensorConfig& nom = nominal.sensor;
  ctx.nominal = &nominal;
  ctx.opt = &opt;
  ctx.rec = &rec;
  for (const std::string& name : opt.library)
    if (!FindCandidate(name)) throw InputError("--effects: unknown effect '" + name + "'");
  for (const std::string& name : opt.library.empty() ? EffectLibrary() : opt.library)
    ctx.library.push_back(FindCandidate(name));
  if (rec.signals.size() != rec.sun.size())
    throw InputError(rec.path + ": the recording has no signals");
  if (EmpiricalUsesRate(nom.electronics.empirical))
    throw InputError(nominal.source +
                     ": effects.empirical has a rate term, which the diagnosis cannot evaluate "
                     "sample by sample: diagnose with the nominal model before it (switch "
                     "effects.empirical off)");
  if (rec.sun.empty()) throw InputError(rec.path + ": no usable rows" + SkippedNote(rec));
  if (!rec.has_sun && !opt.truthless)
    throw InputError(rec.path +
                     ": no sun vectors (columns sun_x, sun_y, sun_z): the diagnosis needs them, "
                     "or --truthless to fit each sample's direction from its signals");
  Data& d = s.d;
  d.truthless = opt.truthless;
  d.intensity = opt.fit_intensity;
  d.threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  d.adc = nom.electronics.adc.enabled;
  d.fs = nom.electronics.adc.full_scale_V;
  const double au = nom.irradiance.sun_distance_au;
  ctx.G0 = nom.irradiance.EffectiveG_V(nom.optics.HoleArea_mm2()) * au * au;  // G at 1 AU
  ctx.lsb = d.adc ? nom.electronics.adc.Lsb_V() : 0.0;
  out.samples_total = rec.sun.size() + rec.skipped.size();
  out.samples_skipped = rec.skipped.size();
  for (size_t i = 0; i < rec.skipped.size() && i < 20; ++i) out.skipped.push_back(rec.skipped[i]);
  d.y_max = CheckRecording(rec, ctx.G0, ctx.lsb);
  const double sigma0 = ProvisionalSigma(nominal, opt);
  ctx.lit_V = std::max(10 * sigma0, 0.01 * ctx.G0);
  SelectSamples(rec, opt, ctx.lit_V, d);
  if (opt.truthless) d.tan_bound = FineFieldTan(nom);
  ctx.facts.has_temperature = d.has_temperature;
  ctx.facts.has_time = !rec.t_s.empty();
  ctx.facts.t_span = d.t_span;
  ctx.facts.truthless = opt.truthless;
  ctx.facts.inverted_given = opt.inverted_given;
  s.samples_used = d.M / 4;  // every entry of a used sample is used
  s.untested = d.untested.size();
  const size_t min_samples = opt.truthless ? kPolicy.min_samples_truthless : kPolicy.min_samples;
  if (d.FreeSamples() < min_samples)
    throw InputError(rec.path + ": " + std::to_string(d.FreeSamples()) + " usable samples" +
                     (opt.truthless ? " with enough lit channels" : "") +
                     "; the diagnosis needs at least " + std::to_string(min_samples) +
                     " (more than the parameters of any model)" + SkippedNote(rec));
  s.base = nom;
  s.base.electronics.noise.enabled = false;
  s.base.electronics.adc.enabled = false;
  s.base.irradiance.derive_G = false;
  s.base.irradiance.G_V = ctx.G0;
  d.sigma = std::sqrt(sigma0 * sigma0 + ctx.lsb * ctx.lsb / 12);
}

// The baseline fit (G alone) and the noise estimate, then the baseline refitted with it.
void BaselineAndNoise(const Context& ctx, State& s, Diagnosis& out) {
  const DiagnosisOptions& opt = *ctx.opt;
  const SensorConfig& nom = ctx.Nominal();
  Problem p = MakeProblem(s.d, s.base, ctx.G0, {}, {}, nom);
  if (opt.truthless) StartDirections(p, s.d.y, nom);
  Fitted f = FitAndAssess(p);
  s.Adopt(std::move(p), std::move(f));
  if (!s.d.passes.empty()) UpdatePath(s);  // the path order from the data, then the baseline again
  if (opt.noise_sigma_V > 0) {
    out.noise_source = NoiseMethod::kGiven;
    out.noise_method = "given (--noise), quantisation lsb^2/12 added";
    return;
  }
  if (opt.truthless) {
    out.noise_source = NoiseMethod::kNominalSwitch;
    out.noise_method =
        "the nominal model's noise switch, quantisation lsb^2/12 added (truthless mode: without "
        "sun vectors the noise cannot be told from model error sample by sample)";
    return;
  }
  const double dark = DarkLevel_V(ctx.G0);
  out.noise_source = NoiseMethod::kRepeats;
  const std::vector<Channels> baseline = ModelValues(s.p, s.cur.v);
  double sigma = RepeatSigma(s.d, baseline, dark, out.noise_method);
  std::string neighbours;
  const double s2 = SecondDifferenceSigma(s.d, baseline, dark, neighbours);
  // Repeats taken at other times hold whatever the model leaves out that changes between the
  // visits (a drift): when they exceed the neighbouring samples' second differences by a fifth, the
  // latter are the noise, and the report says why.
  if (sigma > 0 && s2 > 0 && sigma > kPolicy.repeat_drift * s2) {
    neighbours += " (the pooled variance of the residuals at repeated sun vectors gave " +
                  Fmt(1e3 * sigma) + " mV: the recording changes between visits beyond the model)";
    sigma = 0;
  }
  if (sigma <= 0) {
    out.noise_source = NoiseMethod::kSecondDifferences;
    sigma = s2;
    out.noise_method = neighbours;
  }
  if (!(sigma > 0))
    throw InputError(ctx.rec->path +
                     ": cannot estimate the noise (no repeated sun vectors and too "
                     "few neighbouring samples); give it with --noise");
  s.d.sigma = sigma;
  s.Refit();
}

// Locate and name, in at most two passes: when sigma came from second differences of the
// *baseline* residuals a large model error can leak into it; it is estimated again from the final
// model's residuals and, if that differs by more than kPolicy.noise_change, the selection reruns with it
// from the baseline state, restored whole.
// The nominal model as the last pass began (G refitted): what signatures are also sought in, so
// that a partial library fit does not bend what is left.
struct BaselineView {
  std::vector<Channels> model;
  std::vector<Eigen::Vector3d> directions;
  SensorConfig config;  // its model (G included)
  double dof = 0;       // its fit's degrees of freedom
};

void LocateAndName(const Context& ctx, State& s, Diagnosis& out, BaselineView& base) {
  const DiagnosisOptions& opt = *ctx.opt;
  const State baseline = s;
  for (const Candidate* e : ctx.library) {
    const std::string why = NotTriedReason(ctx, *e);
    if (!why.empty()) out.not_tried.push_back({e->name, why});
  }
  for (int pass = 0; pass < 2; ++pass) {
    out.noise_sigma_V = s.d.sigma;
    out.baseline = s.cur.quality;
    out.G_baseline = {kSignalKey, s.cur.v[0], s.cur.sigma[0]};
    NoteFit(s, "the baseline fit", s.cur.summary);
    ctx.Say(pass == 0 ? "locating the mismatch" : "noise re-estimated: selecting again");
    base.model = ModelValues(s.p, s.cur.v);
    base.directions = s.Directions();
    base.config = s.p.Build(s.cur.v);
    base.dof = s.cur.quality.dof;
    out.regions = Locate(s.d, base.directions, base.model, s.cur.v[0], out.map_before);
    const double baseline_excess = std::max(0.0, Excess(s.cur));
    WiringStep(ctx, s, baseline_excess);
    for (int round = 0; round < opt.max_effects; ++round)
      if (!SelectionRound(ctx, s, baseline_excess)) break;
    const bool estimated = out.noise_source == NoiseMethod::kSecondDifferences ||
                           out.noise_source == NoiseMethod::kRepeats;
    if (pass == 1 || !estimated || s.effects.empty()) break;
    std::string method;
    const std::vector<Channels> fitted = ModelValues(s.p, s.cur.v);
    const double dark = DarkLevel_V(ctx.G0);
    const double s1 = out.noise_source == NoiseMethod::kRepeats
                          ? RepeatSigma(s.d, fitted, dark, method)
                          : SecondDifferenceSigma(s.d, fitted, dark, method);
    if (!(s1 > 0) || std::abs(s1 / s.d.sigma - 1) <= kPolicy.noise_change) break;
    const auto at = method.find("baseline residuals");
    if (at != std::string::npos) method.replace(at, 18, "fitted model's residuals");
    out.noise_method = method + ", re-estimated after the fit (the baseline's gave " +
                       Fmt(1e3 * out.noise_sigma_V) + " mV)";
    s = baseline;
    s.d.sigma = s1;
    s.Refit();
  }
}

// The final model: uncertainties after the last refit, regions after, the fitted scenario, and
// what the selection state holds. Returns the final model's values (for the verdict).
std::vector<Channels> Finish(const Context& ctx, State& s, Diagnosis& out) {
  // Truthless: the sigma of a parameter the directions nearly absorb from the profiled chi^2.
  std::vector<std::string> profiled;
  if (s.d.truthless && !s.active.empty()) {
    ctx.Say("the profiled sigmas", s.d.y.size());
    const std::vector<double> absorbed = AbsorbedFractions(s.p, s.cur);
    for (int j = 1; j < s.p.n(); ++j)
      if (absorbed[j] > kProfiledAbsorption) {
        ProfileSigma(s.p, s.cur, j, kPolicy.fit_continuations);
        profiled.push_back(s.p.keys[j]);
      }
  }
  size_t o = 1;
  for (size_t i = 0; i < s.active.size(); ++i) {
    s.effects[i].params = Params(s.p, s.cur, o, s.active[i]);
    for (FittedParameter& fp : s.effects[i].params)
      fp.profiled = std::find(profiled.begin(), profiled.end(), fp.key) != profiled.end();
    o += s.active[i]->params.size();
  }
  // The model-choice spread of each found parameter (FittedParameter::model_spread).
  for (AddedEffect& e : s.effects)
    for (FittedParameter& p : e.params) {
      double lo = p.value, hi = p.value;
      for (const State::Variant& v : s.variants) {
        if (!(v.chi2 <= s.cur.chi2 + ctx.opt->ambiguity_bic)) continue;
        const auto at = std::find(v.keys.begin(), v.keys.end(), p.key);
        if (at == v.keys.end()) continue;
        const double x = v.v[at - v.keys.begin()];
        lo = std::min(lo, x), hi = std::max(hi, x);
        ++p.variants;
      }
      p.model_spread = 0.5 * (hi - lo);
    }
  NoteFit(s, "the final fit", s.cur.summary);
  out.final = s.cur.quality;
  out.G_final = {kSignalKey, s.cur.v[0], s.cur.sigma[0]};
  std::vector<Channels> model = ModelValues(s.p, s.cur.v);
  out.regions_after = Locate(s.d, s.Directions(), model, s.cur.v[0], out.map_after);
  out.samples_used = s.samples_used;
  out.untested = s.untested;
  if (s.d.truthless) {
    out.field_edge_tan = s.d.tan_bound;
    for (size_t k = 0; k < s.cur.nuisance.size(); ++k)
      if ((s.d.coarse.empty() || !s.d.coarse[k]) &&
          std::max(std::abs(s.cur.nuisance[k][0]), std::abs(s.cur.nuisance[k][1])) >=
              s.d.tan_bound * (1 - 1e-12))
        ++out.at_field_edge;
  }
  out.effects = s.effects;
  out.rejected = s.rejected;
  out.ambiguous = s.ambiguous;
  out.rounds = s.rounds;
  out.fit_notes = s.fit_notes;
  // The fitted model as a scenario: the recording's sun vectors as its attitude set.
  const Scenario& nominal = *ctx.nominal;
  const SensorConfig& nom = nominal.sensor;
  out.fitted = nominal;
  out.fitted.name = nominal.name + "_fitted";
  out.fitted.sensor = s.p.Build(s.cur.v);
  out.fitted.sensor.electronics.noise = nom.electronics.noise;
  out.fitted.sensor.electronics.noise.enabled = true;
  out.fitted.sensor.electronics.noise.sigma_V =
      std::sqrt(std::max(0.0, s.d.sigma * s.d.sigma - ctx.lsb * ctx.lsb / 12));
  out.fitted.sensor.electronics.adc = nom.electronics.adc;
  if (!ctx.opt->truthless) {
    std::error_code ec;
    const auto abs = std::filesystem::absolute(ctx.rec->path, ec);
    out.fitted.attitudes = AttitudeSpec{FileAttitudes{ec ? ctx.rec->path : abs.string()}, {}};
  }
  return model;
}

// A model and the signatures of what it leaves (sim/diagnosis/signature/signature.h), with the score the
// classification compares (sim/diagnosis/report/classify.h).
struct SignatureSet {
  SignatureData data;
  std::vector<Signature> sigs;
  std::vector<Channels> values;  // the model plus the signatures' values at the samples
  std::vector<Eigen::Vector3d> directions;
  SensorConfig config;  // the model (G included)
  DescribedScore score;
};

// chi^2 of model values m over the used entries of d (their number into *used when given).
double ModelChi2(const Data& d, const std::vector<Channels>& m, double* used = nullptr) {
  double chi2 = 0, M = 0;
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) chi2 += std::pow((d.y[k][i] - m[k][i]) / d.sigma, 2), ++M;
  if (used) *used = M;
  return chi2;
}

// What signatures of `model` are sought in (its fit's degrees of freedom `dof`: the held-out
// figures' scale); truthless, with each sample's direction derivatives (the projection of
// signature.h).
SignatureData DataFor(const State& s, const std::vector<Channels>& model,
                      const std::vector<Eigen::Vector3d>& directions, const SensorConfig& config,
                      double dof) {
  const Data& d = s.d;
  SignatureData sd;
  sd.y = d.y;
  sd.model = model;
  sd.use = d.use;
  sd.sigma = d.sigma;
  if (config.electronics.inverted_output.enabled)
    sd.reference_V = config.electronics.inverted_output.reference_V;
  sd.dof = dof;
  sd.t = d.t;
  sd.threads = d.threads;
  if (d.has_temperature)
    for (const Conditions& c : d.at) sd.T.push_back(c.T_C);
  for (const Eigen::Vector3d& u : directions) sd.tan.push_back({u.x() / u.z(), u.y() / u.z()});
  const Nuisance q = NuisanceOf(directions);
  sd.direction_jacobian = DirectionJacobians(d, config, q);
  sd.light = LightResponse(d, config, q);
  return sd;
}

// The signatures of `model` (its fit's degrees of freedom `dof`: the held-out figures' scale).
SignatureSet Find(const Context& ctx, const State& s, const std::vector<Channels>& model,
                  const std::vector<Eigen::Vector3d>& directions, const SensorConfig& config,
                  double dof) {
  const Data& d = s.d;
  SignatureSet set;
  set.directions = directions;
  set.config = config;
  // Truthless: the directions move with a signature, and are solved again with it (MakeResolve):
  // the signatures and their data at the directions they were last found at.
  set.data = DataFor(s, model, directions, config, dof);
  SignatureData& sd = set.data;
  ctx.Say("signatures of what is left");
  double M = 0;
  const double chi2 = ModelChi2(d, model, &M);
  if (d.truthless) {
    SignatureData found_on;
    set.sigs = FindSignatures(sd, MakeResolve(d, config, sd), found_on);
    sd = std::move(found_on);
    for (size_t k = 0; k < sd.tan.size(); ++k)
      set.directions[k] = SunFromTan(sd.tan[k][0], sd.tan[k][1]);
  } else {
    set.sigs = FindSignatures(sd);
  }
  set.score.any = !set.sigs.empty();
  set.score.chi2_held_out = chi2;
  set.score.parameters = std::max(0.0, M - dof);
  for (const Signature& g : set.sigs) {
    set.score.chi2_held_out -= g.gain;
    set.score.parameters += g.parameters;
  }
  set.values = DescribedValues(set.sigs, sd);
  return set;
}

// The signature's function sampled for its figure (101 points; direction, 41 x 41).
// The function is evaluated as the forward model's empirical effect evaluates it (its term).
void SampleForFigure(const Signature& g, SignatureFound& f) {
  constexpr int kPoints = 101, kGrid = 41;
  const EmpiricalTerm term = EmpiricalEffect({g}).first;
  if (g.variable == SignatureVariable::kDirection) {
    ResidualMap& m = f.map;
    m.dims = 2, m.nx = m.ny = kGrid;
    m.ax0 = std::atan(g.lo) * 180 / kPi, m.ax1 = std::atan(g.hi) * 180 / kPi;
    m.ay0 = std::atan(g.lo2) * 180 / kPi, m.ay1 = std::atan(g.hi2) * 180 / kPi;
    for (int j = 0; j < kGrid; ++j)
      for (int i = 0; i < kGrid; ++i) {
        const double ax = m.ax0 + (i + 0.5) * (m.ax1 - m.ax0) / kGrid,
                     ay = m.ay0 + (j + 0.5) * (m.ay1 - m.ay0) / kGrid;
        m.value.push_back(
            EmpiricalTermFunction(term, 0, std::tan(ax * kPi / 180), std::tan(ay * kPi / 180)));
      }
    return;
  }
  // (no apostrophes: the labels go into single-quoted gnuplot strings)
  static const char* kLabels[] = {"level: the modelled signal of the channel [V]",
                                  "direction",
                                  "time [s]",
                                  "temperature [deg C]",
                                  "rate: the change of the modelled signal [V/s]",
                                  "the modelled signal of the other channel [V]"};
  f.x_label = kLabels[int(g.variable)];
  for (int q = 0; q < kPoints; ++q) f.x.push_back(g.lo + (g.hi - g.lo) * q / (kPoints - 1));
  const size_t functions = g.coef.size();
  for (size_t fn = 0; fn < functions; ++fn) {
    std::string label = g.common ? "all channels" : std::string("channel ") + f.channels[fn];
    std::vector<double> y;
    for (double x : f.x) y.push_back(EmpiricalTermFunction(term, int(fn), x));
    f.curves.push_back({label, y});
  }
}

// The joint fit of the final model and its description: the library's parameters and the
// signatures' coefficients (and their common gain) in one least-squares problem, the signatures'
// shapes (variable, form, scope, knots) as found. A library effect fitted before the description
// was pulled by what the description then models (a lamp's drift along a raster absorbed by the
// vignetting across its lines); fitted together, each takes its own part. At most
// DiagnosisPolicy::joint_max_coefficients coefficients (forward-difference Jacobians); truth mode;
// signatures without the rate variable. The library's values into t (its fit quality that of the
// library alone at them, the signatures apart) and its model values into `model`; false when not
// done.
bool FitJointly(const Context& ctx, State& t, const std::vector<Signature>& sigs,
                std::vector<Channels>& model) {
  // The signatures' common gain is the light's (WithSignatures): G's start, not a term.
  EmpiricalParams described = EmpiricalEffect(sigs);
  const double scale = described.scale;
  described.scale = 0;
  if (t.d.truthless || t.active.empty() || sigs.empty() || EmpiricalUsesRate(described))
    return false;
  std::vector<std::string> keys;  // the pseudo-row's keys (it lives only in this fit)
  std::vector<double> start;
  auto add = [&](const char* name, const std::vector<double>& values) {
    for (size_t j = 0; j < values.size(); ++j) {
      keys.push_back(std::string("effects.empirical.") + name + "[" + std::to_string(j) + "]");
      start.push_back(values[j]);
    }
  };
  add("values", described.first.values);
  if (!described.second.variable.empty()) add("values_2", described.second.values);
  if (int(keys.size()) > kPolicy.joint_max_coefficients) return false;
  Candidate row{.name = "signatures",
                .physics = "the description of what the library leaves",
                .switch_key = "effects.empirical.enabled"};
  for (size_t j = 0; j < keys.size(); ++j) {
    const bool mult =
        (j < described.first.values.size() ? described.first.form : described.second.form) ==
        "multiplicative";
    row.params.push_back({.key = keys[j].c_str(),
                          .scale = mult ? 1e-3 : t.d.sigma,
                          .lo = -1e3,
                          .hi = 1e3,
                          .start_when_off = start[j],
                          .plausible = {Plausible::kAbsolute, -1e3, 1e3}});
  }
  ctx.Say("fitting the library and the signatures together");
  std::vector<const Candidate*> active = t.active;
  active.push_back(&row);
  std::vector<double> v = t.cur.v;
  v[0] *= 1 + scale;
  v.insert(v.end(), start.begin(), start.end());
  SensorConfig base = t.p.base;
  base.electronics.empirical = described;
  Problem q = MakeProblem(t.d, base, v[0], active, v, ctx.Nominal());
  const Fitted f = FitAndAssess(q);
  if (!(f.chi2 < t.cur.chi2)) return false;
  const size_t n = t.cur.v.size();
  // An effect's parameter the description can stand in for (a common additive function's constant
  // part and the dark offsets) has no value of its own in the joint fit: it wanders along the
  // shared direction (on a saturated ground path with a glint, sigma x 3e5, the offsets to -0.36 V
  // and U_sat from 1.35 to 0.99 V). Such a fit is not kept. G is not checked: a multiplicative
  // description shares it by design (on the PSD turntable twin its sigma grew x 2.6e4 beside the
  // lamp's drift while the effects' fell).
  for (size_t j = 1; j < n; ++j)
    if (!(f.sigma[j] <= kPolicy.joint_sigma_ratio * t.cur.sigma[j])) return false;
  t.cur.v.assign(f.v.begin(), f.v.begin() + long(n));
  t.cur.sigma.assign(f.sigma.begin(), f.sigma.begin() + long(n));
  t.cur.profiled_column_norms.clear();  // they were the last fit's, at its values
  if (f.cov.rows() >= long(n)) t.cur.cov = f.cov.topLeftCorner(long(n), long(n));
  t.cur.summary = f.summary;
  model = ModelValues(t.p, t.cur.v);
  t.cur.chi2 = ModelChi2(t.d, model);
  t.cur.quality = Assess(t.p, t.cur.chi2);
  return true;
}

// The final model refitted jointly with its description (FitJointly), its signatures then sought
// again on what it leaves (their held-out figures are the search's, by cross-validation), kept
// while the described score (held-out chi^2 plus ln M per parameter) falls, at most
// DiagnosisPolicy::joint_rounds times. Returns whether s and set changed (model: the model values
// of s, the signatures apart).
bool RefitWithDescription(const Context& ctx, State& s, SignatureSet& set,
                          std::vector<Channels>& model) {
  const double M = double(s.d.M);
  bool changed = false;
  for (int round = 0; round < kPolicy.joint_rounds && set.score.any; ++round) {
    State t = s;
    std::vector<Channels> m;
    if (!FitJointly(ctx, t, set.sigs, m)) break;
    SignatureSet again = Find(ctx, t, m, t.Directions(), t.p.Build(t.cur.v), t.cur.quality.dof);
    if (!again.score.any || !(DescribedTotal(again.score, M) < DescribedTotal(set.score, M))) break;
    s = std::move(t);
    set = std::move(again);
    model = m;
    changed = true;
  }
  return changed;
}

// The state's model with only the named effects `keep` (refitted from their values); none when
// one of the others is a wiring row (its alternative lives in the base model).
std::optional<State> Restricted(const Context& ctx, const State& s, const std::vector<bool>& keep) {
  std::vector<const Candidate*> kept;
  std::vector<double> v = {s.cur.v[0]};
  size_t o = 1;
  for (size_t i = 0; i < s.active.size(); ++i) {
    const Candidate* e = s.active[i];
    const size_t np = e->params.size();
    if (i < keep.size() && keep[i]) {
      kept.push_back(e);
      v.insert(v.end(), s.cur.v.begin() + long(o), s.cur.v.begin() + long(o + np));
    } else if (e->alternatives) {
      return std::nullopt;
    }
    o += np;
  }
  State u = s;
  u.active = kept;
  u.p = MakeProblem(u.d, s.p.base, v[0], kept, v, ctx.Nominal());
  u.Refit();  // from s's directions (u.cur is s.cur)
  return u;
}

// The decisive effects' model (the named effects `found` alone, refitted) plus its own signatures,
// refitted with them (RefitWithDescription): the classification's like-with-like comparison for
// the effects named after the decisive ones (report/classify.h, rule 2). Not computed (`any`
// false) when one of the others is a wiring row.
DescribedScore DecisiveDescribed(const Context& ctx, const State& s,
                                 const std::vector<bool>& found) {
  ctx.Say("the decisive effects alone, described");
  std::optional<State> u = Restricted(ctx, s, found);
  if (!u) return {};
  std::vector<Channels> m = ModelValues(u->p, u->cur.v);
  SignatureSet set = Find(ctx, *u, m, u->Directions(), u->p.Build(u->cur.v), u->cur.quality.dof);
  RefitWithDescription(ctx, *u, set, m);
  return set.score;
}

// Materiality against what the description leaves (docs/diagnosis_signatures.md, "Materiality
// beside the description"). The selection sets a candidate aside when it removes under
// material_fraction of the current mismatch, and names whatever removes most; where a cause
// outside the library dominates, the effects that bend to absorb part of it are named (partial:
// they remove little of the mismatch) and a real library effect beside it is set aside (crosstalk
// beside a glint). So, from the decisive effects' model (`found`, refitted alone: Restricted),
// effects are added again one at a time as the selection
// adds them, but scored with the description of what each model leaves: its own signatures found
// on its residuals, the described score (DescribedTotal: held-out chi^2 plus ln M per parameter,
// the signatures' included) compared like with like. The candidates: the named effects not found
// and those the selection set aside as immaterial (and plausible), the kPolicy.beside_candidates
// best by the gain a Gauss-Newton step from the model predicts; the one whose described score
// falls most is added, by more than the significance and the signature search's own spread
// (25 + 2 sqrt(M)). One that only bent to the dominant cause gains nothing once a description
// holds that cause. An effect so added is marked (AddedEffect::described_gain); if any is, the
// final model becomes the decisive effects and those added, and the named effects left out are
// set aside as not needed beside the description. Returns whether the final model changed;
// `described` then holds the final model's signatures (found on it).
bool EarnBesideTheDescription(const Context& ctx, State& s, const std::vector<bool>& found,
                              double baseline_excess, SignatureSet& described) {
  std::optional<State> u = Restricted(ctx, s, found);
  if (!u) return false;
  const double M = double(s.d.M);
  auto describe = [&](const State& t) {
    const std::vector<Channels> m = ModelValues(t.p, t.cur.v);
    return Find(ctx, t, m, t.Directions(), t.p.Build(t.cur.v), t.cur.quality.dof);
  };
  auto is_found = [&](size_t i) { return i < found.size() && found[i]; };
  ctx.Say("beside the description: the decisive effects", s.d.y.size());
  SignatureSet decisive = describe(*u);
  if (!decisive.score.any) return false;
  std::vector<AddedEffect> earned;
  for (;;) {
    // The candidates, each from u's values and its own fitted ones.
    struct Tried {
      const Candidate* e;
      Problem q;  // u's model with it, from its parameters' values where it was fitted
      double predicted = 0;
    };
    std::vector<Tried> tried;
    auto consider = [&](const Candidate* e, std::vector<double> own) {
      if (!e || !Eligible(ctx, *u, *e)) return;
      if (own.size() != e->params.size()) own.clear();
      std::vector<double> v = u->cur.v;
      v.insert(v.end(), own.begin(), own.end());
      std::vector<const Candidate*> act = u->active;
      act.push_back(e);
      Problem q = MakeProblem(u->d, u->base, v[0], act, v, ctx.Nominal());
      q.nuisance = u->cur.nuisance;
      const double gain =
          u->cur.chi2 - PredictedChi2(q, nullptr) - double(e->params.size()) * std::log(M);
      if (gain > ctx.opt->significance_bic) tried.push_back({e, std::move(q), gain});
    };
    size_t o = 1;
    for (size_t i = 0; i < s.active.size(); ++i) {
      const size_t np = s.active[i]->params.size();
      if (!is_found(i) && !s.active[i]->alternatives)
        consider(s.active[i], {s.cur.v.begin() + long(o), s.cur.v.begin() + long(o + np)});
      o += np;
    }
    for (const RejectedCandidate& r : s.rejected)
      if (r.immaterial) {
        std::vector<double> own;
        for (const FittedParameter& fp : r.params) own.push_back(fp.value);
        consider(FindCandidate(r.name), own);
      }
    std::stable_sort(tried.begin(), tried.end(),
                     [](const Tried& a, const Tried& b) { return a.predicted > b.predicted; });
    if (tried.size() > size_t(kPolicy.beside_candidates)) tried.resize(kPolicy.beside_candidates);
    std::optional<State> best;
    SignatureSet best_set;
    // Above the significance and the spread of the signature search's own choice among near-equal
    // descriptions (kPolicy.min_gain_*: the best of its few hundred trials on noise alone stays
    // under it), which the two described scores each carry.
    double best_gain =
        std::max(ctx.opt->significance_bic,
                 kPolicy.min_gain_base + kPolicy.min_gain_per_root_entry * std::sqrt(M));
    const Candidate* best_e = nullptr;
    for (Tried& c : tried) {
      ctx.Say("beside the description: " + std::string(c.e->name), s.d.y.size());
      Fitted f = FitAndAssess(c.q);
      if (!f.summary.Converged() || !Implausible(ctx, c.q, f, u->cur.v.size(), *c.e).empty())
        continue;
      State t = *u;
      t.active.push_back(c.e);
      t.Adopt(std::move(c.q), std::move(f));
      SignatureSet set = describe(t);
      const double gain = DescribedTotal(decisive.score, M) - DescribedTotal(set.score, M);
      if (set.score.any && gain > best_gain)
        best_gain = gain, best = std::move(t), best_set = std::move(set), best_e = c.e;
    }
    if (!best) break;
    AddedEffect e = MakeAdded(*best_e, best->p, best->cur, u->cur.v.size(), *u,
                              u->cur.quality.bic - best->cur.quality.bic, baseline_excess);
    e.described_gain = best_gain;
    NoteFit(*best, "the fit that named " + e.name + " beside the description", best->cur.summary);
    earned.push_back(std::move(e));
    u = std::move(best);
    decisive = std::move(best_set);
  }
  if (earned.empty()) return false;
  // The final model is the decisive effects' and those earned; the named effects that did not earn
  // their place are set aside with their described score.
  std::vector<AddedEffect> effects;
  for (size_t i = 0; i < s.active.size(); ++i)
    if (is_found(i)) effects.push_back(s.effects[i]);
  for (AddedEffect& e : earned) {
    std::erase_if(u->rejected, [&](const RejectedCandidate& r) { return r.name == e.name; });
    for (const std::string& x : FindCandidate(e.name)->excludes) u->excluded.push_back(x);
    effects.push_back(std::move(e));
  }
  for (size_t i = 0; i < s.active.size(); ++i) {
    const AddedEffect& a = s.effects[i];
    if (is_found(i) || std::any_of(effects.begin(), effects.end(),
                                   [&](const AddedEffect& e) { return e.name == a.name; }))
      continue;
    u->rejected.push_back({a.name,
                           "is not needed beside the description of what is left (it removes " +
                               Fmt(100 * a.mismatch_removed, 2) + " % of the mismatch)",
                           a.delta_bic, a.mismatch_removed, false, false, a.params});
  }
  u->effects = std::move(effects);
  s = std::move(*u);
  described = std::move(decisive);
  return true;
}

// The signatures reported (the set the classification chose), `map` the residuals the model with
// them leaves; `empirical` their model with them as its empirical effect.
std::vector<SignatureFound> Signatures(const Data& d, const SignatureSet& set,
                                       SensorConfig& empirical, ResidualMap& map) {
  if (!set.sigs.empty()) Locate(d, set.directions, set.values, set.config.irradiance.G_V, map);
  empirical = WithSignatures(set.config, set.sigs);
  std::vector<SignatureFound> out;
  for (const Signature& g : set.sigs) {
    SignatureFound f;
    f.variable = VariableName(g.variable);
    f.form = FormName(g.form);
    for (int i : g.channels) f.channels += char('A' + i);
    f.common = g.common;
    if (g.source >= 0) f.source = std::string(1, char('A' + g.source));
    f.held_out_removed = g.held_out_removed;
    f.chi2_dof_held_out_before = g.chi2_dof_held_out_before;
    f.chi2_dof_held_out_after = g.chi2_dof_held_out_after;
    f.held_out_removed_interleaved = g.held_out_removed_interleaved;
    f.chi2_dof_held_out_after_interleaved = g.chi2_dof_held_out_after_interleaved;
    f.validation = BlocksName(g.blocks);
    f.blocks = g.block_count;
    f.parameters = g.parameters;
    f.size_V = g.size_V;
    for (int i = 0; i < 4; ++i) f.channel_size_V[i] = g.channel_size_V[i];
    f.text = g.text;
    SampleForFigure(g, f);
    out.push_back(f);
  }
  return out;
}

}  // namespace
}  // namespace diagnosis

const std::vector<std::string>& EffectLibrary() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const diagnosis::Candidate& e : diagnosis::Candidates()) n.push_back(e.name);
    return n;
  }();
  return names;
}

Diagnosis Diagnose(const Scenario& nominal, const Recording& rec, const DiagnosisOptions& opt) {
  using namespace diagnosis;
  Diagnosis out;
  out.recording = rec.path;
  out.selection = opt.selection;
  out.model = nominal.source;
  out.truthless = opt.truthless;
  Context ctx;
  ctx.cost.Mark("preparing the data");
  State s;
  Prepare(nominal, rec, opt, ctx, s, out);
  ctx.Say("baseline fit and noise");
  BaselineAndNoise(ctx, s, out);
  BaselineView base;
  LocateAndName(ctx, s, out, base);
  ctx.Say("final model, maps, verdict");
  std::vector<Channels> model = Finish(ctx, s, out);
  // Not explained: what the final model leaves described, and what the nominal one does (the
  // like-with-like comparison of the classification).
  const bool fits = FitsToNoise(out);
  SignatureSet final_set, nominal_set;
  if (!fits) {
    final_set = Find(ctx, s, model, s.Directions(), s.p.Build(s.cur.v), out.final.dof);
    if (RefitWithDescription(ctx, s, final_set, model)) model = Finish(ctx, s, out);
    if (!s.active.empty() && base.model.size() == s.d.y.size())
      nominal_set = Find(ctx, s, base.model, base.directions, base.config, base.dof);
  }
  ClassifyInputs in;
  in.fits = fits;
  auto named = [&] {  // the classification's inputs per named effect
    in.mismatch_removed.clear();
    in.earned.clear();
    for (const AddedEffect& e : out.effects) {
      in.mismatch_removed.push_back(e.mismatch_removed);
      in.earned.push_back(e.described_gain > 0);
    }
  };
  named();
  in.entries = double(s.d.M);
  in.final_described = final_set.score;
  in.nominal_described = nominal_set.score;
  Classification c = Classify(in);
  if (c.tier == Tier::kFound && final_set.score.any && !s.d.truthless) {
    // Materiality beside the description: what earns its place there beside the decisive
    // effects is found too. Not from the nominal model when none is decisive (an inverted output
    // without its wiring row, which no description models, had saturation and crosstalk earn
    // places), nor without attitude (a glint beside saturation and crosstalk had gain_mismatch
    // earn one): docs/diagnosis_signatures.md.
    const double baseline_excess = std::max(0.0, (out.baseline.chi2_dof - 1) * out.baseline.dof);
    if (EarnBesideTheDescription(ctx, s, c.found, baseline_excess, final_set)) {
      model = Finish(ctx, s, out);
      if (RefitWithDescription(ctx, s, final_set, model)) model = Finish(ctx, s, out);
      in.final_described = final_set.score;
      named();
    }
    c = Classify(in);
    if (std::find(c.found.begin(), c.found.end(), false) != c.found.end()) {
      in.decisive_described = DecisiveDescribed(ctx, s, c.found);
      c = Classify(in);
    }
  }
  SensorConfig empirical;
  out.signatures =
      Signatures(s.d, c.nominal_signatures ? nominal_set : final_set, empirical, out.map_signature);
  Judge(s.d, model, opt, ctx.Nominal(), c, out);
  // With signatures, fitted.toml is the model they were found on with them as its empirical
  // effect, the noise and ADC as the fitted scenario has them.
  const bool signatures = empirical.electronics.empirical.enabled;
  if (signatures) {
    SensorConfig f = empirical;
    f.electronics.noise = out.fitted.sensor.electronics.noise;
    f.electronics.adc = out.fitted.sensor.electronics.adc;
    out.fitted.sensor = f;
  }
  // Angle accuracy: the poly algorithm calibrated on each model's noise-free signals at the
  // recording's own sun vectors, applied to the recording.
  if (opt.truthless) {
    out.accuracy.note = "no truth in truthless mode";
  } else {
    ctx.Say("angle accuracy");
    SensorConfig nb = s.base;
    nb.irradiance.G_V = out.G_baseline.value;
    out.accuracy =
        ComputeAccuracy(s.d, rec.path, nb, s.p.Build(s.cur.v), signatures ? &empirical : nullptr);
  }
  ctx.cost.Mark("");
  out.cost = ctx.cost.stages;
  out.peak_memory_MB = PeakResidentMemory_MB();
  return out;
}

}  // namespace quadsun
