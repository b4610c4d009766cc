#include "models/processing/ratios.h"

#include <cmath>

namespace quadsun {

Ratios ComputeRatios(const Channels& s, RatioFormula f) {
  Ratios r;
  r.sum = s[0] + s[1] + s[2] + s[3];
  if (!(std::isfinite(r.sum) && r.sum > 0)) return r;
  if (f == RatioFormula::kLateral) {
    const double x = s[0] + s[1], y = s[2] + s[3];
    if (!(x > 0 && y > 0)) return r;
    r.x0 = (s[1] - s[0]) / x;
    r.y0 = (s[3] - s[2]) / y;
    r.valid = true;
    return r;
  }
  r.x0 = ((s[1] + s[2]) - (s[0] + s[3])) / r.sum;
  r.y0 = ((s[0] + s[1]) - (s[2] + s[3])) / r.sum;
  r.valid = true;
  return r;
}

Ratios GapCorrectedRatios(const Channels& s, const GapPieceAreas& a, double k_G) {
  const double S = s[0] + s[1] + s[2] + s[3];
  const double el = a.el[0] + a.el[1] + a.el[2] + a.el[3];
  Ratios r;
  if (!(std::isfinite(S) && S > 0 && el > 0 && k_G > 0)) return r;
  const double scale = S / (el * k_G);
  const double g_ab = a.gap[0] * scale, g_bc = a.gap[1] * scale, g_cd = a.gap[2] * scale,
               g_da = a.gap[3] * scale, g_c = a.gap[4] * scale;
  const double total = S + g_ab + g_bc + g_cd + g_da + g_c;
  r.sum = total;
  r.x0 = ((s[1] + s[2] + g_bc) - (s[0] + s[3] + g_da)) / total;
  r.y0 = ((s[0] + s[1] + g_ab) - (s[2] + s[3] + g_cd)) / total;
  r.valid = true;
  return r;
}

}  // namespace quadsun
