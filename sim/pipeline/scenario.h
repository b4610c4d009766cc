#pragma once
// A scenario is the whole experiment: sensor (with every effect switch), attitude set, seed.
// Loaded from TOML (scenarios/*.toml); unknown keys are errors naming file, line and key; any key
// can be overridden with --set dotted.key=value; the resolved scenario (defaults written out) is
// stored in every output file so any result can be re-run from the file alone.
#include <cstdint>
#include <string>
#include <vector>

#include "models/sensor_model.h"
#include "sim/pipeline/attitudes.h"

namespace quadsun {

struct Scenario {
  std::string name = "unnamed";
  SensorConfig sensor;
  AttitudeSpec attitudes;
  uint64_t seed = 1;
  std::string source;  // file it was loaded from
};

// Loads, applies overrides, validates. Throws InputError ("file:line: ...") on any problem.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
// The same from TOML text in memory (e.g. ScenarioToToml's); `name` stands for the file in
// messages; a relative attitude file path is taken as it is (relative to the working directory, as
// the resolved dump writes it).
Scenario ParseScenario(const std::string& text, const std::string& name,
                       const std::vector<std::string>& overrides = {});
// The resolved scenario as TOML text (every key, defaults included); LoadScenario reads it back.
std::string ScenarioToToml(const Scenario& s);

}  // namespace quadsun
