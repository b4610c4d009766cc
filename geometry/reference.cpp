#include "geometry/reference.h"

#include <quadmath.h>

namespace quadsun {

template <>
struct MathOps<__float128> {
  static __float128 Acos(__float128 x) { return acosq(x); }
  static __float128 Cos(__float128 x) { return cosq(x); }
  static __float128 Sin(__float128 x) { return sinq(x); }
  static __float128 Atan2(__float128 y, __float128 x) { return atan2q(y, x); }
  static __float128 Sqrt(__float128 x) { return sqrtq(x); }
  static constexpr __float128 kPi = M_PIq;
};

}  // namespace quadsun

namespace quadsun {
namespace {

using Q = __float128;

Q ShapeAreaQ(const SpotShape& shape) {
  if (const auto* d = std::get_if<DiscSpot>(&shape)) return M_PIq * Q(d->r) * Q(d->r);
  if (const auto* s = std::get_if<SquareSpot>(&shape)) return 4 * Q(s->half_side) * Q(s->half_side);
  const auto& l = std::get<LensSpot>(shape);
  const Q dx = Q(l.c2x) - Q(l.c1x), dy = Q(l.c2y) - Q(l.c1y), R = Q(l.r);
  const Q D = sqrtq(dx * dx + dy * dy);
  if (!(R > 0) || D >= 2 * R) return 0;
  return 2 * R * R * acosq(D / (2 * R)) - D / 2 * sqrtq((2 * R - D) * (2 * R + D));
}

}  // namespace

SpotPieces ReferencePieces(const SpotShape& shape, const DetectorLayout& layout) {
  Q ax = 0, ay = 0;
  const ArcPolygon<Q> local = ShapeToArcPolygon<Q>(shape, ax, ay);
  const auto l = layout.Lines();
  const std::array<Q, 4> lines = {Q(l[0]), Q(l[1]), Q(l[2]), Q(l[3])};
  const auto q = RegionPieces<Q>(local, ax, ay, lines, ShapeAreaQ(shape));
  SpotPieces out;
  for (int i = 0; i < kNumPieces; ++i) out.area_mm2[i] = static_cast<double>(q[i]);
  return out;
}

double ReferenceRectArea(const SpotShape& shape, const Rect& rect) {
  Q ax = 0, ay = 0;
  const ArcPolygon<Q> local = ShapeToArcPolygon<Q>(shape, ax, ay);
  return static_cast<double>(
      local.ClipRect(Q(rect.x0) - ax, Q(rect.x1) - ax, Q(rect.y0) - ay, Q(rect.y1) - ay).Area());
}

}  // namespace quadsun
