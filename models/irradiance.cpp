#include "models/irradiance.h"

#include <cmath>
#include <sstream>

namespace quadsun {

std::string IrradianceParams::Validate() const {
  std::ostringstream m;
  if (!derive_G && !(std::isfinite(G_V) && G_V > 0)) {
    m << "irradiance.G_V must be finite and > 0 (got " << G_V << ")";
  } else if (derive_G &&
             !(solar_constant_W_m2 > 0 && responsivity_A_W > 0 && transimpedance_ohm > 0)) {
    m << "irradiance.solar_constant_W_m2, responsivity_A_W and transimpedance_ohm must be > 0";
  } else if (!(std::isfinite(sun_distance_au) && sun_distance_au > 0.1 && sun_distance_au < 100)) {
    m << "irradiance.sun_distance_au must be in (0.1, 100) (got " << sun_distance_au << ")";
  } else if (stray_light.enabled && !std::isfinite(stray_light.pedestal_V)) {
    m << "effects.stray_light.pedestal_V must be finite";
  } else if (stray_light.enabled &&
             !(std::isfinite(stray_light.period_s) && stray_light.period_s > 0)) {
    m << "effects.stray_light.period_s must be finite and > 0 (got " << stray_light.period_s << ")";
  } else if (stray_light.enabled && (stray_light.cos_V.size() > StrayLightParams::kMaxHarmonics ||
                                     stray_light.sin_V.size() > StrayLightParams::kMaxHarmonics)) {
    m << "effects.stray_light.cos_V and sin_V must have at most " << StrayLightParams::kMaxHarmonics
      << " harmonics each";
  } else if (angular_response.enabled &&
             angular_response.coefficients.size() > AngularResponseParams::kMaxCoefficients) {
    m << "effects.angular_response.coefficients must have at most "
      << AngularResponseParams::kMaxCoefficients << " entries (third order), got "
      << angular_response.coefficients.size();
  }
  for (double v : stray_light.cos_V)
    if (m.str().empty() && stray_light.enabled && !std::isfinite(v))
      m << "effects.stray_light.cos_V must be finite";
  for (double v : stray_light.sin_V)
    if (m.str().empty() && stray_light.enabled && !std::isfinite(v))
      m << "effects.stray_light.sin_V must be finite";
  for (double v : angular_response.coefficients)
    if (m.str().empty() && angular_response.enabled && !std::isfinite(v))
      m << "effects.angular_response.coefficients must be finite";
  return m.str();
}

double IrradianceParams::EffectiveG_V(double hole_area_mm2) const {
  const double g =
      derive_G ? solar_constant_W_m2 * hole_area_mm2 * 1e-6 * responsivity_A_W * transimpedance_ohm
               : G_V;
  return g / (sun_distance_au * sun_distance_au);
}

}  // namespace quadsun
