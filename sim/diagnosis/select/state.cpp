#include "sim/diagnosis/select/state.h"

#include <cmath>

#include "sim/diagnosis/fit/path.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/policy.h"

namespace quadsun::diagnosis {

FitQuality Assess(const Problem& p, double chi2) {
  const Data& d = *p.d;
  FitQuality q;
  q.dof = p.Dof();
  q.n_params = p.n();
  q.chi2_dof = chi2 / q.dof;
  q.rms_V = d.sigma * std::sqrt(chi2 / double(d.M));
  q.bic = chi2 + p.n() * std::log(double(d.M));
  return q;
}

Fitted FitAndAssess(const Problem& p) {
  Fitted f;
  static_cast<FitOutcome&>(f) = FitContinued(p, kPolicy.fit_continuations);
  f.quality = Assess(p, f.chi2);
  return f;
}

double Excess(const Fitted& f) { return f.chi2 - f.quality.dof; }
bool ExcessDetectable(const Fitted& f) { return Excess(f) > 3 * std::sqrt(2 * f.quality.dof); }
double Removed(double before, double after, double excess) {
  return excess > 0 ? (before - after) / excess : 0;
}

std::string RemovesOnly(double removed, const std::string& context) {
  return "removes only " + Fmt(100 * removed, 2) + " % of the mismatch" +
         (context.empty() ? std::string() : " " + context);
}

void State::Adopt(Problem np, Fitted f) {
  p = std::move(np);
  p.d = &d;
  cur = std::move(f);
  p.nuisance = cur.nuisance;
}

void State::Refit() {
  p.nuisance = cur.nuisance;
  cur = FitAndAssess(p);
  p.nuisance = cur.nuisance;
}

std::vector<Eigen::Vector3d> State::Directions() const {
  if (!d.truthless) return d.sun;
  std::vector<Eigen::Vector3d> s(p.nuisance.size());
  for (size_t k = 0; k < s.size(); ++k) s[k] = SunFromTan(p.nuisance[k][0], p.nuisance[k][1]);
  return s;
}

void NoteFit(State& s, const std::string& what, const FitSummary& summary) {
  if (summary.Converged() && summary.unconverged_directions == 0) return;
  s.fit_notes.push_back(what + ": " + summary.Describe());
}

AddedEffect MakeAdded(const Candidate& e, const Problem& p, const Fitted& f, size_t first,
                      const State& s, double delta_bic, double baseline_excess) {
  AddedEffect a;
  a.name = e.name;
  a.params = Params(p, f, first, &e);
  a.rms_after_V = f.quality.rms_V;
  a.chi2_dof_after = f.quality.chi2_dof;
  a.delta_bic = delta_bic;
  a.mismatch_removed = Removed(s.cur.chi2, f.chi2, baseline_excess);
  a.explanation = e.physics;
  return a;
}

void UpdatePath(State& s) {
  s.d.path = ChoosePath(s.d, s.cur.nuisance);
  if (DropPathlessPasses(s.d, s.cur.nuisance)) {
    s.samples_used = s.d.M / 4;  // every entry of a used sample is used
    s.untested = s.d.untested.size();
    if (!s.d.passes.empty()) s.d.path = ChoosePath(s.d, s.cur.nuisance);
  }
  PathErrors(s.d, s.cur.nuisance);
  s.Refit();
}

void NoteRejected(State& s, const CandidateScore& sc, const std::string& reason, double removed,
                  bool immaterial) {
  for (const RejectedCandidate& r : s.rejected)
    if (r.name == sc.name) return;
  s.rejected.push_back({sc.name, reason, sc.delta_bic, removed, false, immaterial, sc.params});
}

}  // namespace quadsun::diagnosis
