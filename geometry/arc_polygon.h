#pragma once
// Convex regions bounded by circular arcs and straight segments, clipped by half-planes.
//
// This is the one area engine behind every spot shape that is not a plain disc: the square pinhole
// (a polygon), the thick-mask lens (intersection of two discs) and anything later physics needs.
// Area by Green's theorem, A = 1/2 \oint (x dy - y dx), summed per edge:
//   segment p -> q:                              1/2 (p x q)
//   arc of circle (c, R) from p to q, CCW by t:  1/2 (c x (q - p) + R^2 t)
// Clipping by {q : n.q <= d} walks the boundary, keeps the inside parts of each edge (segments cut
// at one point, arcs at the two angles beta +- acos(k), k = (d - n.c)/R) and closes each gap with
// a segment along the clip line. Convexity is preserved, so one pass per half-plane suffices.
//
// Templated on the scalar so that the same algorithm in __float128 is the high-precision test
// reference (geometry/reference.h); the double instance serves the forward model.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "geometry/detector_layout.h"
#include "geometry/inline_vector.h"

namespace quadsun {

template <class Real>
struct MathOps;

template <>
struct MathOps<double> {
  static double Acos(double x) { return std::acos(x); }
  static double Cos(double x) { return std::cos(x); }
  static double Sin(double x) { return std::sin(x); }
  static double Atan2(double y, double x) { return std::atan2(y, x); }
  static double Sqrt(double x) { return std::sqrt(x); }
  static constexpr double kPi = std::numbers::pi;
};

template <class Real>
struct ArcEdge {
  Real px = 0, py = 0;         // start point; the edge ends where the next edge starts
  bool arc = false;            // false: straight segment
  Real cx = 0, cy = 0, R = 0;  // arc: circle centre and radius
  Real phi0 = 0, span = 0;     // arc: from angle phi0, counter-clockwise by span in (0, 2 pi]
};

template <class Real>
class ArcPolygon {
 public:
  using M = MathOps<Real>;
  // Counter-clockwise, closed. Inline up to 16: a lens or a square clipped by a cell (4 half-planes,
  // each adding at most 2 edges) stays within it.
  InlineVector<ArcEdge<Real>, 16> edges;

  static ArcPolygon Disc(Real cx, Real cy, Real R) {
    ArcPolygon p;
    if (!(R > 0)) return p;
    p.edges.push_back(MakeArc(cx, cy, R, Real(0), Real(M::kPi), cx + R, cy));
    p.edges.push_back(MakeArc(cx, cy, R, Real(M::kPi), Real(M::kPi), cx - R, cy));
    return p;
  }

  // Counter-clockwise convex polygon.
  static ArcPolygon Polygon(const std::vector<std::array<Real, 2>>& pts) {
    ArcPolygon p;
    for (const auto& q : pts) {
      ArcEdge<Real> e;
      e.px = q[0];
      e.py = q[1];
      p.edges.push_back(e);
    }
    return p;
  }

  // Intersection of two discs of equal radius R (the thick-mask spot).
  static ArcPolygon Lens(Real c1x, Real c1y, Real c2x, Real c2y, Real R) {
    const Real ex = c2x - c1x, ey = c2y - c1y;
    const Real D = M::Sqrt(ex * ex + ey * ey);
    if (!(R > 0) || D >= 2 * R) return ArcPolygon();
    if (D == 0) return Disc(c1x, c1y, R);
    const Real beta = M::Atan2(ey, ex);
    const Real alpha = M::Acos(D / (2 * R));
    const Real a0 = beta - alpha, a1 = beta + alpha;
    const Real p1x = c1x + R * M::Cos(a0), p1y = c1y + R * M::Sin(a0);
    const Real p2x = c1x + R * M::Cos(a1), p2y = c1y + R * M::Sin(a1);
    ArcPolygon p;
    p.edges.push_back(MakeArc(c1x, c1y, R, a0, 2 * alpha, p1x, p1y));
    p.edges.push_back(MakeArc(c2x, c2y, R, beta + Real(M::kPi) - alpha, 2 * alpha, p2x, p2y));
    return p;
  }

  Real Area() const {
    const size_t n = edges.size();
    Real a = 0;
    for (size_t i = 0; i < n; ++i) {
      const auto& e = edges[i];
      const auto& f = edges[(i + 1) % n];
      if (e.arc) {
        a += e.cx * (f.py - e.py) - e.cy * (f.px - e.px) + e.R * e.R * e.span;
      } else {
        a += e.px * f.py - e.py * f.px;
      }
    }
    a = a / 2;
    return a > 0 ? a : Real(0);
  }

  // Part of the region with n.q <= d (n a unit vector).
  ArcPolygon ClipHalfPlane(Real nx, Real ny, Real d) const {
    struct Kept {
      ArcEdge<Real> e;
      Real qx, qy;  // end point
    };
    InlineVector<Kept, 24> kept;
    const size_t n = edges.size();
    const Real two_pi = 2 * Real(M::kPi);
    for (size_t i = 0; i < n; ++i) {
      const auto& e = edges[i];
      const auto& next = edges[(i + 1) % n];
      const Real qx = next.px, qy = next.py;
      if (!e.arc) {
        const Real fp = nx * e.px + ny * e.py - d, fq = nx * qx + ny * qy - d;
        if (fp <= 0 && fq <= 0) {
          kept.push_back({e, qx, qy});
        } else if (fp <= 0 || fq <= 0) {
          const Real t = fp / (fp - fq);
          const Real mx = e.px + (qx - e.px) * t, my = e.py + (qy - e.py) * t;
          if (fp <= 0) {
            kept.push_back({e, mx, my});
          } else {
            ArcEdge<Real> s = e;
            s.px = mx;
            s.py = my;
            kept.push_back({s, qx, qy});
          }
        }
        continue;
      }
      const Real k = (d - (nx * e.cx + ny * e.cy)) / e.R;
      if (k >= 1) {  // whole circle inside
        kept.push_back({e, qx, qy});
        continue;
      }
      if (k <= -1) continue;  // whole circle outside
      const Real beta = M::Atan2(ny, nx), alpha = M::Acos(k);
      // Arc parameter s in [0, span]; outside for s in [s1, s1 + 2 alpha] modulo 2 pi.
      Real s1 = beta - alpha - e.phi0;
      s1 = s1 - two_pi * Floor(s1 / two_pi);
      struct Interval {
        Real a, b;
      };
      InlineVector<Interval, 4> in;
      in.push_back({Real(0), e.span});
      for (Real o0 : {s1, s1 - two_pi}) {
        const Real o1 = o0 + 2 * alpha;
        InlineVector<Interval, 4> next_in;
        for (auto [a, b] : in) {
          if (o1 <= a || o0 >= b) {
            next_in.push_back({a, b});
            continue;
          }
          if (o0 > a) next_in.push_back({a, o0});
          if (o1 < b) next_in.push_back({o1, b});
        }
        in = next_in;
      }
      for (auto [a, b] : in) {
        if (!(b > a)) continue;
        ArcEdge<Real> s = e;
        s.phi0 = e.phi0 + a;
        s.span = b - a;
        if (a > 0) {
          s.px = e.cx + e.R * M::Cos(s.phi0);
          s.py = e.cy + e.R * M::Sin(s.phi0);
        }
        const bool cut = b < e.span;
        Real ex = qx, ey = qy;
        if (cut) {
          ex = e.cx + e.R * M::Cos(e.phi0 + b);
          ey = e.cy + e.R * M::Sin(e.phi0 + b);
        }
        kept.push_back({s, ex, ey});
      }
    }
    ArcPolygon out;
    // A kept piece whose end is not where the next one starts is followed by a segment along the
    // clip line — also when it ends on the line without being cut there (a vertex on the line: the
    // next piece, cut, starts further on).
    for (size_t i = 0; i < kept.size(); ++i) {
      out.edges.push_back(kept[i].e);
      const auto& nx_e = kept[(i + 1) % kept.size()].e;
      if (nx_e.px != kept[i].qx || nx_e.py != kept[i].qy) {
        ArcEdge<Real> s;  // closing segment along the clip line
        s.px = kept[i].qx;
        s.py = kept[i].qy;
        out.edges.push_back(s);
      }
    }
    return out;
  }

  ArcPolygon ClipRect(Real x0, Real x1, Real y0, Real y1) const {
    return ClipHalfPlane(Real(1), Real(0), x1)
        .ClipHalfPlane(Real(-1), Real(0), -x0)
        .ClipHalfPlane(Real(0), Real(1), y1)
        .ClipHalfPlane(Real(0), Real(-1), -y0);
  }

 private:
  static Real Floor(Real x) {
    long long i = static_cast<long long>(x);
    Real f = Real(i);
    return f > x ? f - 1 : f;
  }
  static ArcEdge<Real> MakeArc(Real cx, Real cy, Real R, Real phi0, Real span, Real px, Real py) {
    ArcEdge<Real> e;
    e.arc = true;
    e.cx = cx;
    e.cy = cy;
    e.R = R;
    e.phi0 = phi0;
    e.span = span;
    e.px = px;
    e.py = py;
    return e;
  }
};

// The ten pieces of a region (given in detector coordinates relative to an anchor point
// (ax, ay) near the region, to keep Green's sums well conditioned) of total area `total`. The
// region is cut into the three column strips first and each strip into its cells (24 clips, not
// 36), and a strip or cell that a bounding box of the region (arcs' whole circles) misses, or lies
// within, is not clipped at all.
template <class Real>
std::array<Real, kNumPieces> RegionPieces(const ArcPolygon<Real>& local, Real ax, Real ay,
                                          const std::array<Real, 4>& lines, Real total) {
  std::array<Real, kNumPieces> out{};
  Real x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // bounding box of the region (local coordinates)
  for (size_t k = 0; k < local.edges.size(); ++k) {
    const auto& e = local.edges[k];
    const Real lx = e.arc ? e.cx - e.R : e.px, hx = e.arc ? e.cx + e.R : e.px;
    const Real ly = e.arc ? e.cy - e.R : e.py, hy = e.arc ? e.cy + e.R : e.py;
    if (k == 0 || lx < x0) x0 = lx;
    if (k == 0 || hx > x1) x1 = hx;
    if (k == 0 || ly < y0) y0 = ly;
    if (k == 0 || hy > y1) y1 = hy;
  }
  Real inner = 0;
  for (int i = 0; i < 3; ++i) {
    const Real sx0 = lines[i] - ax, sx1 = lines[i + 1] - ax;
    if (local.edges.empty() || x1 <= sx0 || x0 >= sx1) continue;  // the strip misses the region
    ArcPolygon<Real> strip = local;
    if (x1 > sx1) strip = strip.ClipHalfPlane(Real(1), Real(0), sx1);
    if (x0 < sx0) strip = strip.ClipHalfPlane(Real(-1), Real(0), -sx0);
    for (int j = 0; j < 3; ++j) {
      const Real cy0 = lines[j] - ay, cy1 = lines[j + 1] - ay;
      if (y1 <= cy0 || y0 >= cy1) continue;
      ArcPolygon<Real> cell = strip;
      if (y1 > cy1) cell = cell.ClipHalfPlane(Real(0), Real(1), cy1);
      if (y0 < cy0) cell = cell.ClipHalfPlane(Real(0), Real(-1), -cy0);
      Real a = cell.Area();
      const Real cell_area = (lines[i + 1] - lines[i]) * (lines[j + 1] - lines[j]);
      if (a > total) a = total;
      if (a > cell_area) a = cell_area;
      out[static_cast<int>(DetectorLayout::CellPiece(i, j))] = a;
      inner += a;
    }
  }
  Real outside = total - inner;
  out[static_cast<int>(Piece::kOutside)] = outside > 0 ? outside : Real(0);
  return out;
}

}  // namespace quadsun
