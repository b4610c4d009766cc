#include "models/detector.h"

#include <cmath>
#include <complex>
#include <sstream>

namespace quadsun {

const char* DetectorFamilyName(DetectorFamily f) {
  switch (f) {
    case DetectorFamily::kPsdDuoLateral:
      return "psd_duolateral";
    case DetectorFamily::kPsdTetraLateral:
      return "psd_tetralateral";
    case DetectorFamily::kPsdPinCushion:
      return "psd_pincushion";
    case DetectorFamily::kQuadrant:
      break;
  }
  return "quadrant";
}

bool ParseDetectorFamily(const std::string& name, DetectorFamily& out) {
  for (DetectorFamily f : {DetectorFamily::kQuadrant, DetectorFamily::kPsdDuoLateral,
                           DetectorFamily::kPsdTetraLateral, DetectorFamily::kPsdPinCushion})
    if (name == DetectorFamilyName(f)) {
      out = f;
      return true;
    }
  return false;
}

std::string DetectorParams::Validate() const {
  if (!IsPsd(family)) return "";
  const PsdParams& p = psd;
  std::ostringstream m;
  if (!(std::isfinite(p.active_size_mm) && p.active_size_mm > 0 && p.active_size_mm <= 100))
    m << "sensor.psd.active_size_mm must be in (0, 100] mm (got " << p.active_size_mm << ")";
  else if (!(std::isfinite(p.resistance_length_mm) &&
             p.resistance_length_mm >= 0.25 * p.active_size_mm &&
             p.resistance_length_mm <= 4 * p.active_size_mm))
    m << "sensor.psd.resistance_length_mm must be within 0.25-4 x sensor.psd.active_size_mm (got "
      << p.resistance_length_mm << " for an active side of " << p.active_size_mm << ")";
  else if (!(std::isfinite(p.distortion_a) && std::abs(p.distortion_a) <= 0.5))
    m << "sensor.psd.distortion_a must be in [-0.5, 0.5] (got " << p.distortion_a << ")";
  else if (!(std::isfinite(p.distortion_b) && std::abs(p.distortion_b) <= 0.5))
    m << "sensor.psd.distortion_b must be in [-0.5, 0.5] (got " << p.distortion_b << ")";
  return m.str();
}

std::array<double, 4> PsdElectrodeAreas(const DetectorParams& d, double cx, double cy, double r,
                                        double* inside) {
  const PsdParams& p = d.psd;
  const double h = 0.5 * p.active_size_mm;
  const DiscMoments m = DiscRectMoments(cx, cy, r, {-h, h, -h, h});
  if (inside) *inside = m.area;
  if (!(m.area > 0)) return {0, 0, 0, 0};
  const double L = p.resistance_length_mm, S = m.area;
  std::complex<double> z(2 * m.CentroidX() / L, 2 * m.CentroidY() / L);
  if (p.distortion_a != 0 || p.distortion_b != 0) {
    const std::complex<double> zb = std::conj(z);
    z += p.distortion_a * zb * zb * zb + p.distortion_b * z * z * z * z * z;
  }
  const double xi = z.real(), eta = z.imag();
  switch (d.family) {
    case DetectorFamily::kPsdDuoLateral:
      return {0.5 * S * (1 - xi), 0.5 * S * (1 + xi), 0.5 * S * (1 - eta), 0.5 * S * (1 + eta)};
    case DetectorFamily::kPsdTetraLateral:
      return {0.25 * S * (1 - xi), 0.25 * S * (1 + xi), 0.25 * S * (1 - eta), 0.25 * S * (1 + eta)};
    case DetectorFamily::kPsdPinCushion: {
      const double q = xi * eta + 4 * m.CovXY() / (L * L);
      auto corner = [&](double sx, double sy) {
        return 0.25 * S * (1 + sx * xi + sy * eta + sx * sy * q);
      };
      return {corner(-1, 1), corner(1, 1), corner(1, -1), corner(-1, -1)};  // A, B, C, D
    }
    case DetectorFamily::kQuadrant:
      break;
  }
  return {0, 0, 0, 0};
}

}  // namespace quadsun
