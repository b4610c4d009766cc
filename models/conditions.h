#pragma once
// The conditions of one sample besides the sun direction: its time (for time laws such as the orbit
// stray light) and the detector temperature (for the temperature effects). They come with the
// attitude set (sim/pipeline/attitudes.h: a recording's t and temp_C columns, or the scenario's
// [temperature] law) and are passed through the forward model with the sun vector.
// `rate_V_s` is only read by the empirical effect's rate term (models/empirical.h): the sweep fills
// it from the time series.
#include <array>

namespace quadsun {

using Channels = std::array<double, 4>;  // A, B, C, D: one value per channel

inline constexpr double kDefaultTemperature_C = 25.0;

struct Conditions {
  double t_s = 0;                      // time [s]
  double T_C = kDefaultTemperature_C;  // detector temperature [deg C]
  Channels rate_V_s{};                 // dV/dt of the noiseless signals [V/s] (see above)
};

// What the electronics read of a sample besides its signals: its conditions and the sun direction
// as (tan alpha_x, tan alpha_y) = (s_x / s_z, s_y / s_z) (the empirical effect's direction term).
struct SampleInputs {
  Conditions at;
  double tan_x = 0, tan_y = 0;
};

}  // namespace quadsun
