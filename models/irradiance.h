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
// Angular response (switch angular_response): a smooth transmission factor over the field
// multiplying every channel's optical signal (vignetting by the pinhole wall, a cover's
// transmission against incidence, a slightly tilted mask):
//   U_i <- T U_i,   T = 1 + sum_{1 <= i+j <= 3} c_ij tan^i(alpha_x) tan^j(alpha_y)
// with tan(alpha_x) = sx/sz, tan(alpha_y) = sy/sz; `coefficients` lists c_ij by degree, then by
// falling power of tan(alpha_x): [c10, c01, c20, c11, c02, c30, c21, c12, c03] (a shorter list is
// padded with zeros: 2 entries are a tilt, 5 a quadratic).
// Stray light (switch stray_light): a diffuse pedestal [V] common to all four channels (albedo,
// internal reflections), added after the channel gains (the recordings' chain order), constant or
// following the orbit:
//   p(t) = pedestal_V + sum_k (cos_V[k] cos(2 pi (k+1) t / period_s) +
//                              sin_V[k] sin(2 pi (k+1) t / period_s))
// t the sample's time (models/conditions.h), period_s the orbit period. No harmonics: constant.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "models/spot_role.h"

namespace quadsun {

struct CosineParams {  // switch cosine: projected-area factor of the aperture
  static constexpr const char* kName = "cosine";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  bool enabled = true;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
  }
};

struct AngularResponseParams {  // switch angular_response
  static constexpr const char* kName = "angular_response";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  static constexpr int kMaxCoefficients = 9;  // up to the third order
  bool enabled = false;
  std::vector<double> coefficients;  // c_ij as above, at most 9
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("coefficients", coefficients, "");
  }
  // T at tan(alpha_x) = u, tan(alpha_y) = w.
  double Factor(double u, double w) const {
    if (!enabled) return 1.0;
    const double m[kMaxCoefficients] = {u,         w,         u * u,     u * w,    w * w,
                                        u * u * u, u * u * w, u * w * w, w * w * w};
    double T = 1;
    for (size_t k = 0; k < coefficients.size() && k < kMaxCoefficients; ++k)
      T += coefficients[k] * m[k];
    return T;
  }
};

struct StrayLightParams {  // switch stray_light
  static constexpr const char* kName = "stray_light";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  static constexpr int kMaxHarmonics = 8;
  bool enabled = false;
  double pedestal_V = 0.0;           // common to all channels
  double period_s = 5400.0;          // orbit period of the harmonics, > 0
  std::vector<double> cos_V, sin_V;  // harmonic amplitudes [V], at most 8 each
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("pedestal_V", pedestal_V, "V");
    v("period_s", period_s, "s");
    v("cos_V", cos_V, "V");
    v("sin_V", sin_V, "V");
  }
  double At(double t_s) const {
    double p = pedestal_V;
    const double w = 2 * std::numbers::pi * t_s / period_s;
    for (size_t k = 0; k < cos_V.size(); ++k) p += cos_V[k] * std::cos((k + 1) * w);
    for (size_t k = 0; k < sin_V.size(); ++k) p += sin_V[k] * std::sin((k + 1) * w);
    return p;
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
  AngularResponseParams angular_response;
  StrayLightParams stray_light;

  std::string Validate() const;
  // Effective G at the configured sun distance, for a pinhole of area hole_area_mm2.
  double EffectiveG_V(double hole_area_mm2) const;
};

}  // namespace quadsun
