#include "models/sensor_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "geometry/disc_area_batch.h"
#include "models/effects.h"
#include "models/random.h"

namespace quadsun {

namespace {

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

// A PSD's ten "pieces" of a disc spot: A..D its electrode areas, kOutside what falls off the
// active square, the gaps 0 (models/detector.h).
void PsdPieces(const SensorConfig& cfg, double cx, double cy, double r, double* pieces) {
  double inside = 0;
  const std::array<double, 4> e = PsdElectrodeAreas(cfg.detector, cx, cy, r, &inside);
  for (int i = 0; i < kNumPieces; ++i) pieces[i] = i < 4 ? e[i] : 0.0;
  pieces[static_cast<int>(Piece::kOutside)] = std::max(0.0, std::numbers::pi * r * r - inside);
}

}  // namespace

std::string SensorConfig::Validate() const {
  std::string m = layout.Validate();
  if (m.empty()) m = detector.Validate();
  if (m.empty() && IsPsd(detector.family) && !PlainDisc(*this))
    m = std::string("sensor.detector = \"") + DetectorFamilyName(detector.family) +
        "\" needs a round pinhole whose spot no effect reshapes (mask_thickness, solar_disc, a "
        "square pinhole): the PSD's moments are the disc's";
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

// A plain disc's signal per mm^2 of spot in direction s: g = G_eff / A_hole, times the cosine
// factor and the transmission.
double PlainFactor(const SensorConfig& cfg, double g, const Eigen::Vector3d& s) {
  return g * (cfg.irradiance.cosine.enabled ? s.z() : 1.0) * Transmission(cfg.irradiance, s);
}

}  // namespace

Channels IdealSignals(const SensorConfig& cfg, const Eigen::Vector3d& s, SpotPieces* pieces) {
  if (IsPsd(cfg.detector.family)) {  // a plain disc (SensorConfig::Validate)
    const Eigen::Vector2d c = DiscCentre_D(cfg.optics, s);
    SpotPieces p;
    PsdPieces(cfg, c.x(), c.y(), 0.5 * cfg.optics.pinhole.diameter_mm, p.area_mm2.data());
    const double hole = cfg.optics.HoleArea_mm2();
    const double g = PlainFactor(cfg, cfg.irradiance.EffectiveG_V(hole) / hole, s);
    Channels U;
    for (int i = 0; i < 4; ++i) U[i] = g * p.Element(i);
    if (pieces) *pieces = p;
    return U;
  }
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

// A plain disc's spot centres and piece areas for m directions through the batch kernel (a
// direction not valid, valid[k] false, at the origin; valid nullptr: all valid).
void PlainDiscAreas(const SensorConfig& cfg, const Eigen::Vector3d* sun, const bool* valid,
                    size_t m, double* cx, double* cy, double* areas) {
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Vector2d c =
        !valid || valid[k] ? DiscCentre_D(cfg.optics, sun[k]) : Eigen::Vector2d(0, 0);
    cx[k] = c.x();
    cy[k] = c.y();
  }
  const double r = 0.5 * cfg.optics.pinhole.diameter_mm;
  if (IsPsd(cfg.detector.family)) {
    for (size_t k = 0; k < m; ++k) PsdPieces(cfg, cx[k], cy[k], r, areas + k * kNumPieces);
    return;
  }
  DiscPiecesBatch(m, cx, cy, r, cfg.layout, areas);
}

// The electronics' inputs of a sample: its conditions and its sun direction.
SampleInputs Inputs(const Eigen::Vector3d& s, const Conditions& at) {
  return {at, s.x() / s.z(), s.y() / s.z()};
}

// The electronics block over n samples; the empirical stage's inputs (the only stage that reads
// more than the temperatures) built only when it is on: at[k] (nullptr: the default conditions),
// and default inputs for a direction not valid (valid nullptr: all valid).
void RunChain(const SensorConfig& cfg, size_t n, const double (&U)[4][kBlockPoints],
              const double* pedestal, const double* T_C, const Eigen::Vector3d* sun,
              const Conditions* at, const bool* valid, const double* normals, ElectronicsBlock& e,
              bool adc) {
  if (!cfg.electronics.empirical.enabled) {
    RunElectronicsBlock(cfg.electronics, n, U, pedestal, T_C, nullptr, normals, e, adc);
    return;
  }
  const Conditions default_conditions;
  SampleInputs in[kBlockPoints];
  for (size_t k = 0; k < n; ++k)
    in[k] = !valid || valid[k] ? Inputs(sun[k], at ? at[k] : default_conditions) : SampleInputs{};
  RunElectronicsBlock(cfg.electronics, n, U, pedestal, T_C, in, normals, e, adc);
}

}  // namespace

void SimulateBlock(const SensorConfig& cfg, const Eigen::Vector3d* sun, size_t n, uint64_t seed,
                   uint64_t index0, const Conditions* cond, SampleBlock& b) {
  constexpr size_t B = kBlockPoints;
  const Conditions default_conditions;
  b.n = n;
  double normals[4 * B], pedestal[B] = {}, T_C[B] = {};
  bool valid[B] = {};
  const bool noise = cfg.electronics.noise.enabled;
  if (noise) CounterNormals(seed, index0, n, normals);
  for (size_t k = 0; k < n; ++k) valid[k] = ValidSun(sun[k]);
  if (PlainDisc(cfg)) {
    PlainDiscAreas(cfg, sun, valid, n, b.spot_mm[0], b.spot_mm[1], b.areas_mm2);
    const double hole = cfg.optics.HoleArea_mm2();
    const double scale = cfg.irradiance.EffectiveG_V(hole) / hole;
    for (size_t k = 0; k < n; ++k) {
      const double f = valid[k] ? PlainFactor(cfg, scale, sun[k]) : 0.0;
      for (int i = 0; i < 4; ++i) b.ideal_V[i][k] = f * b.areas_mm2[k * kNumPieces + i];
    }
  } else {
    for (size_t k = 0; k < n; ++k) {
      SpotPieces pieces;
      Channels U{};
      Eigen::Vector2d c(0, 0);
      if (valid[k]) {
        U = IdealSignals(cfg, sun[k], &pieces);
        c = SpotCentre_D(cfg.optics, sun[k]);
      }
      std::copy(pieces.area_mm2.begin(), pieces.area_mm2.end(), b.areas_mm2 + k * kNumPieces);
      for (int i = 0; i < 4; ++i) b.ideal_V[i][k] = U[i];
      b.spot_mm[0][k] = c.x();
      b.spot_mm[1][k] = c.y();
    }
  }
  for (size_t k = 0; k < n; ++k) {
    const Conditions& at = cond ? cond[k] : default_conditions;
    T_C[k] = valid[k] ? at.T_C : kDefaultTemperature_C;
    pedestal[k] = Pedestal_V(cfg.irradiance, at.t_s);
    const double* a = b.areas_mm2 + k * kNumPieces;
    // Lit: more than kLitAreaFraction of the spot's area on the element, so that the rounding residue
    // (~1e-19 mm^2) of a closed form on an element the spot misses is not counted.
    double spot = 0;
    for (int i = 0; i < kNumPieces; ++i) spot += a[i];
    const double lit_area = kLitAreaFraction * spot;
    b.lit[k] = (a[0] > lit_area) + (a[1] > lit_area) + (a[2] > lit_area) + (a[3] > lit_area);
  }
  RunChain(cfg, n, b.ideal_V, pedestal, T_C, sun, cond, valid, noise ? normals : nullptr,
           b.electronics, /*adc=*/true);
  ElectronicsBlock& e = b.electronics;
  for (size_t k = 0; k < n; ++k) {
    if (!valid[k]) {  // nothing computed (Simulate's zero sample)
      b.status[k] = kStatusInvalidSun;
      b.lit[k] = 0;
      b.spot_mm[0][k] = b.spot_mm[1][k] = 0;
      std::fill(b.areas_mm2 + k * kNumPieces, b.areas_mm2 + (k + 1) * kNumPieces, 0.0);
      for (int i = 0; i < 4; ++i) {
        b.ideal_V[i][k] = 0;
        e.volts[i][k] = std::nan("");
        e.counts[i][k] = 0;
      }
      continue;
    }
    uint32_t st = kStatusOk;
    if (b.lit[k] == 0) st |= kStatusSpotOff;
    if (b.lit[k] < 3) st |= kStatusCoarse;
    if (e.saturated[k]) st |= kStatusSaturated;
    if (e.adc_clipped[k]) st |= kStatusAdcClipped;
    b.status[k] = st;
  }
}

void SimulateMany(const SensorConfig& cfg, const Eigen::Vector3d* sun, size_t n, uint64_t seed,
                  uint64_t index0, Sample* out, const Conditions* cond) {
  SampleBlock b;
  for (size_t c0 = 0; c0 < n; c0 += kBlockPoints) {
    const size_t m = std::min(kBlockPoints, n - c0);
    SimulateBlock(cfg, sun + c0, m, seed, index0 + c0, cond ? cond + c0 : nullptr, b);
    for (size_t k = 0; k < m; ++k) {
      Sample& o = out[c0 + k];
      o = Sample{};
      std::copy(b.areas_mm2 + k * kNumPieces, b.areas_mm2 + (k + 1) * kNumPieces,
                o.pieces.area_mm2.begin());
      for (int i = 0; i < 4; ++i) {
        o.ideal_V[i] = b.ideal_V[i][k];
        o.volts[i] = b.electronics.volts[i][k];
        o.counts[i] = b.electronics.counts[i][k];
      }
      o.spot_centre_D_mm = Eigen::Vector2d(b.spot_mm[0][k], b.spot_mm[1][k]);
      o.status = b.status[k];
      o.lit_elements = b.lit[k];
      o.cos_theta = b.status[k] & kStatusInvalidSun ? 0.0 : sun[c0 + k].z();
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
  // Stages 1-2c through the electronics block (no normals, no ADC).
  constexpr size_t B = kBlockPoints;
  double cx[B], cy[B], areas[kNumPieces * B], U[4][B], pedestal[B], T_C[B];
  ElectronicsBlock e;
  const double hole = cfg.optics.HoleArea_mm2();
  const double g = cfg.irradiance.EffectiveG_V(hole) / hole;
  for (size_t c0 = 0; c0 < n; c0 += B) {
    const size_t m = std::min(B, n - c0);
    PlainDiscAreas(cfg, sun + c0, nullptr, m, cx, cy, areas);
    for (size_t k = 0; k < m; ++k) {
      const Eigen::Vector3d& s = sun[c0 + k];
      const double f = PlainFactor(cfg, g, s) * scale[c0 + k];
      for (int i = 0; i < 4; ++i) U[i][k] = f * areas[k * kNumPieces + i];
      const Conditions& a = at[c0 + k];
      pedestal[k] = Pedestal_V(cfg.irradiance, a.t_s);
      T_C[k] = a.T_C;
    }
    RunChain(cfg, m, U, pedestal, T_C, sun + c0, at + c0, nullptr, nullptr, e, /*adc=*/false);
    for (size_t k = 0; k < m; ++k)
      for (int i = 0; i < 4; ++i) out[c0 + k][i] = e.volts[i][k];
  }
}

Sample Simulate(const SensorConfig& cfg, const Eigen::Vector3d& s, uint64_t seed, uint64_t index,
                const Conditions& at) {
  Sample out;
  SimulateMany(cfg, &s, 1, seed, index, &out, &at);
  return out;
}

}  // namespace quadsun
