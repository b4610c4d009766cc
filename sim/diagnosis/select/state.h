#pragma once
// What the steps of the diagnosis share (sim/diagnosis/diagnose.cpp drives them): the run's fixed
// context, and the selection state a pass grows -- the data, the model, the fit and what has been
// named, tried and rejected. A pass that must start again (the noise re-estimated) restores a copy
// of the state whole; the Diagnosis is built from the state at the end.
#include <chrono>
#include <string>
#include <vector>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/fit/solvers.h"
#include "sim/diagnosis/model/library.h"
#include "sim/pipeline/cancel.h"
#include "sim/run/resources.h"

namespace quadsun::diagnosis {

// The wall time of each stage of a run, in order (the report's cost section).
struct StageClock {
  std::vector<StageCost> stages;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  // Closes the current stage and opens `next` (empty: only closes).
  void Mark(const std::string& next, size_t samples = 0) {
    const auto now = std::chrono::steady_clock::now();
    if (!stages.empty() && stages.back().seconds < 0) {
      stages.back().seconds = std::chrono::duration<double>(now - start).count();
      stages.back().peak_MB = PeakResidentMemory_MB();
    }
    if (!next.empty()) stages.push_back({next, -1.0, samples});
    start = now;
  }
};

// What does not change during the selection.
struct Context {
  const Scenario* nominal = nullptr;
  const DiagnosisOptions* opt = nullptr;
  const Recording* rec = nullptr;
  double G0 = 0;     // the nominal's G at 1 AU [V]
  double lsb = 0;    // the nominal's ADC step [V] (0 without an ADC)
  double lit_V = 0;  // truthless: a channel above this is lit
  RecordingFacts facts;
  std::vector<const Candidate*> library;  // the candidates of this run, in the order tried

  const SensorConfig& Nominal() const { return nominal->sensor; }
  // Every stage is a cancellation point (sim/pipeline/cancel.h) and a mark of the cost record.
  // `samples`: how many the stage's fits use (0: not recorded).
  void Say(const std::string& stage, size_t samples = 0) const {
    ThrowIfCancelled();
    cost.Mark(stage, samples);
    if (opt->progress) opt->progress(stage);
  }
  mutable StageClock cost;
};

// A fit and how it scores as a model of the recording.
struct Fitted : FitOutcome {
  FitQuality quality;
};

// chi^2 / dof, RMS, BIC = chi^2 + p ln M of a fit of p.
FitQuality Assess(const Problem& p, double chi2);
// Fit(p) and its assessment.
Fitted FitAndAssess(const Problem& p);

// The chi^2 excess over the noise, and whether it is detectable (above 3 sqrt(2 dof)).
double Excess(const Fitted& f);
bool ExcessDetectable(const Fitted& f);
// The share of `excess` (a chi^2 excess over the noise) that going from chi^2 `before` to `after`
// removes (0 when there is no excess).
double Removed(double before, double after, double excess);
// A rejection for too small a share: "removes only 3.2 % of the mismatch" and, when given, " " +
// `context` (where it was measured, what explains the rest).
std::string RemovesOnly(double removed, const std::string& context = "");

// The data and the current model's problem, which points into them (p.d is &d): a copy points
// the copied problem at the copied data. The one hand-written copy of the selection state, and
// only of the pair that needs it: every other member of State is copied by the compiler.
struct DataAndProblem {
  Data d;
  Problem p;  // the current model's problem

  DataAndProblem() = default;
  DataAndProblem(const DataAndProblem& o) : d(o.d), p(o.p) { Repoint(o); }
  DataAndProblem& operator=(const DataAndProblem& o) {
    if (this == &o) return *this;
    d = o.d;
    p = o.p;
    Repoint(o);
    return *this;
  }

 private:
  void Repoint(const DataAndProblem& o) {
    if (o.p.d == &o.d) p.d = &d;
  }
};

struct State : DataAndProblem {
  SensorConfig base;  // nominal without noise and ADC, G at 1 AU, wiring found
  Fitted cur;         // the current model's fit; p.nuisance == cur.nuisance
  std::vector<const Candidate*> active;
  std::vector<std::string> excluded;
  // What the Diagnosis reports of the selection.
  std::vector<AddedEffect> effects;
  std::vector<RejectedCandidate> rejected;  // first reason per candidate
  std::vector<std::vector<std::string>> ambiguous;
  std::vector<std::vector<CandidateScore>> rounds;
  std::vector<std::string> fit_notes;  // fits the result relies on that did not converge
  // Every model fitted on every sample during the selection (the model-choice spread, Finish).
  struct Variant {
    double chi2 = 0;
    std::vector<std::string> keys;
    std::vector<double> v;
  };
  std::vector<Variant> variants;
  size_t samples_used = 0, untested = 0;

  // Copies whole (every member, DataAndProblem's p pointed at this state's d).
  State() = default;
  State(const State&) = default;
  State& operator=(const State&) = default;

  // Makes (p, f) the current model (the warm start of what follows is f's directions).
  void Adopt(Problem p, Fitted f);
  // Refits the current model from its current values and directions.
  void Refit();
  // The directions of the used samples: the truth, or the solved ones in truthless mode.
  std::vector<Eigen::Vector3d> Directions() const;
};

// Notes a fit that did not converge (what it was, and how it stopped) in s.fit_notes.
void NoteFit(State& s, const std::string& what, const FitSummary& summary);

// The added effect e (its first parameter at `first` in p) as the report gives it, fitted by f
// from the state s.cur, `baseline_excess` the baseline's chi^2 excess.
AddedEffect MakeAdded(const Candidate& e, const Problem& p, const Fitted& f, size_t first,
                      const State& s, double delta_bic, double baseline_excess);

// Truthless with passes: the path model and its error model (the coarse samples' priors) from the current fit's
// directions, then the current model refitted with them (every candidate of a round then shares
// them, so their BIC stay comparable).
void UpdatePath(State& s);

// Why candidate e cannot be tried on this recording at all (empty when it can).
std::string NotTriedReason(const Context& ctx, const Candidate& e);
// Whether candidate e can be added to the state's model now (not active, not excluded by what
// is, tried in this mode, what it needs present).
bool Eligible(const Context& ctx, const State& s, const Candidate& e);
// Why the fitted candidate e (first parameter at `first` in p) cannot be named as found: a
// parameter outside its plausible range or on its search bound, or the row's own check on the
// whole effect (empty when it can).
std::string Implausible(const Context& ctx, const Problem& p, const FitOutcome& f, size_t first,
                        const Candidate& e);
// Records a candidate the data favour but that is not named (the first reason per candidate).
// `immaterial`: set aside for removing too small a share of the mismatch (RejectedCandidate).
void NoteRejected(State& s, const CandidateScore& sc, const std::string& reason, double removed,
                  bool immaterial = false);

// The wiring step (sim/diagnosis/select/wiring.cpp): true when a wiring fault was put in the model.
bool WiringStep(const Context& ctx, State& s, double baseline_excess);
// One round of the greedy selection (sim/diagnosis/select/selection.cpp): true when an effect was added.
bool SelectionRound(const Context& ctx, State& s, double baseline_excess);

}  // namespace quadsun::diagnosis
