// The greedy selection by BIC (sim/diagnosis/diagnosis.h, step 3): which candidates a round tries,
// the early rejection, the plausibility of a fitted effect, and the round itself.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "models/effects.h"
#include "sim/diagnosis/fit/samples.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/model/library_rules.h"
#include "sim/diagnosis/policy.h"
#include "sim/diagnosis/select/state.h"

namespace quadsun::diagnosis {

bool Eligible(const Context& ctx, const State& s, const Candidate& e) {
  const SensorConfig& nom = ctx.Nominal();
  if (std::find(s.active.begin(), s.active.end(), &e) != s.active.end()) return false;
  if (std::find(s.excluded.begin(), s.excluded.end(), e.name) != s.excluded.end()) return false;
  if (ctx.opt->truthless && !TriedTruthless(e, nom, ctx.opt->fit_intensity)) return false;
  if (e.alternatives) return false;  // a wiring row: WiringStep
  if (!NotTriedReason(ctx, e).empty()) return false;
  if (e.params.empty() && InNominal(e, nom)) return false;  // a switch already on: nothing to fit
  if (e.needs) {
    const bool have = InNominal(*FindCandidate(e.needs), nom) ||
                      std::any_of(s.active.begin(), s.active.end(), [&](const Candidate* a) {
                        return std::string(a->name) == e.needs;
                      });
    if (!have) return false;
  }
  return true;
}
std::string NotTriedReason(const Context& ctx, const Candidate& e) {
  if (std::string why = NotOnAPsd(ctx.Nominal(), e); !why.empty()) return why;
  return e.not_tried ? e.not_tried(ctx.Nominal(), ctx.facts) : std::string();
}

std::string Implausible(const Context& ctx, const Problem& p, const FitOutcome& f, size_t first,
                        const Candidate& e) {
  const SensorConfig& nom = ctx.Nominal();
  for (size_t j = 0; j < e.params.size(); ++j) {
    const double v = f.v[first + j], lo = p.lo[first + j], hi = p.hi[first + j];
    const auto [plo, phi] = PlausibleRange(e, j, nom, ctx.G0);
    const std::string key = e.params[j].key;
    double nominal_value = 0;
    const bool has_nominal = GetSensorNumber(nom, key, &nominal_value);
    const std::string nominal_note =
        has_nominal && InNominal(e, nom) ? ", nominal " + Fmt(nominal_value, 4) : "";
    const std::string needs = "needs " + key + " = " + Fmt(v, 4);
    // On a bound: within a thousandth of the search range (a fit held there approaches the clamp
    // from inside: angular_response2's c20 ended at 49.995 of 50 on a spin without attitude).
    const double near = std::max(1e-3 * (hi - lo), 1e-6);
    if (std::abs(v - lo) <= near || std::abs(v - hi) <= near)
      return needs + ", on its search bound [" + Fmt(lo, 4) + ", " + Fmt(hi, 4) + "]";
    if (v < plo || v > phi)
      return needs + " (plausible " + Fmt(plo, 4) + " to " + Fmt(phi, 4) + nominal_note + ")";
  }
  if (e.implausible) {
    const Data& d = *p.d;
    std::vector<Eigen::Vector3d> dirs = d.sun;
    if (d.truthless)
      for (size_t k = 0; k < dirs.size() && k < f.nuisance.size(); ++k)
        dirs[k] = SunFromTan(f.nuisance[k][0], f.nuisance[k][1]);
    const std::string why = e.implausible({p.Build(f.v), d.at, dirs, d.sigma});
    if (!why.empty()) return why;
  }
  if (e.dependent_key) {  // the dependent element must be plausible too
    const double v = DependentValue(e, f.v.data() + first);
    const auto [plo, phi] = PlausibleRange(e, 0, nom, ctx.G0);
    if (v < plo || v > phi)
      return std::string("needs ") + e.dependent_key + " = " + Fmt(v, 4) + " (plausible " +
             Fmt(plo, 4) + " to " + Fmt(phi, 4) + ")";
  }
  return "";
}

namespace {

// Screening on a subsample: a recording of more than DiagnosisOptions::screen_above_samples
// samples (default 8000) has each round's
// candidates fitted first on kPolicy.screen_samples of them (ScreeningSamples: evenly spaced, the brightest, the field's edge, the worst-fitted
// direction cells — none chosen for its own residual), the current model refitted there too, and
// judged by the delta BIC there (nested fits on the same samples). Fitted on every sample: the
// candidates with a positive delta BIC on the subsample, the best first, at most kPolicy.contenders.
// The others are reported with the subsample's delta BIC (screened_on: on the subsample's scale,
// not the recording's). An effect too weak to show on the subsample is missed: the price of a
// cost that grows with the data only through the contenders' fits and the fixed stages.
// Truthless with direction paths, half the subsample is whole passes (WholePasses: the coarse
// samples placed through their pass's fine samples, as on every sample).

// The round's screening subsample and the current model refitted on it.
struct Screen {
  Data d;
  Problem p;
  Fitted cur;
};

// Truthless, every round of a recording of more than twice kPolicy.truthless_screen_samples is
// screened the same way on a subsample of about that many, whatever the recording's size: a
// truthless fit on every sample costs a direction solve per sample per evaluation (0.2-2 s each on
// the 6000-sample spin, 12 candidates a round), on the subsample a quarter of that, and started
// from their subsample fits the contenders' fits on every sample converge in a few evaluations.
// On a gross misfit the candidates' delta BICs differ by 10^4 to 10^6 (the orbit case: saturation
// 1.97e6, the next three 1.6e6 to 1.8e6, the rest under 2e5), which a thousand samples rank; on a
// fine one the contenders (positive delta BIC on the subsample, at most kPolicy.contenders) carry
// the decision to every sample. Truth mode keeps its fits on every sample below
// DiagnosisOptions::screen_above_samples: they cost ~0.1 s each.

// The size of the round's screening subsample, 0 for none.
size_t ScreenSize(const DiagnosisOptions& opt, const State& s) {
  if (opt.screen_above_samples == 0) return 0;
  if (s.d.y.size() > opt.screen_above_samples) return kPolicy.screen_samples;
  if (s.d.truthless && s.d.y.size() > 2 * kPolicy.truthless_screen_samples)
    return kPolicy.truthless_screen_samples;
  return 0;
}

// The round's screening subsample of about n samples (ScreenSize) and the current model on it.
void MakeScreen(const Context& ctx, const State& s, size_t n, Screen& sc) {
  const std::vector<Channels> model = ModelValues(s.p, s.cur.v);
  std::vector<double> misfit(s.d.y.size(), 0);
  for (size_t k = 0; k < misfit.size(); ++k)
    for (int i = 0; i < 4; ++i)
      if (s.d.use[4 * k + i]) misfit[k] += std::pow((s.d.y[k][i] - model[k][i]) / s.d.sigma, 2);
  // With direction paths: half the subsample as whole passes, so that its coarse samples are
  // placed as on every sample.
  const bool paths = !s.d.passes.empty();
  std::vector<size_t> keep = ScreeningSamples(s.d, misfit, s.Directions(), paths ? n / 2 : n);
  if (paths) keep = WholePasses(s.d, keep, n / 2);
  sc.d = SubsampleAt(s.d, keep);
  sc.p = MakeProblem(sc.d, s.base, s.cur.v[0], s.active, s.cur.v, ctx.Nominal());
  if (s.d.truthless)
    for (size_t k : keep) sc.p.nuisance.push_back(s.p.nuisance[k]);
  sc.cur = FitAndAssess(sc.p);
  sc.p.nuisance = sc.cur.nuisance;
}

// The current model and candidate e on data d, started from `start` (the current values, or a
// subsample fit's with e's), the directions from `nuisance`.
Problem WithCandidate(const Context& ctx, const State& s, const Data& d,
                      const std::vector<double>& start, const Nuisance& nuisance,
                      const Candidate* e) {
  std::vector<const Candidate*> act = s.active;
  act.push_back(e);
  Problem trial = MakeProblem(d, s.base, start[0], act, start, ctx.Nominal());
  trial.nuisance = nuisance;
  return trial;
}

// The delta BIC over the current fit `cur` (on trial's data, M its entries) that the first
// Gauss-Newton step from trial's start predicts, as a screened score; none for a candidate without
// parameters or with a start on a kink (saturation starts at the largest recorded value, where the
// gradient is zero whatever the data).
std::optional<CandidateScore> Predicted(const Candidate& e, Problem& trial, const Fitted& cur) {
  if (e.params.empty() || e.start_at_largest_recorded) return std::nullopt;
  const double k = double(e.params.size()), lnM = std::log(double(std::max<size_t>(trial.d->M, 2)));
  const double gain = cur.chi2 - PredictedChi2(trial, &trial.nuisance);
  if (!std::isfinite(gain)) return std::nullopt;
  CandidateScore sc{e.name, gain - k * lnM, cur.quality, {}};
  sc.screened = true;
  return sc;
}

// Whether predicted score sc of candidate e (on M entries) gains under a tenth of the chi^2 that
// naming needs.
bool GainsTooLittle(const DiagnosisOptions& opt, const Candidate& e, const CandidateScore& sc,
                    size_t M) {
  const double k = double(e.params.size()), lnM = std::log(double(std::max<size_t>(M, 2)));
  return sc.delta_bic + k * lnM < kPolicy.screen_fraction * (opt.significance_bic + k * lnM);
}

// Early rejection: a candidate whose predicted chi^2 gain is under a tenth of what naming needs is
// not fitted: its predicted score.
std::optional<CandidateScore> RejectedEarly(const DiagnosisOptions& opt, const Candidate& e,
                                            Problem& trial, const Fitted& cur) {
  std::optional<CandidateScore> sc = Predicted(e, trial, cur);
  if (!sc || !GainsTooLittle(opt, e, *sc, trial.d->M)) return std::nullopt;
  return sc;
}

// A candidate fitted on every sample this round.
struct Trial {
  const Candidate* e;
  Fitted f;
  Problem p;
};

// The round's ranking (the trials by delta BIC, then the screened candidates) recorded in
// s.rounds, and the effect named from it: the best of the significant, plausible, material
// trials, with those within the ambiguity margin; the others noted as rejected. Returns whether an
// effect was named.
bool NameFromTrials(const Context& ctx, State& s, std::vector<Trial>& trials,
                    const std::vector<CandidateScore>& scores, std::vector<CandidateScore> screened,
                    double baseline_excess) {
  const DiagnosisOptions& opt = *ctx.opt;
  std::vector<size_t> order(trials.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return scores[a].delta_bic > scores[b].delta_bic; });
  std::vector<CandidateScore> sorted;
  for (size_t i : order) sorted.push_back(scores[i]);
  std::stable_sort(screened.begin(), screened.end(),
                   [](const auto& a, const auto& b) { return a.delta_bic > b.delta_bic; });
  sorted.insert(sorted.end(), screened.begin(), screened.end());
  s.rounds.push_back(sorted);
  // The candidates that may be named: significant, plausible, material.
  std::vector<size_t> ok;
  for (size_t i : order) {
    if (!(scores[i].delta_bic > opt.significance_bic)) break;
    const Trial& t = trials[i];
    const double removed = Removed(s.cur.chi2, t.f.chi2, Excess(s.cur));
    std::string why = Implausible(ctx, t.p, t.f, s.cur.v.size(), *t.e);
    const bool immaterial =
        why.empty() && ExcessDetectable(s.cur) && removed < opt.material_fraction;
    if (immaterial)
      why = RemovesOnly(removed, "(delta BIC " + Fmt(scores[i].delta_bic, 3) + " on " +
                                     std::to_string(s.d.M) + " residuals)");
    if (why.empty())
      ok.push_back(i);
    else
      NoteRejected(s, scores[i], why, Removed(s.cur.chi2, t.f.chi2, baseline_excess), immaterial);
  }
  const double named_bic = ok.empty() ? -1e300 : scores[ok[0]].delta_bic;
  for (RejectedCandidate& r : s.rejected)
    for (const CandidateScore& sc : sorted)
      if (sc.name == r.name && sc.delta_bic == r.delta_bic && r.delta_bic > named_bic)
        r.preferred = true;
  if (ok.empty()) return false;
  Trial& best = trials[ok[0]];
  AddedEffect a = MakeAdded(*best.e, best.p, best.f, s.cur.v.size(), s, scores[ok[0]].delta_bic,
                            baseline_excess);
  for (size_t k = 1; k < ok.size(); ++k)
    if (a.delta_bic - scores[ok[k]].delta_bic < opt.ambiguity_bic)
      a.ambiguous_with.push_back(scores[ok[k]].name);
  if (!a.ambiguous_with.empty()) {
    std::vector<std::string> group{a.name};
    group.insert(group.end(), a.ambiguous_with.begin(), a.ambiguous_with.end());
    s.ambiguous.push_back(group);
  }
  std::erase_if(s.rejected, [&](const RejectedCandidate& r) { return r.name == a.name; });
  for (const std::string& x : best.e->excludes) s.excluded.push_back(x);
  s.active.push_back(best.e);
  NoteFit(s, "the fit that named " + a.name, best.f.summary);
  s.Adopt(std::move(best.p), std::move(best.f));
  s.effects.push_back(a);
  if (!s.d.passes.empty()) UpdatePath(s);  // the directions improved with the model
  return true;
}

}  // namespace

bool SelectionRound(const Context& ctx, State& s, double baseline_excess) {
  const DiagnosisOptions& opt = *ctx.opt;
  std::vector<Trial> trials;
  std::vector<CandidateScore> scores, screened;
  const std::string round = "round " + std::to_string(s.rounds.size() + 1);
  const size_t screen_n = ScreenSize(opt, s);
  const bool screen = screen_n > 0;
  Screen sc;
  struct Contender {
    const Candidate* e;
    Fitted f;    // on the subsample
    double bic;  // delta BIC on the subsample
    Problem p;
  };
  std::vector<Contender> pre;
  // A fit on every sample: scored, kept as a trial and as a variant of the model.
  auto fit_on_every_sample = [&](const Candidate* e, Problem trial) {
    Fitted f = FitAndAssess(trial);
    if (f.summary.Converged()) s.variants.push_back({f.chi2, trial.keys, f.v});
    scores.push_back({e->name, s.cur.quality.bic - f.quality.bic, f.quality,
                      Params(trial, f, s.cur.v.size(), e)});
    trials.push_back({e, std::move(f), std::move(trial)});
  };
  if (screen) {
    ctx.Say(round + ": screening on a subsample", 0);
    MakeScreen(ctx, s, screen_n, sc);
    ctx.cost.stages.back().samples = sc.d.y.size();
  }
  size_t tried = 0;
  for (const Candidate* e : ctx.library) {
    ++tried;
    if (!Eligible(ctx, s, *e)) continue;
    ctx.Say(round + ": " + e->name + " (" + std::to_string(tried) + "/" +
                std::to_string(ctx.library.size()) + ")" + (screen ? " on the subsample" : ""),
            screen ? sc.d.y.size() : s.d.y.size());
    // On the subsample (predicted there at its scale: generous, the worst fitted included), or
    // on every sample.
    const Data& d = screen ? sc.d : s.d;
    const Fitted& cur = screen ? sc.cur : s.cur;
    Problem trial = WithCandidate(ctx, s, d, cur.v, screen ? sc.p.nuisance : s.p.nuisance, e);
    if (std::optional<CandidateScore> early = RejectedEarly(opt, *e, trial, cur)) {
      if (screen) early->screened_on = sc.d.y.size();
      screened.push_back(*early);
      continue;
    }
    if (!screen) {
      fit_on_every_sample(e, std::move(trial));
      continue;
    }
    Fitted f = FitAndAssess(trial);
    const double bic = sc.cur.quality.bic - f.quality.bic;
    pre.push_back({e, std::move(f), bic, std::move(trial)});
  }
  double best_fitted = -INFINITY;  // the best delta BIC of the contenders fitted on every sample
  if (screen && !pre.empty()) {
    // The contenders, fitted on every sample from their subsample fits; the others reported as
    // the subsample found them.
    std::vector<size_t> order(pre.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return pre[a].bic > pre[b].bic; });
    for (size_t r = 0; r < order.size(); ++r) {
      Contender& c = pre[order[r]];
      if (!(r < kPolicy.contenders && c.bic > 0)) {
        CandidateScore cs{c.e->name, c.bic, c.f.quality, Params(c.p, c.f, s.cur.v.size(), c.e)};
        cs.screened_on = sc.d.y.size();
        screened.push_back(cs);
        continue;
      }
      ctx.Say(round + ": " + c.e->name + " on every sample", s.d.y.size());
      Problem trial = WithCandidate(ctx, s, s.d, c.f.v, s.p.nuisance, c.e);
      // From its subsample fit, a Gauss-Newton step on every sample first (near the optimum, the
      // quadratic model holds): a contender that gains nothing there (the subsample's own samples
      // favoured it), or whose predicted delta BIC falls short of the best one fitted by more
      // than kPolicy.contender_margin of it and the ambiguity margin, can be neither named nor ambiguous
      // with what is: its predicted score, without its fit.
      if (std::optional<CandidateScore> pred = Predicted(*c.e, trial, s.cur)) {
        const bool no_gain = GainsTooLittle(opt, *c.e, *pred, s.d.M);
        const bool behind =
            !trials.empty() &&
            pred->delta_bic <
                best_fitted - std::max(opt.ambiguity_bic, kPolicy.contender_margin * best_fitted);
        if (no_gain || behind) {
          screened.push_back(*pred);
          continue;
        }
      }
      fit_on_every_sample(c.e, std::move(trial));
      // Only a contender that could be named sets the bar for the next: one fitted to an
      // implausible value (a curvature run to its search bound) does not hold the others back.
      const Trial& t = trials.back();
      if (Implausible(ctx, t.p, t.f, s.cur.v.size(), *t.e).empty())
        best_fitted = std::max(best_fitted, scores.back().delta_bic);
    }
  }
  if (trials.empty()) {
    if (!screened.empty()) s.rounds.push_back(screened);
    return false;
  }
  return NameFromTrials(ctx, s, trials, scores, std::move(screened), baseline_excess);
}

}  // namespace quadsun::diagnosis
