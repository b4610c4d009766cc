#pragma once
// The last stages of the diagnosis (docs/diagnosis.md, "The pipeline"): the angle accuracy, the
// fit-to-noise test and the verdict in words. Each reads the search's result and writes only the
// fields it names; none calls back into the search.
#include <string>
#include <vector>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

// Mean angle errors of the poly algorithm calibrated on the noise-free signals of the nominal
// (`nominal_model`) and the fitted model at the recording's own sun vectors, applied to the
// recording (d.y) and to each model's signals; with `empirical_model` (the fitted model with the
// signatures as its empirical effect) the same for it. Truth mode only (accuracy.cpp).
AngleAccuracy ComputeAccuracy(const Data& d, const std::string& recording_path,
                              const SensorConfig& nominal_model, const SensorConfig& fitted_model,
                              const SensorConfig* empirical_model = nullptr);

// The final model fits to the noise: chi^2/dof within 1 + 5 sqrt(2/dof) + 0.05 and no region
// left (verdict.cpp).
bool FitsToNoise(const Diagnosis& out);

// The verdict in words (verdict.cpp), from the classification `c` of the scores (classify.h):
// moves the named effects that are not found to `partial`, sets the pattern (the signatures'
// texts, or the shape of the residual in `model`, the final model's values) and the verdict.
// `nominal`: what the candidates were tried under (the list of effects not tried without sun
// vectors).
struct Classification;
void Judge(const Data& d, const std::vector<Channels>& model, const DiagnosisOptions& opt,
           const SensorConfig& nominal, const Classification& c, Diagnosis& out);

}  // namespace quadsun::diagnosis
