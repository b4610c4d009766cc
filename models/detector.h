#pragma once
// The detector family under the pinhole: the quadrant photodiode (geometry/detector_layout.h, the
// paper's S4349) or a position-sensitive detector (PSD). Sources: Hamamatsu, "PSD (position
// sensitive detector)" technical information; S5990-01 / S5991-01 (pin-cushion), S1880, S2044
// datasheets.
//
// A PSD is a resistive sheet on a photodiode: the photocurrent divides among its electrodes in
// inverse proportion to the distance, so its outputs give the centroid of the light that falls on
// the active area (a square of side `active_size_mm` centred on the detector frame's origin).
// With S, (x̄, ȳ) and σ_xy the area, centroid and xy covariance of the spot inside it
// (geometry/disc_moments.h) and ξ = 2 x̄ / L, η = 2 ȳ / L (L = resistance_length_mm), distorted
// as the four-fold symmetric series of z = ξ + iη
//   F(z) = z + a z̄³ + b z⁵                                   (a = distortion_a, b = distortion_b)
// the electrodes collect, per unit of the quadrant's signal per mm² (U = g S_i),
//   duo-lateral (X on one layer, Y on the other; each layer collects all of S):
//     A = X1 = S/2 (1 - ξ'),  B = X2 = S/2 (1 + ξ'),  C = Y1 = S/2 (1 - η'),  D = Y2 = S/2 (1 + η')
//     and (X2 - X1)/(X1 + X2) = ξ' = 2x/L (exactly the centroid when a = b = 0)
//   tetra-lateral (four edge electrodes on one layer, sharing S):
//     A = X1 = S/4 (1 - ξ'),  B = X2 = S/4 (1 + ξ'),  C = Y1 = S/4 (1 - η'),  D = Y2 = S/4 (1 + η')
//     (the same formulas; the corner distortion of a real device is its a, b)
//   pin-cushion (anodes at the corners, in the quadrant's places A -x+y, B +x+y, C +x-y, D -x-y):
//     corner (s_x, s_y): S/4 (1 + s_x ξ' + s_y η' + s_x s_y (ξ'η' + 4 σ_xy / L²))
//     so that the quadrant's ratios (models/processing/ratios.h, eq. 1-2) are its position formula:
//     x = [(B + C) - (A + D)] / Σ · L/2,  y = [(A + B) - (C + D)] / Σ · L/2.
// The electrical chain after the electrodes is the quadrant's (models/electronics.h): per-channel
// gains, offsets, noise, saturation and the ADC apply to the four electrode signals.
// Limits: the spot must be a plain disc (a round pinhole no effect reshapes: the moments are the
// disc's closed form); shot, Johnson and dark-current noise are the electronics' white noise.
#include <array>
#include <string>

#include "geometry/disc_moments.h"

namespace quadsun {

enum class DetectorFamily { kQuadrant, kPsdDuoLateral, kPsdTetraLateral, kPsdPinCushion };
// "quadrant", "psd_duolateral", "psd_tetralateral", "psd_pincushion".
const char* DetectorFamilyName(DetectorFamily f);
// False for an unknown name.
bool ParseDetectorFamily(const std::string& name, DetectorFamily& out);
inline bool IsPsd(DetectorFamily f) { return f != DetectorFamily::kQuadrant; }

struct PsdParams {              // [sensor.psd]
  double active_size_mm = 4.0;  // side of the square active area (S5990-01: 4 mm)
  // L: the position formula's length (S5990-01: 4.5 mm; a device's is at least its side). Any L
  // within 0.25-4 x the side is accepted: from angles only h / L is identifiable, so a fit at the
  // nominal height may put L below the side.
  double resistance_length_mm = 4.5;
  double distortion_a = 0, distortion_b = 0;  // F(z) = z + a z̄³ + b z⁵
  template <class V>
  void Fields(V&& v) {
    v("active_size_mm", active_size_mm, "mm");
    v("resistance_length_mm", resistance_length_mm, "mm");
    v("distortion_a", distortion_a, "");
    v("distortion_b", distortion_b, "");
  }
  bool operator==(const PsdParams&) const = default;
};

struct DetectorParams {
  DetectorFamily family = DetectorFamily::kQuadrant;
  PsdParams psd;  // used when family is a PSD
  // Empty when valid, else the violated constraint ("sensor.psd.<key> ...").
  std::string Validate() const;
  bool operator==(const DetectorParams&) const = default;
};

// The four electrode "areas" [mm²] of a disc spot of radius r centred at (cx, cy) on the PSD
// (the formulas above, S the area inside the active square); U_i = g · result_i as for the
// quadrant's element areas. `inside` (optional): S.
std::array<double, 4> PsdElectrodeAreas(const DetectorParams& d, double cx, double cy, double r,
                                        double* inside = nullptr);

// The position formula's ratios of a PSD's four outputs (x0, y0 in units of L/2): the
// quadrant's eq. 1-2 for the pin-cushion, (B - A)/(A + B) and (D - C)/(C + D) for the lateral
// types.
enum class RatioFormula { kQuadrant, kLateral };
inline RatioFormula RatioFormulaOf(DetectorFamily f) {
  return f == DetectorFamily::kPsdDuoLateral || f == DetectorFamily::kPsdTetraLateral
             ? RatioFormula::kLateral
             : RatioFormula::kQuadrant;
}

}  // namespace quadsun
