#pragma once
// The closed set of effect switches of the forward model, in chain order, and the scenario keys of
// every parameter. This is the one list: the scenario reader and writer (sim/pipeline/scenario.cpp), the
// diagnosis library (sim/diagnosis/model/library.cpp, by key), the concealed-effect generator and the
// closed-set test (tests/sim/effect_table_test.cpp) all walk it, so a new effect is one parameter
// struct with its equation and `Fields`, and one line below.
//
// Each parameter struct declares its fields once, in the manner of Drake's Serialize(Archive*):
//   static constexpr const char* kName = "<switch>";          // [effects.<switch>]
//   static constexpr SpotRole kSpotRole = SpotRole::k...;      // models/spot_role.h
//   template <class V> void Fields(V&& v) { v("key", member, "unit"); ... }
// with members of type bool, int, double, Channels (four values A, B, C, D), std::vector<double>
// (a list of at most a validator's length, e.g. harmonics) or std::string (e.g. a channel mapping).
//
// Chain order (models/sensor_model.h): optics (detector_offset, detector_rotation, refraction,
// mask_thickness, solar_disc) -> irradiance (cosine, angular_response, stray_light) -> electronics
// (gain_mismatch, gain_temperature, dark_offset, dark_temperature, saturation with crosstalk,
// inverted_output, channel_swap, empirical, noise, adc).
#include <cmath>
#include <cstdlib>
#include <string>
#include <type_traits>
#include <vector>

#include "models/sensor_model.h"

namespace quadsun {

// Calls f(params) for every effect switch of `c` (a SensorConfig, const or not), in chain order.
template <class Config, class F>
void ForEachEffect(Config& c, F&& f) {
  f(c.optics.detector_offset);
  f(c.optics.detector_rotation);
  f(c.optics.refraction);
  f(c.optics.mask_thickness);
  f(c.optics.solar_disc);
  f(c.irradiance.cosine);
  f(c.irradiance.angular_response);
  f(c.irradiance.stray_light);
  f(c.electronics.gain_mismatch);
  f(c.electronics.gain_temperature);
  f(c.electronics.dark_offset);
  f(c.electronics.dark_temperature);
  f(c.electronics.saturation);
  f(c.electronics.inverted_output);
  f(c.electronics.channel_swap);
  f(c.electronics.empirical);
  f(c.electronics.noise);
  f(c.electronics.adc);
}

// The sensor's design keys outside [effects] (the pinhole shape, a string, is read apart):
// f(section, key, member, unit).
template <class F>
void ForEachDesignField(SensorConfig& c, F&& f) {
  f("sensor", "element_size_mm", c.layout.element_size_mm, "mm");
  f("sensor", "gap_mm", c.layout.gap_mm, "mm");
  f("sensor", "pinhole_diameter_mm", c.optics.pinhole.diameter_mm, "mm");
  f("sensor", "height_mm", c.optics.pinhole.height_mm, "mm");
  f("irradiance", "G_V", c.irradiance.G_V, "V");
  f("irradiance", "derive_G", c.irradiance.derive_G, "");
  f("irradiance", "solar_constant_W_m2", c.irradiance.solar_constant_W_m2, "W/m^2");
  f("irradiance", "responsivity_A_W", c.irradiance.responsivity_A_W, "A/W");
  f("irradiance", "transimpedance_ohm", c.irradiance.transimpedance_ohm, "ohm");
  f("irradiance", "sun_distance_au", c.irradiance.sun_distance_au, "au");
}

// Every scenario key of the sensor with its member: f(dotted_key, member, unit), e.g.
// ("effects.detector_offset.dx_mm", dx_mm, "mm"). Design keys first, then effects in chain order.
template <class F>
void ForEachSensorField(SensorConfig& c, F&& f) {
  ForEachDesignField(c, [&](const char* section, const char* key, auto& m, const char* unit) {
    f(std::string(section) + "." + key, m, unit);
  });
  // The PSD's parameters ([sensor.psd], models/detector.h; read only for a PSD).
  c.detector.psd.Fields([&](const char* key, auto& m, const char* unit) {
    f(std::string("sensor.psd.") + key, m, unit);
  });
  ForEachEffect(c, [&](auto& p) {
    const std::string prefix = std::string("effects.") + std::decay_t<decltype(p)>::kName + ".";
    p.Fields([&](const char* key, auto& m, const char* unit) { f(prefix + key, m, unit); });
  });
}

// The names of the switches in chain order.
inline const std::vector<std::string>& EffectSwitchNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    SensorConfig c;
    ForEachEffect(c, [&](auto& p) { n.push_back(std::decay_t<decltype(p)>::kName); });
    return n;
  }();
  return names;
}

// A numeric scenario key of `c` ("sensor.height_mm", "effects.gain_mismatch.gains[2]",
// "effects.saturation.enabled" as 0/1, "effects.stray_light.cos_V[1]"): reads or writes it as a
// double. Returns false for a key that is not a numeric field of the table. An element of a list
// beyond its end reads as 0 and, written, lengthens the list with zeros (up to 64 elements).
bool GetSensorNumber(const SensorConfig& c, const std::string& key, double* value);
bool SetSensorNumber(SensorConfig& c, const std::string& key, double value);
// A text key ("effects.channel_swap.mapping", and "sensor.detector": the family's name, set only
// to a known family): false when it is not a text field of the table.
bool GetSensorText(const SensorConfig& c, const std::string& key, std::string* value);
bool SetSensorText(SensorConfig& c, const std::string& key, const std::string& value);

}  // namespace quadsun
