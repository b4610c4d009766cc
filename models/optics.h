#pragma once
// Optics: sun direction -> spot on the detector (where, what shape), and the solar-disc average.
//
// Frames. Sensor frame S: +z the boresight out of the sensor face, the pinhole axis through the
// origin; the detector lies in z = 0; the pinhole at height h. Detector frame D (the frame of
// geometry/detector_layout.h): centred at (dx, dy) in S and rotated by psi about +z:
//   p_D = R(-psi) (p_S - (dx, dy)).
// Sun unit vector s_S = (sx, sy, sz), sz > 0; light travels along -s.
//
// Spot centre (thin pinhole, no window):  c_S = -h (sx/sz, sy/sz)                      [mm]
// Refraction (switch `refraction`): a window of thickness w and index n lying on the detector;
//   a ray from height H lands at radial distance rho(H) = (H - w) tan(theta) + w tan(theta'),
//   sin(theta') = sin(theta) / n, theta = acos(sz), along -(sx, sy)/|(sx, sy)|.
// Parallel light through a thin aperture keeps the aperture's shape and size on any parallel
// plane (projection between parallel planes is a translation), so the spot is the hole translated.
// Mask thickness (switch `mask_thickness`, round hole only): the hole is a cylinder from height h
//   (bottom) to h + t (top); the spot is the overlap (lens) of the projections of both circles,
//   centres at rho(h) and rho(h + t).
// Solar disc (switch `solar_disc`): the sun is a disc of angular radius eps with linear limb
//   darkening I(mu) = 1 - u (1 - mu), mu = sqrt(1 - rho^2), rho the normalised radius on the disc.
//   Pieces are the intensity-weighted average over the disc by a product rule: Gauss-Legendre in
//   phi (rho = sin phi, which makes I rho drho = (1 - u + u cos phi) sin phi cos phi dphi smooth)
//   and the trapezoid rule in azimuth. Accuracy: see tests/models/optics_test.cpp (SolarDisc*).
//   With a round thin pinhole the nodes' spots are discs of one radius, computed by the batch area
//   kernel (geometry/disc_area_batch.h: the same closed form, vector acos within 4 ulp) and summed
//   in node order; other shapes take ShapePieces per node.
#include <Eigen/Core>
#include <string>

#include "geometry/detector_layout.h"
#include "geometry/spot_shape.h"
#include "models/spot_role.h"

namespace quadsun {

enum class PinholeShape { kRound, kSquare };

struct PinholeParams {
  PinholeShape shape = PinholeShape::kRound;
  double diameter_mm = 1.0;  // round: diameter d; square: side length
  double height_mm = 3.16;   // h: detector plane to the (bottom of the) pinhole
};

struct DetectorOffsetParams {  // switch detector_offset
  static constexpr const char* kName = "detector_offset";
  static constexpr SpotRole kSpotRole = SpotRole::kMovesSpot;
  bool enabled = false;
  double dx_mm = 0.0, dy_mm = 0.0;  // detector centre in the sensor frame
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("dx_mm", dx_mm, "mm");
    v("dy_mm", dy_mm, "mm");
  }
};

struct DetectorRotationParams {  // switch detector_rotation (clocking)
  static constexpr const char* kName = "detector_rotation";
  static constexpr SpotRole kSpotRole = SpotRole::kMovesSpot;
  bool enabled = false;
  double psi_deg = 0.0;  // detector axes rotated by psi about +z
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("psi_deg", psi_deg, "deg");
  }
};

struct RefractionParams {  // switch refraction
  static constexpr const char* kName = "refraction";
  static constexpr SpotRole kSpotRole = SpotRole::kMovesSpot;
  bool enabled = false;
  double window_thickness_mm = 0.3;  // w, 0 <= w <= h
  double index = 1.5;                // n >= 1
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("window_thickness_mm", window_thickness_mm, "mm");
    v("index", index, "");
  }
};

struct MaskThicknessParams {  // switch mask_thickness
  static constexpr const char* kName = "mask_thickness";
  static constexpr SpotRole kSpotRole = SpotRole::kShapesSpot;
  bool ShapesSpot() const { return enabled && thickness_mm > 0; }
  bool enabled = false;
  double thickness_mm = 0.05;  // t >= 0
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("thickness_mm", thickness_mm, "mm");
  }
};

struct SolarDiscParams {  // switch solar_disc
  bool enabled = false;
  double angular_radius_deg = 0.2666;  // eps, mean solar angular radius at 1 AU
  double limb_darkening_u = 0.6;       // u in [0, 1]
  int radial_points = 4;               // Gauss-Legendre nodes in phi
  int azimuth_points = 8;              // trapezoid nodes in azimuth
  static constexpr const char* kName = "solar_disc";
  static constexpr SpotRole kSpotRole = SpotRole::kShapesSpot;
  bool ShapesSpot() const { return enabled; }
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("angular_radius_deg", angular_radius_deg, "deg");
    v("limb_darkening_u", limb_darkening_u, "");
    v("radial_points", radial_points, "");
    v("azimuth_points", azimuth_points, "");
  }
};

struct OpticsParams {
  PinholeParams pinhole;
  DetectorOffsetParams detector_offset;
  DetectorRotationParams detector_rotation;
  RefractionParams refraction;
  MaskThicknessParams mask_thickness;
  SolarDiscParams solar_disc;

  // Empty when valid; otherwise the violated constraint, naming the parameter.
  std::string Validate(const DetectorLayout& layout) const;
  double HoleArea_mm2() const;
};

// Spot of a point source in direction sun_S (unit, sz > 0) in the detector frame.
SpotShape ProjectSpot(const OpticsParams& p, const Eigen::Vector3d& sun_S);
// Spot centre in the detector frame [mm] (for lenses: the midpoint of the two centres).
Eigen::Vector2d SpotCentre_D(const OpticsParams& p, const Eigen::Vector3d& sun_S);
// The centre of a round or square pinhole's spot (the first projected circle of a lens): what
// SpotCentre_D returns for them, without building the spot.
Eigen::Vector2d DiscCentre_D(const OpticsParams& p, const Eigen::Vector3d& sun_S);

struct OpticsResult {
  SpotPieces pieces;      // intensity-weighted mean areas [mm^2]
  SpotPieces pieces_cos;  // the same, each direction weighted by its cos(theta) [mm^2]
  double hole_area_mm2 = 0;
};

OpticsResult EvaluateOptics(const OpticsParams& p, const DetectorLayout& layout,
                            const Eigen::Vector3d& sun_S);

}  // namespace quadsun
