#pragma once
// What the diagnosis tests share: a scenario's recording as simulate would write it, and the checks
// that a planted effect came back (within 3 reported sigma or 10 % of the planted value) and that
// the final model fits to the noise.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/diagnosis/diagnosis.h"
#include "sim/pipeline/sweep.h"

namespace quadsun::testing_diagnosis {

inline Recording Record(const Scenario& truth) {
  const AttitudeSet set = GenerateAttitudes(truth.attitudes);
  return AsRecording(set, RunSweep(truth.sensor, set, truth.seed, 0, false),
                     truth.name + " (simulated)");
}

// The truth's recording diagnosed without attitude (truthless mode; the sun vectors the fit would
// ignore are set to +z, as telemetry without attitude has none).
inline Diagnosis DiagnoseWithoutAttitude(const Scenario& nominal, const Scenario& truth) {
  Recording rec = Record(truth);
  for (auto& s : rec.sun) s = Eigen::Vector3d(0, 0, 1);
  DiagnosisOptions opt;
  opt.truthless = true;
  return Diagnose(nominal, rec, opt);
}

// |fitted - planted| within 3 reported sigma or 10 % of the planted value.
inline void ExpectRecovered(const AddedEffect& e, const Scenario& truth) {
  const std::vector<FittedParameter> planted = PlantedParameters(truth, e.name);
  ASSERT_EQ(planted.size(), e.params.size()) << e.name;
  for (size_t j = 0; j < planted.size(); ++j) {
    const double err = std::abs(e.params[j].value - planted[j].value);
    EXPECT_TRUE(err <= 3 * e.params[j].sigma || err <= 0.1 * std::abs(planted[j].value))
        << e.name << "." << planted[j].key << ": fitted " << e.params[j].value << " +- "
        << e.params[j].sigma << ", planted " << planted[j].value;
  }
}

// The outside recording dev_saturation's verdict (with or without attitude): saturation then
// crosstalk and nothing else, both recovered against the folder's truth.toml.
inline void ExpectSaturationThenCrosstalk(const Diagnosis& d, const std::string& dir) {
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  EXPECT_EQ(d.effects[1].name, "crosstalk");
  const Scenario truth = LoadScenario(dir + "truth.toml");
  ExpectRecovered(d.effects[0], truth);
  ExpectRecovered(d.effects[1], truth);
}

// The final model at the noise: chi^2/dof < 1.1 and RMS < 1.1 sigma.
inline void ExpectNoiseLevel(const Diagnosis& d) {
  EXPECT_LT(d.final.chi2_dof, 1.1) << d.verdict;
  EXPECT_LT(d.final.rms_V, 1.1 * d.noise_sigma_V) << d.verdict;
}

}  // namespace quadsun::testing_diagnosis
