#pragma once
// The conditions of one sample besides the sun direction: its time (for time laws such as the orbit
// stray light) and the detector temperature (for the temperature effects). They come with the
// attitude set (sim/attitudes.h: a recording's t and temp_C columns, or the scenario's
// [temperature] law) and are passed through the forward model with the sun vector.
namespace quadsun {

inline constexpr double kDefaultTemperature_C = 25.0;

struct Conditions {
  double t_s = 0;                      // time [s]
  double T_C = kDefaultTemperature_C;  // detector temperature [deg C]
};

}  // namespace quadsun
