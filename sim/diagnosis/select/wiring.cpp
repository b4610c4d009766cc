// Wiring: the polarity and harness faults are discrete alternatives (the library rows with
// `alternatives`). When the baseline misfit is gross (RMS above kPolicy.gross_misfit of G) every
// combination of the rows' alternatives -- e.g. the output inverted or not, times the 24 orders of
// the channels -- is fitted with G (and each row's parameters) on a subsample, the best refitted on
// all samples and put in the model when it is significant, plausible and removes most of the
// mismatch, so that a wiring fault does not drag the continuous effects to their bounds first.
#include <algorithm>
#include <stdexcept>

#include "models/effects.h"
#include "sim/diagnosis/fit/samples.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/policy.h"
#include "sim/diagnosis/select/state.h"

namespace quadsun::diagnosis {
namespace {

// The wiring rows tried, each with its alternatives; a combination picks one of each.
struct Wiring {
  std::vector<const Candidate*> rows;
  std::vector<std::vector<Alternative>> alts;
  using Pick = std::vector<size_t>;

  // The combinations in order (the first row's alternative outermost), all-off left out.
  std::vector<Pick> Combinations() const {
    std::vector<Pick> out;
    Pick pick(rows.size(), 0);
    while (true) {
      bool any_on = false;
      for (size_t r = 0; r < rows.size(); ++r) any_on = any_on || alts[r][pick[r]].on;
      if (any_on) out.push_back(pick);
      size_t r = rows.size();
      while (r > 0 && ++pick[r - 1] == alts[r - 1].size()) pick[--r] = 0;
      if (r == 0) break;
    }
    return out;
  }
  const Alternative& At(const Pick& pick, size_t r) const { return alts[r][pick[r]]; }
};

// The light behind recorded values y under a combination, the rows' parameters in v at their
// places in a problem (G first, then the rows switched on, in order).
Channels LightUnder(const Wiring& w, const Wiring::Pick& pick, const std::vector<double>& v,
                    Channels y) {
  size_t o = 1;
  for (size_t r = 0; r < w.rows.size(); ++r) {
    const Alternative& a = w.At(pick, r);
    a.to_light(y, a.on ? v.data() + o : nullptr);
    if (a.on) o += w.rows[r]->params.size();
  }
  return y;
}

// The first row a combination switches on.
const Candidate* FirstOn(const Wiring& w, const Wiring::Pick& pick) {
  for (size_t r = 0; r < w.rows.size(); ++r)
    if (w.At(pick, r).on) return w.rows[r];
  return nullptr;
}

// A combination's name: the first row switched on, with the labels of the alternatives.
std::string Label(const Wiring& w, const Wiring::Pick& pick) {
  std::string labels;
  for (size_t r = 0; r < w.rows.size(); ++r) {
    const Alternative& a = w.At(pick, r);
    if (a.on && !a.label.empty()) labels += (labels.empty() ? "" : ", ") + a.label;
  }
  return FirstOn(w, pick)->name + (labels.empty() ? "" : " (" + labels + ")");
}

// The problem of a combination on data d (truthless: directions started from the light the
// combination sees at the rows' start values).
Problem WiredProblem(const Data& d, const Context& ctx, const State& s, const Wiring& w,
                     const Wiring::Pick& pick) {
  SensorConfig b = s.base;
  std::vector<const Candidate*> active;
  for (size_t r = 0; r < w.rows.size(); ++r) {
    const Alternative& a = w.At(pick, r);
    for (const auto& [key, text] : a.text)
      if (!SetSensorText(b, key, text))
        throw std::logic_error("diagnosis library: no text key " + key);
    if (a.configure) a.configure(b);
    if (a.on) active.push_back(w.rows[r]);
  }
  Problem p = MakeProblem(d, b, ctx.G0, active, {}, ctx.Nominal());
  if (d.truthless)
    StartDirections(p, d.y, ctx.Nominal(),
                    [&](const Channels& y) { return LightUnder(w, pick, p.v0, y); });
  return p;
}

}  // namespace

bool WiringStep(const Context& ctx, State& s, double baseline_excess) {
  const DiagnosisOptions& opt = *ctx.opt;
  Wiring w;
  for (const Candidate& e : Candidates())  // in the library's order, whatever the run's
    if (e.alternatives && std::count(ctx.library.begin(), ctx.library.end(), &e) &&
        !InNominal(e, ctx.Nominal()) && NotTriedReason(ctx, e).empty()) {
      w.rows.push_back(&e);
      w.alts.push_back(e.alternatives(ctx.Nominal(), opt.truthless));
    }
  if (w.rows.empty() || !(s.cur.quality.rms_V > kPolicy.gross_misfit * ctx.G0)) return false;
  ctx.Say("wiring: polarity and channel orders");
  const Data sub = Subsample(s.d, kPolicy.wiring_subsample);
  const std::vector<Wiring::Pick> picks = w.Combinations();
  if (picks.empty()) return false;
  size_t best_i = 0;
  Fitted best_fit;  // the best alternative's fit on the subsample
  for (size_t i = 0; i < picks.size(); ++i) {
    Fitted f = FitAndAssess(WiredProblem(sub, ctx, s, w, picks[i]));
    if (i == 0 || f.chi2 < best_fit.chi2) best_i = i, best_fit = std::move(f);
  }
  const Wiring::Pick& best = picks[best_i];
  const double best_chi2 = best_fit.chi2;
  // The current model fitted on the same subsample: a best alternative that removes there under
  // half the share of the mismatch a wiring fault must remove is rejected without its fits on
  // every sample (its score the subsample's, on that scale; at 60 000 samples those fits took
  // 0.5 s of a 4 s diagnosis, for a polarity that made the fit worse by a factor of 10^3).
  {
    Problem C = MakeProblem(sub, s.base, s.cur.v[0], s.active, s.cur.v, ctx.Nominal());
    if (sub.truthless) StartDirections(C, sub.y, ctx.Nominal());
    const Fitted cur = FitAndAssess(C);
    const double removed = Removed(cur.chi2, best_chi2, Excess(cur));
    if (ExcessDetectable(cur) && removed < kPolicy.wiring_material / 2) {
      CandidateScore score{
          Label(w, best), cur.quality.bic - best_fit.quality.bic, best_fit.quality,
          Params(WiredProblem(sub, ctx, s, w, best), best_fit, 1, FirstOn(w, best))};
      score.screened_on = sub.y.size();
      s.rounds.push_back({score});
      NoteRejected(s, score,
                   RemovesOnly(removed, "on the " + std::to_string(sub.y.size()) +
                                            " samples the alternatives were compared on (a "
                                            "wiring fault explains all of it)"),
                   removed);
      return false;
    }
  }
  Problem P = WiredProblem(s.d, ctx, s, w, best);
  Fitted f = FitAndAssess(P);
  // From a start this far off (a gross misfit), one fit may stop short (truthless: the directions
  // move with it): refit from where it stopped while that still gains.
  for (int again = 0; again < kPolicy.wiring_refits; ++again) {
    Problem R = P;
    R.v0 = f.v;
    R.nuisance = f.nuisance;
    Fitted g = FitAndAssess(R);
    const bool gained = g.chi2 < f.chi2 - 1e-6 * f.chi2;
    if (g.chi2 < f.chi2) P = std::move(R), f = std::move(g);
    if (!gained) break;
  }
  const double dbic = s.cur.quality.bic - f.quality.bic;
  const double removed = Removed(s.cur.chi2, f.chi2, Excess(s.cur));
  std::string why;
  size_t o = 1;
  for (const Candidate* e : P.active) {
    if (why.empty()) why = Implausible(ctx, P, f, o, *e);
    o += e->params.size();
  }
  CandidateScore score{Label(w, best), dbic, f.quality, Params(P, f, 1, FirstOn(w, best))};
  s.rounds.push_back({score});
  if (why.empty() && !(dbic > opt.significance_bic)) why = "not significant";
  if (why.empty() && removed < kPolicy.wiring_material)
    why = RemovesOnly(removed, "(a wiring fault explains all of it)");
  if (!why.empty()) {
    NoteRejected(s, score, why, Removed(s.cur.chi2, f.chi2, baseline_excess));
    return false;
  }
  o = 1;
  for (size_t r = 0; r < w.rows.size(); ++r) {
    const Alternative& a = w.At(best, r);
    if (!a.on) continue;
    const Candidate* e = w.rows[r];
    AddedEffect added = MakeAdded(*e, P, f, o, s, dbic, baseline_excess);
    o += e->params.size();
    added.setting = a.setting;
    if (P.active.size() > 1) added.explanation += " (found together with the other wiring fault)";
    added.with_previous = e != FirstOn(w, best);
    s.effects.push_back(added);
    s.active.push_back(e);
  }
  NoteFit(s, "the fit that found the wiring", f.summary);
  s.base = P.base;
  const std::vector<double> found = f.v;
  s.Adopt(std::move(P), std::move(f));
  bool light_differs = false;
  for (size_t r = 0; r < w.rows.size(); ++r) light_differs |= w.At(best, r).light_differs;
  if (opt.truthless && light_differs) {
    // The samples were chosen by their recorded values, which the wiring changes (an inverted
    // output: a dark channel reads the reference): choose them again by their light, and refit.
    auto light = [&](const Channels& y) { return LightUnder(w, best, found, y); };
    Data& d = s.d;
    d.ClearSamples();
    SelectSamples(*ctx.rec, opt, ctx.lit_V, d, light);
    s.samples_used = d.M / 4;
    s.untested = d.untested.size();
    s.p.v0 = s.cur.v;
    StartDirections(s.p, d.y, ctx.Nominal(), light);
    s.cur = FitAndAssess(s.p);
    s.p.nuisance = s.cur.nuisance;
  }
  if (!s.d.passes.empty()) UpdatePath(s);
  return true;
}

}  // namespace quadsun::diagnosis
