#pragma once
// The diagnosis' candidate effects: one row each, in the order they are tried (the rows:
// sim/diagnosis/model/library.cpp). A row names the scenario keys it fits (models/effects.h: the same
// keys as the scenario files and --set), their plausible ranges and fit scale, the start values,
// the example magnitude `quadsun conceal` plants, and carries its own rules as optional hooks
// (sim/diagnosis/model/library_rules.h): why it cannot be tried on a recording, a plausibility check on
// the whole fitted effect, discrete alternatives (wiring). Everything else (apply, read back,
// plant, whether the nominal model already has it: sim/diagnosis/model/candidate.cpp) is generic over
// the keys, and the driver reads rows, never names: a new switch of the forward model becomes a
// candidate by adding a row.
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "models/sensor_model.h"

namespace quadsun::diagnosis {

// The range a parameter can take on a real sensor (docs/diagnosis.md gives the sources): a fit
// outside it is not named as found. lo, hi are absolute, or factors of the nominal value, of G, of
// the sun's angular radius at the scenario's distance (0.2666 deg / au), or of the nominal height.
struct Plausible {
  enum Basis { kAbsolute, kTimesNominal, kTimesG, kTimesSunRadius, kTimesHeight, kTimesFullScale };
  Basis basis;
  double lo, hi;
};

struct CandidateParam {
  const char* key;        // scenario key, e.g. "effects.detector_offset.dx_mm"
  double scale;           // typical size of a change (the fit's unit)
  double lo, hi;          // the fit's search bounds (wider than plausible: a fit that ends there
                          // or outside `plausible` is reported, not named)
  double start_when_off;  // start value when the nominal model lacks the effect; NaN: its value
  Plausible plausible;    // on a real sensor
  const char* at_most = nullptr;  // a key whose value bounds this one from above when applied
};

struct PlantStep {
  enum Op { kSet, kTimes, kPlus, kTimesG };  // value, nominal x value, nominal + value, value x G
  const char* key;
  Op op;
  double value;
};

// What a row's rules may read of the recording and the run (the hooks of Candidate below).
struct RecordingFacts {
  bool has_temperature = false;  // a temp_C column
  bool has_time = false;         // a t column
  double t_span = 0;             // last minus first time stamp [s]
  bool truthless = false;
  bool inverted_given = false;  // the recording was inverted on reading (--invert)
};

// The whole fitted effect over the recording, for a row's plausibility check: the model with the
// effect at its fitted values, and each used sample's conditions and direction (the truth, or the
// solved direction in truthless mode).
struct FittedEffect {
  const SensorConfig& model;
  const std::vector<Conditions>& at;
  const std::vector<Eigen::Vector3d>& directions;
  double sigma_V;  // noise per entry
};

// One discrete alternative of a wiring row (polarity, harness order).
struct Alternative {
  bool on = false;    // the row's switch is on in the model (the first alternative is off)
  std::string label;  // shown after the candidate's name, e.g. "A=A,B=D,C=C,D=B" (may be empty)
  std::vector<std::pair<std::string, std::string>> text;  // text keys set in the model
  std::string setting;  // what the report says was found, e.g. effects.channel_swap.mapping = "..."
  // The light behind recorded values y under this alternative, given the row's parameter values
  // (truthless: start directions, and the samples' selection when `light_differs`).
  std::function<void(Channels& y, const double* values)> to_light;
  // The alternative changes which channels are lit (an inverted output: a dark channel reads the
  // reference), so the samples must be selected again by their light once it is found.
  bool light_differs = false;
  // Further changes to the model under this alternative (after `text`), e.g. a PSD's active area
  // the size of the nominal quadrant's outline. Empty: none.
  std::function<void(SensorConfig&)> configure = {};
};

struct Candidate {
  const char* name;
  const char* physics;  // what it is, in words
  // "effects.<switch>.enabled", turned on when applied; nullptr: a design value that is always in
  // the model and is refined.
  const char* switch_key = nullptr;
  // With a switch: also needs this value > 0 to be in the nominal model.
  const char* present_key = nullptr;
  bool moves_spot_only = false;  // absorbed by a free direction (not a truthless candidate) ...
  // ... except through the cosine factor: a detector offset (dx, dy) moves the spot against the
  // direction, so a free direction that puts the spot back sees cos(theta) of another direction,
  // T ~ 1 + (dx tan alpha_x + dy tan alpha_y) / h to first order. Tried truthless when the
  // nominal has the cosine factor and the intensity is not fitted per sample (TriedTruthless).
  bool truthless_via_cosine = false;
  std::vector<CandidateParam> params = {};
  // An array fitted with its mean fixed at 1 (the overall level is G): the parameters are its first
  // elements, this key the last, = (n + 1) - sum of the others; start values normalised to mean 1.
  const char* dependent_key = nullptr;
  // Starts (switch off in the nominal model) at the largest recorded value: on a kink, where the
  // gradient says nothing, so the early rejection by a Gauss-Newton step does not apply.
  bool start_at_largest_recorded = false;
  std::vector<PlantStep> plant = {};                                 // the generator's example
  std::vector<std::pair<const char*, const char*>> plant_text = {};  // text keys it sets
  std::vector<std::string> excludes = {};  // candidates it makes redundant once named
  const char* needs = nullptr;             // a candidate only once this one is in the model
  // Why it cannot be tried on this recording at all (empty: it can), e.g. a temperature effect
  // without a temp_C column. Empty function: always tried.
  std::function<std::string(const SensorConfig& nominal, const RecordingFacts&)> not_tried = {};
  // Why the whole fitted effect is implausible (empty: plausible), beyond its parameters' ranges.
  std::function<std::string(const FittedEffect&)> implausible = {};
  // A wiring row: discrete alternatives, the first the switch off, tried before the continuous
  // effects when the baseline misfit is gross (sim/diagnosis/select/wiring.cpp), never in the rounds.
  // The arguments: the nominal model, truthless (one alternative per class the data can tell
  // apart).
  std::function<std::vector<Alternative>(const SensorConfig& nominal, bool truthless)>
      alternatives = {};
};

// The scale of the signal, fitted in every model (the first parameter of every problem).
inline constexpr const char* kSignalKey = "irradiance.G_V";

const std::vector<Candidate>& Candidates();
const Candidate* FindCandidate(const std::string& name);
// The switches of models/effects.h that are not candidates, each with the reason.
const std::vector<std::pair<std::string, std::string>>& ExcludedSwitches();

// Whether e is a truthless candidate under the nominal model: not an effect a free direction
// absorbs (moves_spot_only), or one the cosine factor reveals (truthless_via_cosine) with the
// cosine on and no per-sample intensity.
bool TriedTruthless(const Candidate& e, const SensorConfig& nominal, bool fit_intensity);
// Whether the nominal model already carries the effect (so the generator cannot hide it).
bool InNominal(const Candidate& e, const SensorConfig& nominal);
// Start values of the parameters: the nominal model's (when it has the effect) or start_when_off.
void StartValues(const Candidate& e, const SensorConfig& nominal, double largest_recorded_V,
                 double* v);
// Switches the effect on in `c` with parameter values v.
void Apply(const Candidate& e, SensorConfig& c, const double* v);
// The parameter values of a configuration (the planted truth).
void Read(const Candidate& e, const SensorConfig& c, double* v);
// The dependent value (dependent_key) for parameters v.
double DependentValue(const Candidate& e, const double* v);
// Plants the generator's example magnitude into `c`.
void Plant(const Candidate& e, SensorConfig& c);
// The plausible range [lo, hi] of parameter j for the nominal model (G: its signal level at 1 AU).
std::pair<double, double> PlausibleRange(const Candidate& e, size_t j, const SensorConfig& nominal,
                                         double G_V);

}  // namespace quadsun::diagnosis
