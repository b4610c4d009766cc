#pragma once
// Steps of the diagnosis that live in files of their own (sim/diagnosis/accuracy.cpp).
#include <string>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/problem.h"

namespace quadsun::diagnosis {

// Mean angle errors of the poly algorithm calibrated on the noise-free signals of the nominal
// (`nominal_model`) and the fitted model at the recording's own sun vectors, applied to the
// recording (d.y) and to each model's signals. Truth mode only.
AngleAccuracy ComputeAccuracy(const Data& d, const std::string& recording_path,
                              const SensorConfig& nominal_model, const SensorConfig& fitted_model);

}  // namespace quadsun::diagnosis
