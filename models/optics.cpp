#include "models/optics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "geometry/disc_area_batch.h"
#include "models/quadrature.h"

namespace quadsun {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Radial distance on the detector of a ray from height H [mm] with off-axis angle theta.
double RadialDistance(const OpticsParams& p, double H, double sin_t, double cos_t) {
  const double tan_t = sin_t / cos_t;
  if (!p.refraction.enabled) return H * tan_t;
  const double w = p.refraction.window_thickness_mm;
  const double s2 = sin_t / p.refraction.index;
  const double tan_t2 = s2 / std::sqrt((1 - s2) * (1 + s2));
  return (H - w) * tan_t + w * tan_t2;
}

// Landing point in the sensor frame of a ray through (0, 0, H).
Eigen::Vector2d Land(const OpticsParams& p, double H, const Eigen::Vector3d& s) {
  if (s.x() == 0 && s.y() == 0) return Eigen::Vector2d::Zero();  // (exactly when hypot is 0)
  if (!p.refraction.enabled) return Eigen::Vector2d(-H * s.x() / s.z(), -H * s.y() / s.z());
  const double sxy = std::hypot(s.x(), s.y());
  const double rho = RadialDistance(p, H, sxy, s.z());
  return Eigen::Vector2d(-rho * s.x() / sxy, -rho * s.y() / sxy);
}

Eigen::Vector2d ToDetector(const OpticsParams& p, const Eigen::Vector2d& q_S) {
  Eigen::Vector2d q = q_S;
  if (p.detector_offset.enabled)
    q -= Eigen::Vector2d(p.detector_offset.dx_mm, p.detector_offset.dy_mm);
  if (p.detector_rotation.enabled) {
    const double a = -p.detector_rotation.psi_deg * kDeg;
    q = Eigen::Vector2d(std::cos(a) * q.x() - std::sin(a) * q.y(),
                        std::sin(a) * q.x() + std::cos(a) * q.y());
  }
  return q;
}

// Whether the spot is a disc (ProjectSpot's DiscSpot): a round hole without a thick mask.
bool SpotIsDisc(const OpticsParams& p) {
  return p.pinhole.shape == PinholeShape::kRound &&
         (!p.mask_thickness.enabled || p.mask_thickness.thickness_mm == 0);
}

void Accumulate(SpotPieces& acc, const SpotPieces& p, double w) {
  for (int i = 0; i < kNumPieces; ++i) acc.area_mm2[i] += w * p.area_mm2[i];
}

}  // namespace

double OpticsParams::HoleArea_mm2() const {
  const double d = pinhole.diameter_mm;
  return pinhole.shape == PinholeShape::kRound ? std::numbers::pi * d * d / 4 : d * d;
}

std::string OpticsParams::Validate(const DetectorLayout& layout) const {
  std::ostringstream m;
  const double d = pinhole.diameter_mm, h = pinhole.height_mm;
  if (!(std::isfinite(d) && d > 0)) {
    m << "sensor.pinhole_diameter_mm must be finite and > 0 (got " << d << ")";
  } else if (d > 2 * layout.HalfSize()) {
    m << "sensor.pinhole_diameter_mm (" << d
      << ") must not exceed the detector width 2*element_size_mm + gap_mm ("
      << 2 * layout.HalfSize() << ")";
  } else if (!(std::isfinite(h) && h > 0)) {
    m << "sensor.height_mm must be finite and > 0 (got " << h << ")";
  } else if (detector_offset.enabled &&
             !(std::isfinite(detector_offset.dx_mm) && std::isfinite(detector_offset.dy_mm))) {
    m << "effects.detector_offset.dx_mm and dy_mm must be finite";
  } else if (detector_rotation.enabled && !(std::abs(detector_rotation.psi_deg) <= 180)) {
    m << "effects.detector_rotation.psi_deg must be in [-180, 180] (got "
      << detector_rotation.psi_deg << ")";
  } else if (refraction.enabled && !(refraction.index >= 1 && std::isfinite(refraction.index))) {
    m << "effects.refraction.index must be >= 1 (got " << refraction.index << ")";
  } else if (refraction.enabled &&
             !(refraction.window_thickness_mm >= 0 && refraction.window_thickness_mm <= h)) {
    m << "effects.refraction.window_thickness_mm must be in [0, sensor.height_mm] (got "
      << refraction.window_thickness_mm << ")";
  } else if (mask_thickness.enabled &&
             !(mask_thickness.thickness_mm >= 0 && std::isfinite(mask_thickness.thickness_mm))) {
    m << "effects.mask_thickness.thickness_mm must be finite and >= 0 (got "
      << mask_thickness.thickness_mm << ")";
  } else if (mask_thickness.enabled && pinhole.shape != PinholeShape::kRound) {
    m << "effects.mask_thickness requires sensor.pinhole_shape = \"round\"";
  } else if (solar_disc.enabled &&
             !(solar_disc.angular_radius_deg > 0 && solar_disc.angular_radius_deg < 5)) {
    m << "effects.solar_disc.angular_radius_deg must be in (0, 5) (got "
      << solar_disc.angular_radius_deg << ")";
  } else if (solar_disc.enabled &&
             !(solar_disc.limb_darkening_u >= 0 && solar_disc.limb_darkening_u <= 1)) {
    m << "effects.solar_disc.limb_darkening_u must be in [0, 1] (got "
      << solar_disc.limb_darkening_u << ")";
  } else if (solar_disc.enabled &&
             !(solar_disc.radial_points >= 1 && solar_disc.radial_points <= 64 &&
               solar_disc.azimuth_points >= 1 && solar_disc.azimuth_points <= 256)) {
    m << "effects.solar_disc.radial_points must be in [1, 64] and azimuth_points in [1, 256]";
  }
  return m.str();
}

SpotShape ProjectSpot(const OpticsParams& p, const Eigen::Vector3d& s) {
  const double h = p.pinhole.height_mm;
  const Eigen::Vector2d c1 = ToDetector(p, Land(p, h, s));
  if (p.pinhole.shape == PinholeShape::kSquare) {
    const double angle = p.detector_rotation.enabled ? -p.detector_rotation.psi_deg * kDeg : 0.0;
    return SquareSpot{c1.x(), c1.y(), 0.5 * p.pinhole.diameter_mm, angle};
  }
  const double r = 0.5 * p.pinhole.diameter_mm;
  if (SpotIsDisc(p)) return DiscSpot{c1.x(), c1.y(), r};
  const Eigen::Vector2d c2 = ToDetector(p, Land(p, h + p.mask_thickness.thickness_mm, s));
  return LensSpot{c1.x(), c1.y(), c2.x(), c2.y(), r};
}

Eigen::Vector2d DiscCentre_D(const OpticsParams& p, const Eigen::Vector3d& s) {
  return ToDetector(p, Land(p, p.pinhole.height_mm, s));
}

Eigen::Vector2d SpotCentre_D(const OpticsParams& p, const Eigen::Vector3d& s) {
  const SpotShape shape = ProjectSpot(p, s);
  if (const auto* d = std::get_if<DiscSpot>(&shape)) return {d->cx, d->cy};
  if (const auto* q = std::get_if<SquareSpot>(&shape)) return {q->cx, q->cy};
  const auto& l = std::get<LensSpot>(shape);
  return {0.5 * (l.c1x + l.c2x), 0.5 * (l.c1y + l.c2y)};
}

OpticsResult EvaluateOptics(const OpticsParams& p, const DetectorLayout& layout,
                            const Eigen::Vector3d& s) {
  OpticsResult out;
  out.hole_area_mm2 = p.HoleArea_mm2();
  if (!p.solar_disc.enabled) {
    out.pieces = ShapePieces(ProjectSpot(p, s), layout);
    out.pieces_cos = out.pieces;
    for (double& a : out.pieces_cos.area_mm2) a *= s.z();
    return out;
  }
  const SolarDiscRule& rule = GetSolarDiscRule(
      p.solar_disc.radial_points, p.solar_disc.azimuth_points, p.solar_disc.limb_darkening_u);
  // Orthonormal basis (e1, e2) perpendicular to s.
  const Eigen::Vector3d a =
      std::abs(s.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (a - a.dot(s) * s).normalized();
  const Eigen::Vector3d e2 = s.cross(e1);
  const double eps = p.solar_disc.angular_radius_deg * kDeg;
  // A round thin pinhole's node spots are discs of one radius: their areas go through the batch
  // kernel (geometry/disc_area_batch.h) in chunks, accumulated in node order as below.
  const bool discs = SpotIsDisc(p);
  constexpr size_t kChunk = 64;
  double cx[kChunk], cy[kChunk], w[kChunk], wz[kChunk], areas[kChunk * kNumPieces];
  size_t m = 0;
  auto flush = [&] {
    DiscPiecesBatch(m, cx, cy, 0.5 * p.pinhole.diameter_mm, layout, areas);
    for (size_t j = 0; j < m; ++j)
      for (int i = 0; i < kNumPieces; ++i) {
        out.pieces.area_mm2[i] += w[j] * areas[j * kNumPieces + i];
        out.pieces_cos.area_mm2[i] += wz[j] * areas[j * kNumPieces + i];
      }
    m = 0;
  };
  double rho = -1, cg = 0, sg = 0;  // the nodes of a ring share rho: one cos and sin per ring
  for (const auto& node : rule.nodes) {
    if (node.rho != rho) {
      rho = node.rho;
      cg = std::cos(eps * rho);
      sg = std::sin(eps * rho);
    }
    const Eigen::Vector3d sq = cg * s + sg * (node.cos_az * e1 + node.sin_az * e2);
    if (!(sq.z() > 0)) continue;
    if (discs) {
      const Eigen::Vector2d c = DiscCentre_D(p, sq);
      cx[m] = c.x(), cy[m] = c.y(), w[m] = node.weight, wz[m] = node.weight * sq.z();
      if (++m == kChunk) flush();
      continue;
    }
    const SpotPieces pieces = ShapePieces(ProjectSpot(p, sq), layout);
    Accumulate(out.pieces, pieces, node.weight);
    Accumulate(out.pieces_cos, pieces, node.weight * sq.z());
  }
  if (m > 0) flush();
  return out;
}

}  // namespace quadsun
