// The operations on a library row, generic over its scenario keys (sim/diagnosis/model/library.h).
#include <algorithm>
#include <stdexcept>

#include "models/effects.h"
#include "sim/diagnosis/model/library.h"

namespace quadsun::diagnosis {
namespace {

double Get(const SensorConfig& c, const std::string& key) {
  double v = 0;
  if (!GetSensorNumber(c, key, &v)) throw std::logic_error("diagnosis library: no key " + key);
  return v;
}
void Set(SensorConfig& c, const std::string& key, double v) {
  if (!SetSensorNumber(c, key, v)) throw std::logic_error("diagnosis library: no key " + key);
}

// Mean of the parameters and the dependent element (the normalisation of a mean-1 array).
double ArrayMean(const Candidate& e, const SensorConfig& c) {
  double sum = Get(c, e.dependent_key);
  for (const CandidateParam& p : e.params) sum += Get(c, p.key);
  return sum / double(e.params.size() + 1);
}

}  // namespace

bool TriedTruthless(const Candidate& e, const SensorConfig& nominal, bool fit_intensity) {
  if (!e.moves_spot_only) return true;
  return e.truthless_via_cosine && nominal.irradiance.cosine.enabled && !fit_intensity;
}

bool InNominal(const Candidate& e, const SensorConfig& n) {
  if (!e.switch_key) return false;  // a design value: always in the model, a value to refine
  if (Get(n, e.switch_key) == 0) return false;
  return !e.present_key || Get(n, e.present_key) > 0;
}

void StartValues(const Candidate& e, const SensorConfig& n, double largest_recorded_V, double* v) {
  const bool on = InNominal(e, n);
  const double norm = on && e.dependent_key ? ArrayMean(e, n) : 1.0;
  for (size_t j = 0; j < e.params.size(); ++j) {
    const CandidateParam& p = e.params[j];
    if (on)
      v[j] = Get(n, p.key) / norm;
    else if (e.start_at_largest_recorded)
      v[j] = largest_recorded_V;
    else
      v[j] = std::isnan(p.start_when_off) ? Get(n, p.key) : p.start_when_off;
  }
}

void Apply(const Candidate& e, SensorConfig& c, const double* v) {
  if (e.switch_key) Set(c, e.switch_key, 1);
  for (size_t j = 0; j < e.params.size(); ++j) {
    const CandidateParam& p = e.params[j];
    Set(c, p.key, p.at_most ? std::min(v[j], Get(c, p.at_most)) : v[j]);
  }
  if (e.dependent_key) Set(c, e.dependent_key, DependentValue(e, v));
}

void Read(const Candidate& e, const SensorConfig& c, double* v) {
  const double norm = e.dependent_key ? ArrayMean(e, c) : 1.0;
  for (size_t j = 0; j < e.params.size(); ++j) v[j] = Get(c, e.params[j].key) / norm;
}

double DependentValue(const Candidate& e, const double* v) {
  double rest = double(e.params.size() + 1);
  for (size_t j = 0; j < e.params.size(); ++j) rest -= v[j];
  return rest;
}

void Plant(const Candidate& e, SensorConfig& c) {
  if (e.switch_key) Set(c, e.switch_key, 1);
  for (const auto& [key, text] : e.plant_text)
    if (!SetSensorText(c, key, text))
      throw std::logic_error("diagnosis library: no text key " + std::string(key));
  for (const PlantStep& s : e.plant) {
    const double now = Get(c, s.key);
    switch (s.op) {
      case PlantStep::kSet:
        Set(c, s.key, s.value);
        break;
      case PlantStep::kTimes:
        Set(c, s.key, now * s.value);
        break;
      case PlantStep::kPlus:
        Set(c, s.key, now + s.value);
        break;
      case PlantStep::kTimesG:
        Set(c, s.key, s.value * c.irradiance.G_V);
        break;
    }
  }
}

std::pair<double, double> PlausibleRange(const Candidate& e, size_t j, const SensorConfig& n,
                                         double G_V) {
  const CandidateParam& p = e.params[j];
  double f = 1;
  switch (p.plausible.basis) {
    case Plausible::kAbsolute:
      break;
    case Plausible::kTimesNominal:
      f = Get(n, p.key);
      break;
    case Plausible::kTimesG:
      f = G_V;
      break;
    case Plausible::kTimesSunRadius:
      f = 0.2666 / n.irradiance.sun_distance_au;
      break;
    case Plausible::kTimesHeight:
      f = n.optics.pinhole.height_mm;
      break;
    case Plausible::kTimesFullScale:
      f = n.electronics.adc.full_scale_V;
      break;
  }
  return {std::min(f * p.plausible.lo, f * p.plausible.hi),
          std::max(f * p.plausible.lo, f * p.plausible.hi)};
}

}  // namespace quadsun::diagnosis
