#pragma once
// The diagnosis' candidate effects: one row each, in the order they are tried. A row names the
// scenario keys it fits (models/effects.h: the same keys as the scenario files and --set), their
// plausible ranges and fit scale, the start values, and the example magnitude `quadsun conceal`
// plants. Everything else (apply, read back, plant, whether the nominal model already has it) is
// generic over the keys, so a new switch of the forward model becomes a candidate by adding a row.
#include <cmath>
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

// A plausibility condition on the whole fitted effect over the recording (beyond the parameters'
// own ranges).
enum class RowCheck {
  kNone,
  kPedestalNonNegative,  // stray light adds light: p(t) >= -2 sigma at every recorded time
  kTransmission30,       // angular response: |T - 1| <= 0.3 at every recorded direction
};

struct Candidate {
  const char* name;
  const char* physics;      // what it is, in words
  const char* switch_key;   // "effects.<switch>.enabled", turned on when applied; nullptr: a design
                            // value that is always in the model and is refined
  const char* present_key;  // with a switch: also needs this value > 0 to be in the nominal model
  bool moves_spot_only;     // absorbed by a free direction (not a truthless candidate)
  std::vector<CandidateParam> params;
  // An array fitted with its mean fixed at 1 (the overall level is G): the parameters are its first
  // elements, this key the last, = (n + 1) - sum of the others; start values normalised to mean 1.
  const char* dependent_key = nullptr;
  bool start_at_largest_recorded = false;  // start (switch off) at the largest recorded value
  std::vector<PlantStep> plant = {};       // the generator's example magnitude
  std::vector<std::string> excludes = {};  // candidates it makes redundant
  const char* needs = nullptr;             // a candidate only once this one is in the model
  bool needs_temperature = false;          // a candidate only with a temp_C column
  // A candidate only when the time stamps span this many periods (effects.stray_light.period_s).
  int needs_orbits = 0;
  // Wiring (polarity, harness): tried as discrete alternatives before the continuous effects when
  // the baseline misfit is gross (sim/diagnosis/diagnose.cpp, WiringStep), never in the rounds.
  bool wiring = false;
  RowCheck check = RowCheck::kNone;
  std::vector<std::pair<const char*, const char*>> plant_text = {};  // text keys the generator sets
};

const std::vector<Candidate>& Candidates();
const Candidate* FindCandidate(const std::string& name);
// The switches of models/effects.h that are not candidates, each with the reason.
const std::vector<std::pair<std::string, std::string>>& ExcludedSwitches();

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
