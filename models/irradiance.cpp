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
  }
  return m.str();
}

double IrradianceParams::EffectiveG_V(double hole_area_mm2) const {
  const double g =
      derive_G ? solar_constant_W_m2 * hole_area_mm2 * 1e-6 * responsivity_A_W * transimpedance_ohm
               : G_V;
  return g / (sun_distance_au * sun_distance_au);
}

}  // namespace quadsun
