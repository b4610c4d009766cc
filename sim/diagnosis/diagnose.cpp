// Diagnose: the steps of sim/diagnosis/diagnosis.h in order (data, baseline and noise, greedy
// selection by BIC, final model, accuracy, verdict).
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "models/effects.h"
#include "models/golden_section.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/internal.h"
#include "sim/diagnosis/library.h"
#include "sim/diagnosis/locate.h"
#include "sim/diagnosis/noise.h"
#include "sim/diagnosis/problem.h"
#include "sim/diagnosis/solvers.h"
#include "sim/io/errors.h"
#include "sim/io/format.h"

namespace quadsun {
namespace diagnosis {
namespace {

std::string Fmt(double v, int prec = 3) { return FormatSignificant(v, prec); }

// What the steps share: the nominal model, the data and the model state as it grows.
struct Run {
  const Scenario* nominal = nullptr;
  const DiagnosisOptions* opt = nullptr;
  const Recording* rec = nullptr;
  double lit_V = 0;   // truthless: a channel above this is lit
  SensorConfig base;  // nominal without noise and ADC, G at 1 AU
  double G0 = 0, lsb = 0;
  Data d;
  Problem p;
  FitOutcome cur;
  std::vector<const Candidate*> active;
  std::vector<std::string> excluded;
};

void Say(const Run& run, const std::string& stage) {
  if (run.opt->progress) run.opt->progress(stage);
}

std::string SkippedNote(const Recording& rec) {
  return rec.skipped.empty() ? std::string()
                             : " (" + std::to_string(rec.skipped.size()) +
                                   " rows skipped; first: " + rec.skipped.front() + ")";
}

// Refuses recordings that cannot be diagnosed: no signals, dark, saturated throughout.
double CheckRecording(const Recording& rec, double G0, double lsb) {
  double ymax = -1e300;
  size_t lit_samples = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    ymax = std::max(ymax, m);
    lit_samples += m > 0.05 * G0;
  }
  if (lit_samples == 0)
    throw InputError(rec.path + ": recording is dark: no channel exceeds 5 % of G (" +
                     Fmt(0.05 * G0) + " V) in any row");
  size_t at_top = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    at_top += m > 0.05 * G0 && m >= ymax - 0.002 * std::abs(ymax) - 2 * lsb;
  }
  if (at_top > 0.95 * lit_samples && lit_samples > 10)
    throw InputError(rec.path + ": recording is saturated throughout: " + std::to_string(at_top) +
                     " of " + std::to_string(lit_samples) +
                     " lit rows have a channel at the plateau " + Fmt(ymax, 4) + " V");
  return ymax;
}

// The provisional (or, truthless, the) noise sigma before quantisation.
double ProvisionalSigma(const Scenario& nominal, const DiagnosisOptions& opt) {
  const SensorConfig& nom = nominal.sensor;
  if (opt.noise_sigma_V > 0) return opt.noise_sigma_V;
  if (!opt.truthless) return 2e-3;
  if (!nom.electronics.noise.enabled || !(nom.electronics.noise.sigma_V > 0))
    throw InputError(
        "truthless mode needs the noise level: give --noise or switch on "
        "effects.noise in " +
        nominal.source);
  return nom.electronics.noise.sigma_V;
}

// Truthless: the passes (runs of samples without a gap over 3 median steps) and, in each, the
// coarse samples placed on its direction path: those within the fine samples' time span extended
// by a tenth each way, in a pass with at least 5 fine samples (a cubic path and one more). Other
// coarse samples are left out (their entries unused).
void BuildPasses(Data& d) {
  const size_t N = d.y.size();
  if (std::find(d.coarse.begin(), d.coarse.end(), 1) == d.coarse.end()) {
    d.coarse.clear();
    return;
  }
  std::vector<double> steps;
  for (size_t k = 1; k < N; ++k) steps.push_back(d.t[k] - d.t[k - 1]);
  const double gap = 3 * Median(steps);
  for (size_t k0 = 0; k0 < N;) {
    size_t k1 = k0 + 1;
    while (k1 < N && d.t[k1] - d.t[k1 - 1] <= gap && d.t[k1] >= d.t[k1 - 1]) ++k1;
    Data::Pass pass;
    double f0 = 1e300, f1 = -1e300;
    for (size_t k = k0; k < k1; ++k)
      if (!d.coarse[k])
        pass.fine.push_back(k), f0 = std::min(f0, d.t[k]), f1 = std::max(f1, d.t[k]);
    const double margin = 0.1 * (f1 - f0);
    for (size_t k = k0; k < k1; ++k) {
      if (!d.coarse[k]) continue;
      if (pass.fine.size() >= 5 && d.t[k] >= f0 - margin && d.t[k] <= f1 + margin)
        pass.coarse.push_back(k);
      else {
        for (int i = 0; i < 4; ++i) d.use[4 * k + i] = 0;
        d.untested.push_back(d.y[k]);
      }
    }
    pass.t_mid = 0.5 * (f0 + f1);
    pass.t_half = std::max(0.5 * (f1 - f0), 1e-9);
    if (!pass.coarse.empty()) d.passes.push_back(std::move(pass));
    k0 = k1;
  }
}

// Truthless: the path model of the directions (Data::PathModel), chosen by how well it
// extrapolates, which is its use (the coarse samples lie at the ends of the passes): in every pass
// the outer fifth of the fine samples at each end is held out, the path fitted to the rest, and the
// squared direction error at the held-out samples summed. Candidates: polynomials of order 1-3, and
// the spin path at the rate omega that predicts best (a scan of ln omega from a tenth of a turn to
// five turns per pass, refined by golden section).
double PathHoldOutError(const Data& d, const std::vector<Eigen::Vector3d>& q,
                        const Data::PathModel& m) {
  double err = 0;
  size_t n = 0;
  for (const Data::Pass& pass : d.passes) {
    const size_t nf = pass.fine.size(), cut = nf / 5;
    Data::Pass inner = pass;
    inner.fine.assign(pass.fine.begin() + cut, pass.fine.end() - cut);
    std::vector<Eigen::Vector4d> coef;
    if (cut == 0 || !PassPath(d, inner, q, m, coef)) continue;
    for (size_t j = 0; j < nf; ++j) {
      if (j >= cut && j < nf - cut) continue;
      const size_t k = pass.fine[j];
      const Eigen::Vector3d e = PathAt(inner, m, coef, d.t[k]) - q[k];
      err += e[0] * e[0] + e[1] * e[1];
      ++n;
    }
  }
  return n ? err / n : 1e300;
}

Data::PathModel ChoosePath(const Data& d, const std::vector<Eigen::Vector3d>& q) {
  Data::PathModel best;
  double best_err = 1e300;
  for (int order = 1; order <= 3; ++order) {
    Data::PathModel m;
    m.order = order;
    const double e = PathHoldOutError(d, q, m);
    if (e < best_err) best_err = e, best = m;
  }
  double span = 0;
  for (const Data::Pass& p : d.passes) span = std::max(span, 2 * p.t_half);
  if (!(span > 0)) return best;
  auto err_at = [&](double ln_w) {
    Data::PathModel m;
    m.omega = std::exp(ln_w);
    return PathHoldOutError(d, q, m);
  };
  const double lo = std::log(0.2 * kPi / span), hi = std::log(10 * kPi / span);
  double best_ln = lo, best_scan = 1e300;
  for (int i = 0; i <= 60; ++i) {
    const double x = lo + (hi - lo) * i / 60, e = err_at(x);
    if (e < best_scan) best_scan = e, best_ln = x;
  }
  const double step = (hi - lo) / 60;
  const double ln_w = GoldenMin(err_at, best_ln - step, best_ln + step);
  if (err_at(ln_w) < best_err) best.omega = std::exp(ln_w);
  return best;
}

// Locate weighs every entry with d.sigma: a coarse sample's residual is scaled to that unit
// (y - m) sigma / sigma_entry, as a model value.
std::vector<Channels> ForLocate(const Data& d, std::vector<Channels> m) {
  if (d.coarse_sigma.empty()) return m;
  for (size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < 4; ++i)
      m[k][i] = d.y[k][i] - (d.y[k][i] - m[k][i]) * d.sigma / d.coarse_sigma[4 * k + i];
  return m;
}

// The coarse samples' per-entry sigma (Data::coarse_sigma) from the path's held-out direction
// variance per component and each sample's signal slopes in direction at the baseline.
void CoarseSigma(Run& run, double var_dir) {
  Data& d = run.d;
  const SensorConfig c = run.p.Build(run.cur.v);
  d.coarse_sigma.assign(4 * d.y.size(), d.sigma);
  constexpr double h = 1e-6;
  for (const Data::Pass& pass : d.passes)
    for (size_t k : pass.coarse) {
      const Eigen::Vector3d& q = run.cur.nuisance[k];
      const Conditions& at = d.at[k];
      const Channels V0 = NoiselessSignals(c, SunFromTan(q[0], q[1]), q[2], at),
                     Vu = NoiselessSignals(c, SunFromTan(q[0] + h, q[1]), q[2], at),
                     Vv = NoiselessSignals(c, SunFromTan(q[0], q[1] + h), q[2], at);
      for (int i = 0; i < 4; ++i) {
        const double gu = (Vu[i] - V0[i]) / h, gv = (Vv[i] - V0[i]) / h;
        d.coarse_sigma[4 * k + i] = std::sqrt(d.sigma * d.sigma + var_dir * (gu * gu + gv * gv));
      }
    }
}

// Truthless with passes: the path model and the coarse samples' weights from the current fit's
// directions, then the current model refitted with them (every candidate of a round then shares
// them, so their BIC stay comparable).
void UpdatePath(Run& run) {
  run.d.path = ChoosePath(run.d, run.cur.nuisance);
  CoarseSigma(run, PathHoldOutError(run.d, run.cur.nuisance, run.d.path) / 2);
  run.p.nuisance = run.cur.nuisance;
  run.cur = Fit(run.p);
}

// The samples the fit uses (truthless: those whose direction the lit channels determine, and those
// placed on the direction path in time). inverted_ref > 0: the output is inverted on that reference
// (found by the wiring step), so a channel's light is inverted_ref minus its recorded value.
void SelectSamples(const Recording& rec, const DiagnosisOptions& opt, double lit_V, Data& d,
                   double inverted_ref = 0) {
  const auto T = rec.aux.find("temp_C");
  d.has_temperature = T != rec.aux.end();
  if (!rec.t_s.empty())
    d.t_span = *std::max_element(rec.t_s.begin(), rec.t_s.end()) -
               *std::min_element(rec.t_s.begin(), rec.t_s.end());
  for (size_t k = 0; k < rec.sun.size(); ++k) {
    const Channels& y = rec.signals[k];
    if (opt.truthless) {
      int lit = 0;
      for (double v : y) lit += (inverted_ref > 0 ? inverted_ref - v : v) > lit_V;
      const bool fine = lit >= (opt.fit_intensity ? 4 : 3);
      // A sample whose own channels do not determine its direction is placed on the direction path
      // in time (needs time stamps, and light).
      if (!fine && (rec.t_s.empty() || lit == 0)) {
        if (lit > 0) d.untested.push_back(y);
        continue;
      }
      d.coarse.push_back(!fine);
    }
    d.y.push_back(y);
    d.sun.push_back(opt.truthless ? SunFromTan(0, 0) : rec.sun[k]);
    if (!rec.t_s.empty()) d.t.push_back(rec.t_s[k]);
    d.at.push_back({rec.t_s.empty() ? 0.0 : rec.t_s[k],
                    d.has_temperature ? T->second[k] : kDefaultTemperature_C});
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  if (opt.truthless) BuildPasses(d);
  d.M = std::count(d.use.begin(), d.use.end(), 1);
}

// Data, base model and the provisional sigma; fills the sample counts of `out`.
void Prepare(const Scenario& nominal, const Recording& rec, const DiagnosisOptions& opt, Run& run,
             Diagnosis& out) {
  const SensorConfig& nom = nominal.sensor;
  for (const std::string& name : opt.library)
    if (!FindCandidate(name)) throw InputError("--effects: unknown effect '" + name + "'");
  if (rec.signals.size() != rec.sun.size())
    throw InputError(rec.path + ": the recording has no signals");
  if (rec.sun.empty()) throw InputError(rec.path + ": no usable rows" + SkippedNote(rec));
  if (!rec.has_sun && !opt.truthless)
    throw InputError(rec.path +
                     ": no sun vectors (columns sun_x, sun_y, sun_z): the diagnosis needs them, "
                     "or --truthless to fit each sample's direction from its signals");
  Data& d = run.d;
  d.truthless = opt.truthless;
  d.intensity = opt.fit_intensity;
  d.threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  d.adc = nom.electronics.adc.enabled;
  d.fs = nom.electronics.adc.full_scale_V;
  const double au = nom.irradiance.sun_distance_au;
  run.G0 = nom.irradiance.EffectiveG_V(nom.optics.HoleArea_mm2()) * au * au;  // G at 1 AU
  run.lsb = d.adc ? nom.electronics.adc.Lsb_V() : 0.0;
  out.samples_total = rec.sun.size() + rec.skipped.size();
  out.samples_skipped = rec.skipped.size();
  for (size_t i = 0; i < rec.skipped.size() && i < 20; ++i) out.skipped.push_back(rec.skipped[i]);
  d.y_max = CheckRecording(rec, run.G0, run.lsb);
  const double sigma0 = ProvisionalSigma(nominal, opt);
  run.lit_V = std::max(10 * sigma0, 0.01 * run.G0);
  SelectSamples(rec, opt, run.lit_V, d);
  out.samples_used = d.M / 4;  // every entry of a used sample is used
  out.untested = d.untested.size();
  const size_t min_samples = opt.truthless ? 20 : 10;
  if (d.FreeSamples() < min_samples)
    throw InputError(rec.path + ": " + std::to_string(d.FreeSamples()) + " usable samples" +
                     (opt.truthless ? " with enough lit channels" : "") +
                     "; the diagnosis needs at least " + std::to_string(min_samples) +
                     " (more than the parameters of any model)" + SkippedNote(rec));
  run.base = nom;
  run.base.electronics.noise.enabled = false;
  run.base.electronics.adc.enabled = false;
  run.base.irradiance.derive_G = false;
  run.base.irradiance.G_V = run.G0;
  d.sigma = std::sqrt(sigma0 * sigma0 + run.lsb * run.lsb / 12);
}

// The baseline fit (G alone) and the noise estimate, then the baseline refitted with it.
void BaselineAndNoise(const Recording& rec, Run& run, Diagnosis& out) {
  const DiagnosisOptions& opt = *run.opt;
  const SensorConfig& nom = run.nominal->sensor;
  run.p = MakeProblem(run.d, run.base, run.G0, {}, {}, nom);
  if (opt.truthless) {
    run.p.nuisance.resize(run.d.y.size());
    for (size_t k = 0; k < run.d.y.size(); ++k) run.p.nuisance[k] = StartDirection(run.d.y[k], nom);
  }
  run.cur = Fit(run.p);
  if (!run.d.passes.empty()) {  // the path order from the data, then the baseline again
    UpdatePath(run);
  }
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
  const double dark = 0.05 * run.G0;
  out.noise_source = NoiseMethod::kRepeats;
  const std::vector<Channels> baseline = ModelValues(run.p, run.cur.v);
  double s = RepeatSigma(run.d, baseline, dark, out.noise_method);
  std::string neighbours;
  const double s2 = SecondDifferenceSigma(run.d, baseline, dark, neighbours);
  // Repeats taken at other times hold whatever the model leaves out that changes between the
  // visits (a drift): when they exceed the neighbouring samples' second differences by a fifth, the
  // latter are the noise, and the report says why.
  if (s > 0 && s2 > 0 && s > 1.2 * s2) {
    neighbours += " (the pooled variance of the residuals at repeated sun vectors gave " +
                  Fmt(1e3 * s) + " mV: the recording changes between visits beyond the model)";
    s = 0;
  }
  if (s <= 0) {
    out.noise_source = NoiseMethod::kSecondDifferences;
    s = s2;
    out.noise_method = neighbours;
  }
  if (!(s > 0))
    throw InputError(rec.path +
                     ": cannot estimate the noise (no repeated sun vectors and too "
                     "few neighbouring samples); give it with --noise");
  run.d.sigma = s;
  run.p.nuisance = run.cur.nuisance;
  run.cur = Fit(run.p);
}

// Why candidate e cannot be tried on this recording at all (empty when it can).
std::string NotTriedReason(const Run& run, const Candidate* e) {
  if (e->needs_temperature && !run.d.has_temperature)
    return "a temperature effect: the recording has no temp_C column";
  if (e->needs_orbits > 0) {
    const double P = run.nominal->sensor.irradiance.stray_light.period_s;
    if (run.d.t_span < e->needs_orbits * P)
      return "an orbit law of period effects.stray_light.period_s = " + Fmt(P, 5) +
             " s: the recording spans " +
             (run.d.t.empty() ? std::string("no time (no t column)")
                              : Fmt(run.d.t_span, 4) + " s") +
             (e->needs_orbits == 1 ? std::string(", less than one period")
                                   : ", less than " + std::to_string(e->needs_orbits) +
                                         " periods (the period is fitted only then)");
  }
  if (e->name == std::string("inverted_output") && run.opt->inverted_given)
    return "the recording was inverted on reading (--invert)";
  return "";
}

// Whether candidate e is tried now.
bool Eligible(const Run& run, const Candidate* e) {
  const SensorConfig& nom = run.nominal->sensor;
  if (std::find(run.active.begin(), run.active.end(), e) != run.active.end()) return false;
  if (std::find(run.excluded.begin(), run.excluded.end(), e->name) != run.excluded.end())
    return false;
  if (run.opt->truthless && e->moves_spot_only) return false;
  if (e->wiring) return false;  // WiringStep
  if (!NotTriedReason(run, e).empty()) return false;
  if (e->params.empty() && InNominal(*e, nom)) return false;  // a switch already on: nothing to fit
  if (e->needs) {
    const bool have = InNominal(*FindCandidate(e->needs), nom) ||
                      std::any_of(run.active.begin(), run.active.end(), [&](const Candidate* a) {
                        return std::string(a->name) == e->needs;
                      });
    if (!have) return false;
  }
  return true;
}

double Dof(const FitOutcome& f) { return f.q.dof; }

// The chi^2 excess over the noise, and whether it is detectable (above 3 sqrt(2 dof)).
double Excess(const FitOutcome& f) { return f.chi2 - Dof(f); }
bool ExcessDetectable(const FitOutcome& f) { return Excess(f) > 3 * std::sqrt(2 * Dof(f)); }

// Why a fitted candidate cannot be named as found: a parameter outside its plausible range or on
// its search bound (empty when it can).
std::string Implausible(const Run& run, const Problem& q, const FitOutcome& f, size_t first,
                        const Candidate* e) {
  const SensorConfig& nom = run.nominal->sensor;
  for (size_t j = 0; j < e->params.size(); ++j) {
    const double v = f.v[first + j], lo = q.lo[first + j], hi = q.hi[first + j];
    const auto [plo, phi] = PlausibleRange(*e, j, nom, run.G0);
    const std::string key = e->params[j].key;
    double nominal_value = 0;
    const bool has_nominal = GetSensorNumber(nom, key, &nominal_value);
    const std::string nominal_note =
        has_nominal && InNominal(*e, nom) ? ", nominal " + Fmt(nominal_value, 4) : "";
    const std::string needs = "needs " + key + " = " + Fmt(v, 4);
    if (std::abs(v - lo) <= 1e-6 * std::max(1.0, std::abs(lo)) ||
        std::abs(v - hi) <= 1e-6 * std::max(1.0, std::abs(hi)))
      return needs + ", on its search bound [" + Fmt(lo, 4) + ", " + Fmt(hi, 4) + "]";
    if (v < plo || v > phi)
      return needs + " (plausible " + Fmt(plo, 4) + " to " + Fmt(phi, 4) + nominal_note + ")";
  }
  if (e->check != RowCheck::kNone) {
    const SensorConfig c = q.Build(f.v);
    if (e->check == RowCheck::kPedestalNonNegative) {
      size_t worst = 0;
      double pmin = 1e300;
      for (size_t k = 0; k < run.d.at.size(); ++k) {
        const double p = Pedestal_V(c.irradiance, run.d.at[k].t_s);
        if (p < pmin) pmin = p, worst = k;
      }
      if (pmin < -2 * run.d.sigma)
        return "needs a stray-light pedestal of " + Fmt(pmin, 3) +
               " V at t = " + Fmt(run.d.at[worst].t_s, 6) + " s (light adds, never subtracts)";
    } else if (e->check == RowCheck::kTransmission30) {
      double worst = 0, ax = 0, ay = 0;
      for (size_t k = 0; k < run.d.sun.size(); ++k) {
        Eigen::Vector3d s = run.d.sun[k];
        if (run.d.truthless && k < f.nuisance.size())
          s = SunFromTan(f.nuisance[k][0], f.nuisance[k][1]);
        const double T = c.irradiance.angular_response.Factor(s.x() / s.z(), s.y() / s.z());
        if (std::abs(T - 1) > std::abs(worst - 1) || k == 0)
          worst = T, ax = AlphaX_deg(s), ay = AlphaY_deg(s);
      }
      if (std::abs(worst - 1) > 0.3)
        return "needs a transmission of " + Fmt(worst, 3) + " at (" + Fmt(ax, 3) + ", " +
               Fmt(ay, 3) + ") deg (plausible 0.7 to 1.3 over the recorded field)";
    }
  }
  if (e->dependent_key) {  // the dependent element must be plausible too
    const double v = DependentValue(*e, f.v.data() + first);
    const auto [plo, phi] = PlausibleRange(*e, 0, nom, run.G0);
    if (v < plo || v > phi)
      return std::string("needs ") + e->dependent_key + " = " + Fmt(v, 4) + " (plausible " +
             Fmt(plo, 4) + " to " + Fmt(phi, 4) + ")";
  }
  return "";
}

void NoteRejected(Diagnosis& out, const CandidateScore& sc, const std::string& reason,
                  double removed) {
  for (const RejectedCandidate& r : out.rejected)
    if (r.name == sc.name) return;
  out.rejected.push_back({sc.name, reason, sc.delta_bic, removed, false, sc.params});
}

// Wiring: the polarity and harness faults are discrete alternatives (sim/diagnosis/library.h,
// `wiring` rows). When the baseline misfit is gross (RMS above kGrossMisfit of G) every
// alternative -- the output inverted or not, times the 24 orders of the channels -- is fitted
// with G (and reference_V when inverted) on a subsample, the best refitted on all samples and put
// in the model when it is significant, plausible and removes most of the mismatch, so that a
// wiring fault does not drag the continuous effects to their bounds first.
constexpr double kGrossMisfit = 0.02;
constexpr size_t kWiringSubsample = 400;

using Mapping = std::array<int, 4>;  // m[recorded] = true channel

std::vector<Mapping> Permutations() {
  std::vector<Mapping> all;
  Mapping m{0, 1, 2, 3};
  do all.push_back(m);
  while (std::next_permutation(m.begin(), m.end()));
  return all;  // identity first
}

// Whether m keeps the ring A-B-C-D-A (a rotation or reflection of the square).
bool RingSymmetry(const Mapping& m) {
  const int d = (m[1] - m[0] + 4) % 4;
  if (d != 1 && d != 3) return false;
  for (int i = 0; i < 4; ++i)
    if ((m[(i + 1) % 4] - m[i] + 4) % 4 != d) return false;
  return true;
}

// The mappings a free direction cannot tell from m: sigma(m(i)) for the 8 symmetries sigma of the
// square (a rotated or mirrored sun path lights the elements as sigma relabels them). In truthless
// mode the 24 orders fall into 3 such classes: the identity's (which holds the diagonal swaps A-C,
// B-D and the double swap A-B with C-D), that of C-D (and A-B), and that of B-C (and D-A).
std::vector<Mapping> Equivalents(const Mapping& m) {
  std::vector<Mapping> out;
  for (const Mapping& sigma : Permutations())
    if (RingSymmetry(sigma)) out.push_back({sigma[m[0]], sigma[m[1]], sigma[m[2]], sigma[m[3]]});
  std::sort(out.begin(), out.end());
  return out;
}

// At most n of the samples that fix their own direction, evenly spaced.
Data Subsample(const Data& d, size_t n) {
  Data s = d;
  s.ClearSamples();
  std::vector<size_t> fine;
  for (size_t k = 0; k < d.y.size(); ++k)
    if (d.coarse.empty() || !d.coarse[k]) fine.push_back(k);
  const size_t step = std::max<size_t>(1, fine.size() / n);
  for (size_t j = 0; j < fine.size(); j += step) {
    const size_t k = fine[j];
    s.sun.push_back(d.sun[k]);
    s.y.push_back(d.y[k]);
    if (!d.t.empty()) s.t.push_back(d.t[k]);
    s.at.push_back(d.at[k]);
    for (int i = 0; i < 4; ++i) s.use.push_back(d.use[4 * k + i]);
  }
  s.M = std::count(s.use.begin(), s.use.end(), 1);
  return s;
}

// Truthless: a sample's start direction under a wiring (the recorded channels put back in place,
// and inverted on `ref` when the output inverts).
Eigen::Vector3d WiredStart(const Channels& y, const Mapping& m, bool inverted, double ref,
                           const SensorConfig& nom) {
  Channels t;
  for (int i = 0; i < 4; ++i) t[m[i]] = inverted ? ref - y[i] : y[i];
  return StartDirection(t, nom);
}

// The problem of a wiring alternative on data d (truthless: directions started by WiredStart, the
// reference at the largest recorded value).
Problem WiredProblem(const Data& d, const Run& run, const Mapping& m, bool inverted) {
  const SensorConfig& nom = run.nominal->sensor;
  SensorConfig b = run.base;
  std::vector<const Candidate*> active;
  if (inverted) active.push_back(FindCandidate("inverted_output"));
  if (m != Mapping{0, 1, 2, 3}) {
    b.electronics.channel_swap.mapping = ChannelMappingText(m);
    active.push_back(FindCandidate("channel_swap"));
  }
  Problem q = MakeProblem(d, b, run.G0, active, {}, nom);
  if (d.truthless) {
    q.nuisance.resize(d.y.size());
    for (size_t k = 0; k < d.y.size(); ++k)
      q.nuisance[k] = WiredStart(d.y[k], m, inverted, d.y_max, nom);
  }
  return q;
}

bool WiringStep(const std::vector<std::string>& lib, Run& run, Diagnosis& out,
                double baseline_excess) {
  const DiagnosisOptions& opt = *run.opt;
  const SensorConfig& nom = run.nominal->sensor;
  auto wanted = [&](const char* name) {
    const Candidate* e = FindCandidate(name);
    return std::find(lib.begin(), lib.end(), name) != lib.end() && !InNominal(*e, nom) &&
           NotTriedReason(run, e).empty();
  };
  const bool try_inv = wanted("inverted_output"), try_swap = wanted("channel_swap");
  if (!(try_inv || try_swap) || !(run.cur.q.rms_V > kGrossMisfit * run.G0)) return false;
  Say(run, "wiring: polarity and channel orders");
  const Data sub = Subsample(run.d, kWiringSubsample);
  struct Alt {
    Mapping m;
    bool inverted;
    double chi2;
  };
  std::vector<Alt> alts;
  const Mapping kIdentity{0, 1, 2, 3};
  for (int inv = 0; inv <= (try_inv ? 1 : 0); ++inv)
    for (const Mapping& m : Permutations()) {
      const bool identity = m == kIdentity;
      if ((identity && !inv) || (!identity && !try_swap)) continue;
      if (opt.truthless && !identity) {  // one mapping per class the data can tell apart
        const std::vector<Mapping> eq = Equivalents(m);
        if (eq.front() != m || std::binary_search(eq.begin(), eq.end(), kIdentity)) continue;
      }
      Problem q = WiredProblem(sub, run, m, inv);
      alts.push_back({m, inv == 1, Fit(q).chi2});
    }
  if (alts.empty()) return false;
  const Alt best = *std::min_element(alts.begin(), alts.end(),
                                     [](const Alt& a, const Alt& b) { return a.chi2 < b.chi2; });
  Problem P = WiredProblem(run.d, run, best.m, best.inverted);
  FitOutcome f = Fit(P);
  // From a start this far off (a gross misfit), one fit may stop short (truthless: the directions
  // move with it): refit from where it stopped while that still gains.
  for (int again = 0; again < 3; ++again) {
    Problem R = P;
    R.v0 = f.v;
    R.nuisance = f.nuisance;
    FitOutcome g = Fit(R);
    const bool gained = g.chi2 < f.chi2 - 1e-6 * f.chi2;
    if (g.chi2 < f.chi2) P = std::move(R), f = std::move(g);
    if (!gained) break;
  }
  const bool identity = best.m == kIdentity;
  std::string setting =
      identity ? "" : "effects.channel_swap.mapping = \"" + ChannelMappingText(best.m) + "\"";
  if (!identity && opt.truthless) {
    setting += " or one of its equivalents under a rotation or reflection of the detector (";
    int n = 0;
    for (const Mapping& m : Equivalents(best.m))
      if (m != best.m) setting += (n++ ? ", " : "") + ChannelMappingText(m);
    setting += "): without attitude a rotated or mirrored sun path absorbs the difference";
  }
  const std::string name = best.inverted ? "inverted_output" : "channel_swap";
  const double dbic = run.cur.q.bic - f.q.bic;
  const double removed = Excess(run.cur) > 0 ? (run.cur.chi2 - f.chi2) / Excess(run.cur) : 0;
  std::string why =
      best.inverted ? Implausible(run, P, f, 1, FindCandidate("inverted_output")) : "";
  CandidateScore score{name + (identity ? "" : " (" + ChannelMappingText(best.m) + ")"), dbic, f.q,
                       Params(P, f, 1, FindCandidate(name.c_str()))};
  out.rounds.push_back({score});
  if (why.empty() && !(dbic > opt.significance_bic)) why = "not significant";
  if (why.empty() && removed < 0.5)
    why = "removes only " + Fmt(100 * removed, 2) +
          " % of the mismatch (a wiring fault explains "
          "all of it)";
  if (!why.empty()) {
    NoteRejected(out, score, why,
                 baseline_excess > 0 ? (run.cur.chi2 - f.chi2) / baseline_excess : 0);
    return false;
  }
  size_t o = 1;
  for (const Candidate* e : P.active) {
    AddedEffect a;
    a.name = e->name;
    a.params = Params(P, f, o, e);
    o += e->params.size();
    a.rms_after_V = f.q.rms_V;
    a.chi2_dof_after = f.q.chi2_dof;
    a.delta_bic = dbic;
    a.mismatch_removed = baseline_excess > 0 ? (run.cur.chi2 - f.chi2) / baseline_excess : 0;
    a.explanation = e->physics;
    if (e->name == std::string("channel_swap")) a.setting = setting;
    if (P.active.size() > 1) a.explanation += " (found together with the other wiring fault)";
    out.effects.push_back(a);
    run.active.push_back(e);
  }
  run.base = P.base;
  run.cur = std::move(f);
  run.p = std::move(P);
  if (opt.truthless && best.inverted) {
    // The samples were chosen by their recorded values, which an inverted output turns upside down
    // (a dark channel reads the reference): choose them again by their light, and refit.
    const double ref = run.cur.v[1];
    Data& d = run.d;
    d.ClearSamples();
    SelectSamples(*run.rec, opt, run.lit_V, d, ref);
    out.samples_used = d.M / 4;
    out.untested = d.untested.size();
    run.p.v0 = run.cur.v;
    run.p.nuisance.resize(d.y.size());
    for (size_t k = 0; k < d.y.size(); ++k)
      run.p.nuisance[k] = WiredStart(d.y[k], best.m, true, ref, nom);
    run.cur = Fit(run.p);
  }
  if (!run.d.passes.empty()) UpdatePath(run);
  return true;
}

constexpr double kScreenFraction = 0.1;

// One round of the greedy selection: every eligible candidate fitted with what is in the model;
// the best significant one that is plausible and material is added. Returns false when none is.
bool SelectionRound(const std::vector<std::string>& lib, Run& run, Diagnosis& out,
                    double baseline_excess) {
  const DiagnosisOptions& opt = *run.opt;
  struct Trial {
    const Candidate* e;
    FitOutcome f;
    Problem p;
  };
  std::vector<Trial> trials;
  std::vector<CandidateScore> scores, screened;
  const double lnM = std::log(double(run.d.M));
  size_t tried = 0;
  for (const std::string& name : lib) {
    const Candidate* e = FindCandidate(name);
    ++tried;
    if (!Eligible(run, e)) continue;
    Say(run, "round " + std::to_string(out.rounds.size() + 1) + ": " + name + " (" +
                 std::to_string(tried) + "/" + std::to_string(lib.size()) + ")");
    std::vector<const Candidate*> act = run.active;
    act.push_back(e);
    Problem q = MakeProblem(run.d, run.base, run.cur.v[0], act, run.cur.v, run.nominal->sensor);
    q.nuisance = run.p.nuisance;
    // Early rejection: a candidate whose first Gauss-Newton step from its start predicts under a
    // tenth of the chi^2 gain over the current model that naming needs is not fitted. Not for a
    // start on a kink (saturation starts at the largest recorded value, where the gradient is zero
    // whatever the data).
    if (!e->params.empty() && !e->start_at_largest_recorded) {
      const double k = double(e->params.size());
      const double gain = run.cur.chi2 - PredictedChi2(q), needed = opt.significance_bic + k * lnM;
      if (std::isfinite(gain) && gain < kScreenFraction * needed) {
        CandidateScore sc{name, gain - k * lnM, run.cur.q, {}};
        sc.screened = true;
        screened.push_back(sc);
        continue;
      }
    }
    FitOutcome f = Fit(q);
    scores.push_back({name, run.cur.q.bic - f.q.bic, f.q, Params(q, f, run.cur.v.size(), e)});
    trials.push_back({e, std::move(f), std::move(q)});
  }
  if (trials.empty()) {
    if (!screened.empty()) out.rounds.push_back(screened);
    return false;
  }
  std::vector<size_t> order(trials.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return scores[a].delta_bic > scores[b].delta_bic; });
  std::vector<CandidateScore> sorted;
  for (size_t i : order) sorted.push_back(scores[i]);
  std::stable_sort(screened.begin(), screened.end(),
                   [](const auto& a, const auto& b) { return a.delta_bic > b.delta_bic; });
  sorted.insert(sorted.end(), screened.begin(), screened.end());
  out.rounds.push_back(sorted);
  // The candidates that may be named: significant, plausible, material.
  std::vector<size_t> ok;
  for (size_t i : order) {
    if (!(scores[i].delta_bic > opt.significance_bic)) break;
    const Trial& t = trials[i];
    const double removed = Excess(run.cur) > 0 ? (run.cur.chi2 - t.f.chi2) / Excess(run.cur) : 0;
    std::string why = Implausible(run, t.p, t.f, run.cur.v.size(), t.e);
    if (why.empty() && ExcessDetectable(run.cur) && removed < opt.material_fraction)
      why = "removes only " + Fmt(100 * removed, 2) + " % of the mismatch (delta BIC " +
            Fmt(scores[i].delta_bic, 3) + " on " + std::to_string(run.d.M) + " residuals)";
    if (why.empty())
      ok.push_back(i);
    else
      NoteRejected(out, scores[i], why,
                   baseline_excess > 0 ? (run.cur.chi2 - t.f.chi2) / baseline_excess : 0);
  }
  const double named_bic = ok.empty() ? -1e300 : scores[ok[0]].delta_bic;
  for (RejectedCandidate& r : out.rejected)
    for (const CandidateScore& sc : sorted)
      if (sc.name == r.name && sc.delta_bic == r.delta_bic && r.delta_bic > named_bic)
        r.preferred = true;
  if (ok.empty()) return false;
  Trial& best = trials[ok[0]];
  AddedEffect a;
  a.name = best.e->name;
  a.params = Params(best.p, best.f, run.cur.v.size(), best.e);
  a.rms_after_V = best.f.q.rms_V;
  a.chi2_dof_after = best.f.q.chi2_dof;
  a.delta_bic = scores[ok[0]].delta_bic;
  a.mismatch_removed = baseline_excess > 0 ? (run.cur.chi2 - best.f.chi2) / baseline_excess : 0;
  a.explanation = best.e->physics;
  for (size_t k = 1; k < ok.size(); ++k)
    if (a.delta_bic - scores[ok[k]].delta_bic < opt.ambiguity_bic)
      a.ambiguous_with.push_back(scores[ok[k]].name);
  if (!a.ambiguous_with.empty()) {
    std::vector<std::string> group{a.name};
    group.insert(group.end(), a.ambiguous_with.begin(), a.ambiguous_with.end());
    out.ambiguous.push_back(group);
  }
  std::erase_if(out.rejected, [&](const RejectedCandidate& r) { return r.name == a.name; });
  for (const std::string& x : best.e->excludes) run.excluded.push_back(x);
  run.active.push_back(best.e);
  run.cur = std::move(best.f);
  run.p = std::move(best.p);
  out.effects.push_back(a);
  if (!run.d.passes.empty()) UpdatePath(run);  // the directions improved with the model
  return true;
}

std::vector<Eigen::Vector3d> Directions(const Run& run) {
  if (!run.d.truthless) return run.d.sun;
  std::vector<Eigen::Vector3d> s(run.p.nuisance.size());
  for (size_t k = 0; k < s.size(); ++k)
    s[k] = SunFromTan(run.p.nuisance[k][0], run.p.nuisance[k][1]);
  return s;
}

// Locate and name, in at most two passes: when sigma came from second differences of the
// *baseline* residuals a large model error can leak into it; it is estimated again from the final
// model's residuals and, if that differs by more than 3 %, the selection reruns with it.
void LocateAndName(Run& run, Diagnosis& out) {
  const DiagnosisOptions& opt = *run.opt;
  const Problem baseline_problem = run.p;
  const FitOutcome baseline_fit = run.cur;
  const SensorConfig baseline_base = run.base;
  const Data baseline_data = run.d;  // the wiring step may select the samples again
  const std::vector<std::string> lib = opt.library.empty() ? EffectLibrary() : opt.library;
  for (const std::string& name : lib) {
    const std::string why = NotTriedReason(run, FindCandidate(name));
    if (!why.empty()) out.not_tried.push_back({name, why});
  }
  for (int pass = 0; pass < 2; ++pass) {
    out.noise_sigma_V = run.d.sigma;
    out.baseline = run.cur.q;
    out.G_baseline = {"irradiance.G_V", run.cur.v[0], run.cur.sigma[0]};
    Say(run, pass == 0 ? "locating the mismatch" : "noise re-estimated: selecting again");
    out.regions = Locate(run.d, Directions(run), ForLocate(run.d, ModelValues(run.p, run.cur.v)),
                         run.cur.v[0], out.map_before);
    const double baseline_excess = std::max(0.0, Excess(run.cur));
    WiringStep(lib, run, out, baseline_excess);
    for (int round = 0; round < opt.max_effects; ++round)
      if (!SelectionRound(lib, run, out, baseline_excess)) break;
    const bool estimated = out.noise_source == NoiseMethod::kSecondDifferences ||
                           out.noise_source == NoiseMethod::kRepeats;
    if (pass == 1 || !estimated || out.effects.empty()) break;
    std::string method;
    const std::vector<Channels> fitted = ModelValues(run.p, run.cur.v);
    const double s1 = out.noise_source == NoiseMethod::kRepeats
                          ? RepeatSigma(run.d, fitted, 0.05 * run.G0, method)
                          : SecondDifferenceSigma(run.d, fitted, 0.05 * run.G0, method);
    if (!(s1 > 0) || std::abs(s1 / run.d.sigma - 1) <= 0.03) break;
    run.d = baseline_data;
    run.d.sigma = s1;
    const auto at = method.find("baseline residuals");
    if (at != std::string::npos) method.replace(at, 18, "fitted model's residuals");
    out.noise_method = method + ", re-estimated after the fit (the baseline's gave " +
                       Fmt(1e3 * out.noise_sigma_V) + " mV)";
    run.active.clear();
    run.excluded.clear();
    run.base = baseline_base;
    out.effects.clear();
    out.ambiguous.clear();
    out.rounds.clear();
    out.rejected.clear();
    run.p = baseline_problem;
    run.p.nuisance = baseline_fit.nuisance;
    run.cur = Fit(run.p);
  }
}

// The final model: uncertainties after the last refit, regions after, the fitted scenario.
// Returns the final model's values (for the verdict).
std::vector<Channels> Finish(const Recording& rec, Run& run, Diagnosis& out) {
  size_t o = 1;
  for (size_t i = 0; i < run.active.size(); ++i) {
    out.effects[i].params = Params(run.p, run.cur, o, run.active[i]);
    o += run.active[i]->params.size();
  }
  out.final = run.cur.q;
  out.G_final = {"irradiance.G_V", run.cur.v[0], run.cur.sigma[0]};
  std::vector<Channels> model = ModelValues(run.p, run.cur.v);
  out.regions_after =
      Locate(run.d, Directions(run), ForLocate(run.d, model), run.cur.v[0], out.map_after);
  // The fitted model as a scenario: the recording's sun vectors as its attitude set.
  const Scenario& nominal = *run.nominal;
  const SensorConfig& nom = nominal.sensor;
  out.fitted = nominal;
  out.fitted.name = nominal.name + "_fitted";
  out.fitted.sensor = run.p.Build(run.cur.v);
  out.fitted.sensor.electronics.noise = nom.electronics.noise;
  out.fitted.sensor.electronics.noise.enabled = true;
  out.fitted.sensor.electronics.noise.sigma_V =
      std::sqrt(std::max(0.0, run.d.sigma * run.d.sigma - run.lsb * run.lsb / 12));
  out.fitted.sensor.electronics.adc = nom.electronics.adc;
  out.fitted.sensor.irradiance.G_V = run.cur.v[0];
  if (!run.opt->truthless) {
    out.fitted.attitudes = AttitudeSpec{};
    out.fitted.attitudes.kind = "file";
    std::error_code ec;
    const auto abs = std::filesystem::absolute(rec.path, ec);
    out.fitted.attitudes.path = ec ? rec.path : abs.string();
  }
  return model;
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
  out.model = nominal.source;
  out.truthless = opt.truthless;
  Run run;
  run.nominal = &nominal;
  run.opt = &opt;
  run.rec = &rec;
  Prepare(nominal, rec, opt, run, out);
  Say(run, "baseline fit and noise");
  BaselineAndNoise(rec, run, out);
  LocateAndName(run, out);
  Say(run, "final model, maps, verdict");
  const std::vector<Channels> model = Finish(rec, run, out);
  // Angle accuracy: the poly algorithm calibrated on each model's noise-free signals at the
  // recording's own sun vectors, applied to the recording.
  if (opt.truthless) {
    out.accuracy.note = "no truth in truthless mode";
  } else {
    SensorConfig nb = run.base;
    nb.irradiance.G_V = out.G_baseline.value;
    out.accuracy = ComputeAccuracy(run.d, rec.path, nb, run.p.Build(run.cur.v));
  }
  Judge(run.d, model, opt, out);
  return out;
}

}  // namespace quadsun
