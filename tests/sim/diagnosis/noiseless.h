#pragma once
// What the tests of the diagnosis' pieces share: a noise-free model with G given (no noise, no ADC,
// G not derived), as the fit's base model is, and a grid of its signals as the fit's data.
#include <cmath>

#include "models/sensor_model.h"
#include "sim/diagnosis/fit/problem.h"

namespace quadsun::testing_diagnosis {

inline SensorConfig NoiselessBase(double G) {
  SensorConfig c;
  c.irradiance.derive_G = false;
  c.irradiance.G_V = G;
  c.electronics.noise.enabled = false;
  c.electronics.adc.enabled = false;
  return c;
}

// The fit's data made by `truth` without noise at a (2 half + 1)^2 grid of directions, alpha_x and
// alpha_y at multiples of step_rad, every entry used.
inline diagnosis::Data GridData(const SensorConfig& truth, double sigma, int half,
                                double step_rad) {
  diagnosis::Data d;
  for (int i = -half; i <= half; ++i)
    for (int j = -half; j <= half; ++j) {
      const Eigen::Vector3d s =
          diagnosis::SunFromTan(std::tan(i * step_rad), std::tan(j * step_rad));
      d.sun.push_back(s);
      d.y.push_back(NoiselessSignals(truth, s));
      d.at.push_back({});
      for (int c = 0; c < 4; ++c) d.use.push_back(1);
    }
  d.M = d.use.size();
  d.sigma = sigma;
  return d;
}

}  // namespace quadsun::testing_diagnosis
