#pragma once
// High-precision reference for the spot pieces: the arc-polygon engine (geometry/arc_polygon.h)
// evaluated in __float128 (113-bit mantissa, libquadmath) on the exact double inputs, rounded to
// double at the end. Independent of the closed form in geometry/disc_area.h; slow; tests only.
#include "geometry/spot_shape.h"

namespace quadsun {

SpotPieces ReferencePieces(const SpotShape& shape, const DetectorLayout& layout);
// Reference area of the shape inside one rectangle.
double ReferenceRectArea(const SpotShape& shape, const Rect& rect);

}  // namespace quadsun
