#pragma once
// Steps of the diagnosis that live in files of their own (sim/diagnosis/accuracy.cpp).
#include <string>
#include <vector>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/problem.h"
#include "sim/io/format.h"

namespace quadsun::diagnosis {

// The diagnosis' one number formatter for its words: `digits` significant digits.
inline std::string Fmt(double v, int digits = 3) { return FormatSignificant(v, digits); }

// Mean angle errors of the poly algorithm calibrated on the noise-free signals of the nominal
// (`nominal_model`) and the fitted model at the recording's own sun vectors, applied to the
// recording (d.y) and to each model's signals; with `empirical_model` (the fitted model with the
// signatures as its empirical effect) the same for it. Truth mode only.
AngleAccuracy ComputeAccuracy(const Data& d, const std::string& recording_path,
                              const SensorConfig& nominal_model, const SensorConfig& fitted_model,
                              const SensorConfig* empirical_model = nullptr);

// The final model fits to the noise: chi^2/dof within 1 + 5 sqrt(2/dof) + 0.05 and no region
// left (sim/diagnosis/verdict.cpp).
bool FitsToNoise(const Diagnosis& out);

// The verdict in words (sim/diagnosis/verdict.cpp), from the classification `c` of the scores
// (sim/diagnosis/classify.h): moves the named effects that are not found to `partial`, sets the
// pattern (the signatures' texts, or the shape of the residual in `model`, the final model's
// values) and the verdict. `nominal`: what the candidates were tried under (the list of effects
// not tried without sun vectors). Calls nothing of the search.
struct Classification;
void Judge(const Data& d, const std::vector<Channels>& model, const DiagnosisOptions& opt,
           const SensorConfig& nominal, const Classification& c, Diagnosis& out);

}  // namespace quadsun::diagnosis
