// The concealed-effect generator (quadsun conceal) and the planted truth, from the library rows.
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/model/library.h"
#include "sim/io/errors.h"

namespace quadsun {

Scenario ConcealEffects(const Scenario& nominal, const std::vector<std::string>& effects) {
  Scenario t = nominal;
  t.name = nominal.name + "_concealed";
  for (const std::string& name : effects) {
    const diagnosis::Candidate* e = diagnosis::FindCandidate(name);
    if (!e) throw InputError("--effect: unknown effect '" + name + "'");
    if (InNominal(*e, nominal.sensor))
      throw InputError("--effect " + name + ": already switched on in the nominal model " +
                       nominal.source + "; nothing to conceal");
    Plant(*e, t.sensor);
  }
  const std::string m = t.sensor.Validate();
  if (!m.empty()) throw InputError("concealed model invalid: " + m);
  return t;
}

std::vector<FittedParameter> PlantedParameters(const Scenario& truth, const std::string& effect) {
  const diagnosis::Candidate* e = diagnosis::FindCandidate(effect);
  if (!e) throw InputError("unknown effect '" + effect + "'");
  std::vector<double> v(e->params.size());
  if (!v.empty()) Read(*e, truth.sensor, v.data());
  std::vector<FittedParameter> out;
  for (size_t j = 0; j < v.size(); ++j) out.push_back({e->params[j].key, v[j], 0});
  if (e->dependent_key) out.push_back({e->dependent_key, DependentValue(*e, v.data()), 0});
  return out;
}

}  // namespace quadsun
