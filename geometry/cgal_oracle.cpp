#include "geometry/cgal_oracle.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Gps_circle_segment_traits_2.h>

#include <cmath>
#include <iterator>
#include <list>
#include <numbers>
#include <vector>

namespace quadsun {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using FT = Kernel::FT;
using Point = Kernel::Point_2;
using Circle = Kernel::Circle_2;
using Traits = CGAL::Gps_circle_segment_traits_2<Kernel>;
using Polygon = Traits::General_polygon_2;
using PolygonWithHoles = Traits::General_polygon_with_holes_2;
using Curve = Traits::Curve_2;
using XCurve = Traits::X_monotone_curve_2;

Polygon CirclePolygon(const FT& cx, const FT& cy, const FT& r2) {
  Traits traits;
  Curve curve(Circle(Point(cx, cy), r2, CGAL::COUNTERCLOCKWISE));
  std::vector<boost::variant<Traits::Point_2, XCurve>> parts;
  traits.make_x_monotone_2_object()(curve, std::back_inserter(parts));
  Polygon pgn;
  for (const auto& p : parts)
    if (const XCurve* c = boost::get<XCurve>(&p)) pgn.push_back(*c);
  return pgn;
}

Polygon LinearPolygon(const std::vector<Point>& pts) {
  Polygon pgn;
  for (size_t i = 0; i < pts.size(); ++i) pgn.push_back(XCurve(pts[i], pts[(i + 1) % pts.size()]));
  return pgn;
}

double Angle(double x, double y) { return std::atan2(y, x); }

// Area enclosed by a boundary of segments and x-monotone arcs (Green's theorem, in double).
double BoundaryArea(const Polygon& pgn) {
  double a = 0;
  for (auto it = pgn.curves_begin(); it != pgn.curves_end(); ++it) {
    const double px = CGAL::to_double(it->source().x()), py = CGAL::to_double(it->source().y());
    const double qx = CGAL::to_double(it->target().x()), qy = CGAL::to_double(it->target().y());
    if (it->is_linear()) {
      a += px * qy - py * qx;
      continue;
    }
    const Circle& c = it->supporting_circle();
    const double cx = CGAL::to_double(c.center().x()), cy = CGAL::to_double(c.center().y());
    const double r2 = CGAL::to_double(c.squared_radius());
    double t = Angle(qx - cx, qy - cy) - Angle(px - cx, py - cy);
    const double two_pi = 2 * std::numbers::pi;
    if (it->orientation() == CGAL::COUNTERCLOCKWISE) {
      if (t < 0) t += two_pi;
    } else {
      if (t > 0) t -= two_pi;
    }
    a += cx * (qy - py) - cy * (qx - px) + r2 * t;
  }
  return 0.5 * a;
}

// The shape relative to its anchor (exact), and the anchor.
Polygon ShapePolygon(const SpotShape& shape, double& ax, double& ay) {
  if (const auto* d = std::get_if<DiscSpot>(&shape)) {
    ax = d->cx;
    ay = d->cy;
    return CirclePolygon(0, 0, FT(d->r) * FT(d->r));
  }
  if (const auto* l = std::get_if<LensSpot>(&shape)) {
    ax = l->c1x;
    ay = l->c1y;
    const FT r2 = FT(l->r) * FT(l->r);
    std::list<PolygonWithHoles> out;
    CGAL::intersection(CirclePolygon(0, 0, r2),
                       CirclePolygon(FT(l->c2x) - FT(ax), FT(l->c2y) - FT(ay), r2),
                       std::back_inserter(out));
    return out.empty() ? Polygon() : out.front().outer_boundary();
  }
  const ArcPolygon<double> local = ShapeToArcPolygon<double>(shape, ax, ay);
  std::vector<Point> pts;
  for (const auto& e : local.edges) pts.emplace_back(e.px, e.py);
  return LinearPolygon(pts);
}

double ClippedArea(const Polygon& shape, double ax, double ay, const Rect& rect) {
  if (shape.size() == 0) return 0.0;
  const FT x0 = FT(rect.x0) - FT(ax), x1 = FT(rect.x1) - FT(ax);
  const FT y0 = FT(rect.y0) - FT(ay), y1 = FT(rect.y1) - FT(ay);
  if (!(x0 < x1) || !(y0 < y1)) return 0.0;
  const Polygon box = LinearPolygon({Point(x0, y0), Point(x1, y0), Point(x1, y1), Point(x0, y1)});
  std::list<PolygonWithHoles> out;
  CGAL::intersection(shape, box, std::back_inserter(out));
  double a = 0;
  for (const auto& p : out) {
    a += BoundaryArea(p.outer_boundary());
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) a += BoundaryArea(*h);  // holes are CW
  }
  return a;
}

}  // namespace

double CgalRectArea(const SpotShape& shape, const Rect& rect) {
  double ax = 0, ay = 0;
  const Polygon pgn = ShapePolygon(shape, ax, ay);
  return ClippedArea(pgn, ax, ay, rect);
}

SpotPieces CgalPieces(const SpotShape& shape, const DetectorLayout& layout) {
  double ax = 0, ay = 0;
  const Polygon pgn = ShapePolygon(shape, ax, ay);
  SpotPieces out;
  double inner = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double a = ClippedArea(pgn, ax, ay, layout.Cell(i, j));
      out[DetectorLayout::CellPiece(i, j)] = a;
      inner += a;
    }
  }
  out[Piece::kOutside] = std::max(0.0, ShapeArea(shape) - inner);
  return out;
}

}  // namespace quadsun
