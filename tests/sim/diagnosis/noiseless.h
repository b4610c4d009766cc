#pragma once
// What the tests of the diagnosis' pieces share: a noise-free model with G given (no noise, no ADC,
// G not derived), as the fit's base model is.
#include "models/sensor_model.h"

namespace quadsun::testing_diagnosis {

inline SensorConfig NoiselessBase(double G) {
  SensorConfig c;
  c.irradiance.derive_G = false;
  c.irradiance.G_V = G;
  c.electronics.noise.enabled = false;
  c.electronics.adc.enabled = false;
  return c;
}

}  // namespace quadsun::testing_diagnosis
