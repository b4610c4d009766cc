#pragma once
// Steps of the diagnosis that live in files of their own (sim/diagnosis/accuracy.cpp).
#include <functional>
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

// The honest verdict (sim/diagnosis/verdict.cpp): whether the final model explains the recording
// (fits to the noise, no region left, plausible effects), what the unexplained residual looks like
// (`model` the final model's values), and the verdict in words. Moves the effects to `partial`
// when the recording is not explained.
// `signatures` (may be empty) is called when the recording is not explained, for what is left
// modelled from the data (its texts then make the pattern). `nominal`: what the candidates were
// tried under (the list of effects not tried without sun vectors).
void Judge(const Data& d, const std::vector<Channels>& model, const DiagnosisOptions& opt,
           const SensorConfig& nominal, Diagnosis& out,
           const std::function<std::vector<SignatureFound>()>& signatures = {});

}  // namespace quadsun::diagnosis
