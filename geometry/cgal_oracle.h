#pragma once
// CGAL oracle: exact Boolean intersection of the spot with each detector cell
// (Gps_circle_segment_traits_2 over Epeck; circles with rational centres and squared radii), the
// area then summed in double from the exact boundary (segment and circular-segment terms).
// Test and benchmark reference only: about 10^4 times slower than the closed form. This is the only
// translation unit that includes CGAL.
#include "geometry/spot_shape.h"

namespace quadsun {

double CgalRectArea(const SpotShape& shape, const Rect& rect);
SpotPieces CgalPieces(const SpotShape& shape, const DetectorLayout& layout);

}  // namespace quadsun
