#include "models/processing/saturation_compensation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace quadsun {

std::string SaturationCompensationParams::Validate() const {
  std::ostringstream m;
  if (!enabled) return "";
  if (!(U_max_V > 0 && std::isfinite(U_max_V)))
    m << "saturation.U_max_V must be finite and > 0 (got " << U_max_V << ")";
  else if (!(U_sat_V > 0 && std::isfinite(U_sat_V)))
    m << "saturation.U_sat_V must be finite and > 0 (got " << U_sat_V << ")";
  else if (!(k >= 0 && k < 1))
    m << "saturation.k must be in [0, 1) (got " << k << ")";
  return m.str();
}

CompensationResult CompensateSaturation(const SaturationCompensationParams& p, const Channels& s) {
  CompensationResult r;
  r.signals = s;
  if (!p.enabled) return r;
  int lit = 0;
  for (int i = 0; i < 4; ++i) {
    lit += s[i] > p.lit_threshold_V;
    if (s[i] >= p.U_sat_V) {
      ++r.saturated;
      r.saturated_channel = i;
    }
  }
  if (r.saturated == 0) return r;
  if (r.saturated > 1 || lit < 3) {
    r.assumptions_fail = true;
    r.saturated_channel = r.saturated > 1 ? -1 : r.saturated_channel;
    return r;
  }
  const double sum = s[0] + s[1] + s[2] + s[3];
  const double lost = std::max(0.0, p.U_max_V - sum);  // U_max - U_ABCD, eq. (21)
  const int b = r.saturated_channel;
  const double leak = p.k * lost / (2 * (1 - p.k));
  r.signals[(b + 3) % 4] -= leak;    // eq. (24)
  r.signals[(b + 1) % 4] -= leak;    // eq. (25)
  r.signals[b] += lost / (1 - p.k);  // eq. (26)
  r.applied = true;
  return r;
}

}  // namespace quadsun
