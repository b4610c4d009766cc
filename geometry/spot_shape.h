#pragma once
// The closed set of spot shapes the optics can produce, in detector coordinates [mm].
// A std::variant keeps virtual calls out of the sweep loop.
#include <variant>
#include <vector>

#include "geometry/arc_polygon.h"
#include "geometry/detector_layout.h"

namespace quadsun {

struct DiscSpot {  // thin round pinhole
  double cx = 0, cy = 0, r = 0.5;
};
struct LensSpot {  // thick mask: overlap of the projections of the hole's bottom and top circles
  double c1x = 0, c1y = 0, c2x = 0, c2y = 0, r = 0.5;
};
struct SquareSpot {  // square pinhole of side 2*half_side, rotated by angle_rad about its centre
  double cx = 0, cy = 0, half_side = 0.5, angle_rad = 0;
};
using SpotShape = std::variant<DiscSpot, LensSpot, SquareSpot>;

// Exact area of the spot [mm^2].
double ShapeArea(const SpotShape& shape);
// The ten pieces; discs use the closed form (geometry/disc_area.h), lenses theirs
// (geometry/lens_area.h), squares the arc-polygon engine. Pieces sum to ShapeArea up to rounding.
SpotPieces ShapePieces(const SpotShape& shape, const DetectorLayout& layout);

// The shape as an arc polygon relative to its anchor point (returned in ax, ay).
template <class Real>
ArcPolygon<Real> ShapeToArcPolygon(const SpotShape& shape, Real& ax, Real& ay) {
  using M = MathOps<Real>;
  if (const auto* d = std::get_if<DiscSpot>(&shape)) {
    ax = Real(d->cx);
    ay = Real(d->cy);
    return ArcPolygon<Real>::Disc(Real(0), Real(0), Real(d->r));
  }
  if (const auto* l = std::get_if<LensSpot>(&shape)) {
    ax = Real(l->c1x);
    ay = Real(l->c1y);
    return ArcPolygon<Real>::Lens(Real(0), Real(0), Real(l->c2x) - ax, Real(l->c2y) - ay,
                                  Real(l->r));
  }
  const auto& s = std::get<SquareSpot>(shape);
  ax = Real(s.cx);
  ay = Real(s.cy);
  const Real c = M::Cos(Real(s.angle_rad)), sn = M::Sin(Real(s.angle_rad)), h = Real(s.half_side);
  std::vector<std::array<Real, 2>> pts;
  const Real corners[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  for (const auto& q : corners) pts.push_back({c * q[0] - sn * q[1], sn * q[0] + c * q[1]});
  return ArcPolygon<Real>::Polygon(pts);
}

}  // namespace quadsun
