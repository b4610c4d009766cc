#include "geometry/spot_shape.h"

#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"
#include "geometry/lens_area.h"

namespace quadsun {

double ShapeArea(const SpotShape& shape) {
  if (const auto* d = std::get_if<DiscSpot>(&shape)) return DiscArea(d->r);
  if (const auto* s = std::get_if<SquareSpot>(&shape)) return 4 * s->half_side * s->half_side;
  const auto& l = std::get<LensSpot>(shape);
  return LensArea(std::hypot(l.c2x - l.c1x, l.c2y - l.c1y), l.r);
}

SpotPieces ShapePieces(const SpotShape& shape, const DetectorLayout& layout) {
  if (const auto* d = std::get_if<DiscSpot>(&shape)) return DiscPieces(d->cx, d->cy, d->r, layout);
  if (const auto* l = std::get_if<LensSpot>(&shape))
    return LensPieces(l->c1x, l->c1y, l->c2x, l->c2y, l->r, layout);
  double ax = 0, ay = 0;
  const ArcPolygon<double> local = ShapeToArcPolygon<double>(shape, ax, ay);
  SpotPieces out;
  out.area_mm2 = RegionPieces<double>(local, ax, ay, layout.Lines(), ShapeArea(shape));
  return out;
}

}  // namespace quadsun
