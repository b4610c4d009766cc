#pragma once
// Irradiance: the spot's areas -> ideal element signals [V] before the electronics.
//
//   U_i = G_eff * <cos(theta) * area_i> / A_hole          (switch cosine on)
//   U_i = G_eff * <area_i> / A_hole                        (switch cosine off)
//   G_eff = G / au^2
// <.> is the solar-disc average of models/optics.h; A_hole the pinhole area, so a spot fully on one
// element at normal incidence gives U = G. G is the full-spot signal level at normal incidence and
// 1 AU, given directly (G_V) or derived (derive_G = true) from the solar constant:
//   G = S0 [W/m^2] * A_hole [m^2] * responsivity [A/W] * transimpedance [Ohm].
// Stray light (switch stray_light): a diffuse pedestal [V] common to all four channels (albedo,
// internal reflections), added after the channel gains (the recordings' chain order).
#include <string>

namespace quadsun {

struct CosineParams {  // switch cosine: projected-area factor of the aperture
  static constexpr const char* kName = "cosine";
  bool enabled = true;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
  }
};

struct StrayLightParams {  // switch stray_light
  static constexpr const char* kName = "stray_light";
  bool enabled = false;
  double pedestal_V = 0.0;  // common to all channels
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("pedestal_V", pedestal_V, "V");
  }
};

struct IrradianceParams {
  double G_V = 2.0;       // full-spot signal at normal incidence, 1 AU [V]
  bool derive_G = false;  // true: G from the photometric chain below
  double solar_constant_W_m2 = 1361.0;
  double responsivity_A_W = 0.5;    // Si PIN near the solar-weighted mean
  double transimpedance_ohm = 1e4;  // front-end gain
  double sun_distance_au = 1.0;
  CosineParams cosine;
  StrayLightParams stray_light;

  std::string Validate() const;
  // Effective G at the configured sun distance, for a pinhole of area hole_area_mm2.
  double EffectiveG_V(double hole_area_mm2) const;
};

}  // namespace quadsun
