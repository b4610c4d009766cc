#include "models/sensor_model.h"

#include <cmath>

namespace quadsun {

std::string SensorConfig::Validate() const {
  std::string m = layout.Validate();
  if (m.empty()) m = optics.Validate(layout);
  if (m.empty()) m = irradiance.Validate();
  if (m.empty()) m = electronics.Validate();
  return m;
}

Channels IdealSignals(const SensorConfig& cfg, const Eigen::Vector3d& s, SpotPieces* pieces) {
  const OpticsResult o = EvaluateOptics(cfg.optics, cfg.layout, s);
  const SpotPieces& a = cfg.irradiance.cosine.enabled ? o.pieces_cos : o.pieces;
  const double scale = cfg.irradiance.EffectiveG_V(o.hole_area_mm2) / o.hole_area_mm2;
  Channels U;
  for (int i = 0; i < 4; ++i) U[i] = scale * a.Element(i);
  if (pieces) *pieces = o.pieces;
  return U;
}

Sample Simulate(const SensorConfig& cfg, const Eigen::Vector3d& s, uint64_t seed, uint64_t index) {
  Sample out;
  if (!(s.allFinite() && s.z() > 0 && std::abs(s.norm() - 1) < kUnitNormTol)) {
    out.status = kStatusInvalidSun;
    for (double& v : out.volts) v = std::nan("");
    return out;
  }
  out.cos_theta = s.z();
  out.ideal_V = IdealSignals(cfg, s, &out.pieces);
  out.spot_centre_D_mm = SpotCentre_D(cfg.optics, s);
  for (int i = 0; i < 4; ++i) out.lit_elements += out.pieces.Element(i) > 0 ? 1 : 0;
  if (out.lit_elements == 0) out.status |= kStatusSpotOff;
  if (out.lit_elements < 3) out.status |= kStatusCoarse;
  const double pedestal =
      cfg.irradiance.stray_light.enabled ? cfg.irradiance.stray_light.pedestal_V : 0.0;
  const ElectronicsOutput e = RunElectronics(cfg.electronics, out.ideal_V, pedestal, seed, index);
  out.volts = e.volts;
  out.counts = e.counts;
  if (e.saturated) out.status |= kStatusSaturated;
  if (e.adc_clipped) out.status |= kStatusAdcClipped;
  return out;
}

}  // namespace quadsun
