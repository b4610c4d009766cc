#include "models/sensor_model.h"

#include <algorithm>
#include <cmath>

#include "geometry/disc_area_batch.h"
#include "models/effects.h"
#include "models/random.h"

namespace quadsun {

std::string SensorConfig::Validate() const {
  std::string m = layout.Validate();
  if (m.empty()) m = optics.Validate(layout);
  if (m.empty()) m = irradiance.Validate();
  if (m.empty()) m = electronics.Validate();
  return m;
}

namespace {

// The angular response's transmission T in direction s (models/irradiance.h).
double Transmission(const IrradianceParams& p, const Eigen::Vector3d& s) {
  return p.angular_response.Factor(s.x() / s.z(), s.y() / s.z());
}

}  // namespace

Channels IdealSignals(const SensorConfig& cfg, const Eigen::Vector3d& s, SpotPieces* pieces) {
  const OpticsResult o = EvaluateOptics(cfg.optics, cfg.layout, s);
  const SpotPieces& a = cfg.irradiance.cosine.enabled ? o.pieces_cos : o.pieces;
  const double scale = cfg.irradiance.EffectiveG_V(o.hole_area_mm2) / o.hole_area_mm2 *
                       Transmission(cfg.irradiance, s);
  Channels U;
  for (int i = 0; i < 4; ++i) U[i] = scale * a.Element(i);
  if (pieces) *pieces = o.pieces;
  return U;
}

namespace {

bool ValidSun(const Eigen::Vector3d& s) {
  return s.allFinite() && s.z() > 0 && std::abs(s.norm() - 1) < kUnitNormTol;
}

// A round pinhole whose spot no switch reshapes (models/spot_role.h): the case the batch area
// kernel serves, decided from the effect table.
bool PlainDisc(const SensorConfig& cfg) {
  bool plain = cfg.optics.pinhole.shape == PinholeShape::kRound;
  ForEachEffect(cfg, [&](const auto& p) {
    using P = std::decay_t<decltype(p)>;
    if constexpr (P::kSpotRole == SpotRole::kShapesSpot) plain = plain && !p.ShapesSpot();
  });
  return plain;
}

// A plain disc's signal per mm^2 of spot in direction s: g = G_eff / A_hole, times the cosine
// factor and the transmission.
double PlainFactor(const SensorConfig& cfg, double g, const Eigen::Vector3d& s) {
  return g * (cfg.irradiance.cosine.enabled ? s.z() : 1.0) * Transmission(cfg.irradiance, s);
}

// A plain disc's spot centres and piece areas for m directions through the batch kernel (a
// direction not valid, valid[k] false, at the origin; valid nullptr: all valid).
void PlainDiscAreas(const SensorConfig& cfg, const Eigen::Vector3d* sun, const bool* valid,
                    size_t m, double* cx, double* cy, double* areas) {
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Vector2d c =
        !valid || valid[k] ? SpotCentre_D(cfg.optics, sun[k]) : Eigen::Vector2d(0, 0);
    cx[k] = c.x();
    cy[k] = c.y();
  }
  DiscPiecesBatch(m, cx, cy, 0.5 * cfg.optics.pinhole.diameter_mm, cfg.layout, areas);
}

// The electronics' inputs of a sample: its conditions and its sun direction.
SampleInputs Inputs(const Eigen::Vector3d& s, const Conditions& at) {
  return {at, s.x() / s.z(), s.y() / s.z()};
}

void Finish(const SensorConfig& cfg, const double* normals4, const Eigen::Vector3d& s,
            const Conditions& at, Sample& out) {
  for (int i = 0; i < 4; ++i) out.lit_elements += out.pieces.Element(i) > 0 ? 1 : 0;
  if (out.lit_elements == 0) out.status |= kStatusSpotOff;
  if (out.lit_elements < 3) out.status |= kStatusCoarse;
  const ElectronicsOutput e = RunElectronics(
      cfg.electronics, out.ideal_V, Pedestal_V(cfg.irradiance, at.t_s), normals4, Inputs(s, at));
  out.volts = e.volts;
  out.counts = e.counts;
  if (e.saturated) out.status |= kStatusSaturated;
  if (e.adc_clipped) out.status |= kStatusAdcClipped;
}

}  // namespace

void SimulateMany(const SensorConfig& cfg, const Eigen::Vector3d* sun, size_t n, uint64_t seed,
                  uint64_t index0, Sample* out, const Conditions* cond) {
  const Conditions default_conditions;
  constexpr size_t kChunk = 64;
  double normals[4 * kChunk], cx[kChunk], cy[kChunk], areas[kNumPieces * kChunk];
  const bool noise = cfg.electronics.noise.enabled, plain = PlainDisc(cfg);
  const double hole = cfg.optics.HoleArea_mm2();
  const double scale = cfg.irradiance.EffectiveG_V(hole) / hole;
  for (size_t c0 = 0; c0 < n; c0 += kChunk) {
    const size_t m = std::min(kChunk, n - c0);
    if (noise) CounterNormals(seed, index0 + c0, m, normals);
    bool valid[kChunk];
    for (size_t k = 0; k < m; ++k) valid[k] = ValidSun(sun[c0 + k]);
    if (plain) PlainDiscAreas(cfg, sun + c0, valid, m, cx, cy, areas);
    for (size_t k = 0; k < m; ++k) {
      Sample& o = out[c0 + k];
      o = Sample{};
      const Eigen::Vector3d& s = sun[c0 + k];
      if (!valid[k]) {
        o.status = kStatusInvalidSun;
        for (double& v : o.volts) v = std::nan("");
        continue;
      }
      o.cos_theta = s.z();
      if (plain) {
        std::copy(areas + k * kNumPieces, areas + (k + 1) * kNumPieces, o.pieces.area_mm2.begin());
        const double f = PlainFactor(cfg, scale, s);
        for (int i = 0; i < 4; ++i) o.ideal_V[i] = f * o.pieces.Element(i);
        o.spot_centre_D_mm = Eigen::Vector2d(cx[k], cy[k]);
      } else {
        o.ideal_V = IdealSignals(cfg, s, &o.pieces);
        o.spot_centre_D_mm = SpotCentre_D(cfg.optics, s);
      }
      Finish(cfg, noise ? normals + 4 * k : nullptr, s, cond ? cond[c0 + k] : default_conditions,
             o);
    }
  }
}

Channels NoiselessSignals(const SensorConfig& cfg, const Eigen::Vector3d& s, double scale,
                          const Conditions& at) {
  Channels U = IdealSignals(cfg, s);
  for (double& u : U) u *= scale;
  Channels V;
  ApplyNoiseless(cfg.electronics, U, Pedestal_V(cfg.irradiance, at.t_s), V, Inputs(s, at));
  return V;
}

void NoiselessSignalsMany(const SensorConfig& cfg, const Eigen::Vector3d* sun, const double* scale,
                          const Conditions* at, size_t n, Channels* out) {
  if (!PlainDisc(cfg)) {
    for (size_t k = 0; k < n; ++k) out[k] = NoiselessSignals(cfg, sun[k], scale[k], at[k]);
    return;
  }
  constexpr size_t kChunk = 64;
  double cx[kChunk], cy[kChunk], areas[kNumPieces * kChunk];
  const double hole = cfg.optics.HoleArea_mm2();
  const double g = cfg.irradiance.EffectiveG_V(hole) / hole;
  for (size_t c0 = 0; c0 < n; c0 += kChunk) {
    const size_t m = std::min(kChunk, n - c0);
    PlainDiscAreas(cfg, sun + c0, nullptr, m, cx, cy, areas);
    for (size_t k = 0; k < m; ++k) {
      const Eigen::Vector3d& s = sun[c0 + k];
      SpotPieces pieces;
      std::copy(areas + k * kNumPieces, areas + (k + 1) * kNumPieces, pieces.area_mm2.begin());
      const double f = PlainFactor(cfg, g, s) * scale[c0 + k];
      Channels U;
      for (int i = 0; i < 4; ++i) U[i] = f * pieces.Element(i);
      const Conditions& a = at[c0 + k];
      ApplyNoiseless(cfg.electronics, U, Pedestal_V(cfg.irradiance, a.t_s), out[c0 + k],
                     Inputs(s, a));
    }
  }
}

Sample Simulate(const SensorConfig& cfg, const Eigen::Vector3d& s, uint64_t seed, uint64_t index,
                const Conditions& at) {
  Sample out;
  SimulateMany(cfg, &s, 1, seed, index, &out, &at);
  return out;
}

}  // namespace quadsun
