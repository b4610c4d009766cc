#include "geometry/lens_area.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"

namespace quadsun {
namespace {

constexpr double kPi = std::numbers::pi;

struct Break {
  double t, x, y;  // angle from the arc's start; the point (local coordinates)
};

// Column (or row) of coordinate v among the lines L[0..3]; -1 outside the grid.
int Strip(double v, const double* L) {
  if (v < L[0] || v > L[3]) return -1;
  return (v >= L[1]) + (v >= L[2]);
}

// The lens's chord [lo, hi] on one grid line (along the line), or none.
struct Chord {
  bool hit = false;
  double lo = 0, hi = 0;
};

// t - sin t for a circular segment of angle t in [0, 2 pi] (its area r^2 (t - sin t) / 2), given
// sin t: by its series below 0.2 (the difference cancels there), else directly.
double SegmentFactor(double t, double sin_t) {
  if (t >= 0.2) return t - sin_t;
  const double t2 = t * t;
  return t * t2 *
         (1.0 / 6 - t2 * (1.0 / 120 - t2 * (1.0 / 5040 - t2 * (1.0 / 362880 - t2 / 39916800))));
}

}  // namespace

double LensArea(double D, double r) {
  if (!(r > 0) || !(D < 2 * r)) return 0.0;
  // Two segments of angle 2 alpha, cos alpha = D / 2r: r^2 (2 alpha - sin 2 alpha), alpha taken
  // by atan2 of the half chord (accurate where acos(D / 2r) near 1 is not).
  const double hh = std::sqrt((r - 0.5 * D) * (r + 0.5 * D));
  const double two_alpha = 2 * std::atan2(hh, 0.5 * D);
  return r * r * SegmentFactor(two_alpha, hh * D / (r * r));
}

SpotPieces LensPieces(double c1x, double c1y, double c2x, double c2y, double r,
                      const DetectorLayout& layout) {
  SpotPieces out;
  const double ex = c2x - c1x, ey = c2y - c1y;
  const double D = std::hypot(ex, ey);
  if (!(r > 0) || D >= 2 * r) return out;
  if (D == 0) return DiscPieces(c1x, c1y, r, layout);
  const double total = LensArea(D, r);
  const std::array<double, 4> lines = layout.Lines();
  // Coordinates relative to the lens's centre M (the midpoint of the circles' centres).
  const double mx = c1x + 0.5 * ex, my = c1y + 0.5 * ey;
  double X[4], Y[4];
  for (int i = 0; i < 4; ++i) X[i] = lines[i] - mx, Y[i] = lines[i] - my;
  const double cx[2] = {-0.5 * ex, 0.5 * ex}, cy[2] = {-0.5 * ey, 0.5 * ey};
  // Lens vertices P1 = -h n, P2 = +h n (n the unit normal of the centres' line).
  const double nx = -ey / D, ny = ex / D;
  const double hh = std::sqrt((r - 0.5 * D) * (r + 0.5 * D));
  const double p1x = -hh * nx, p1y = -hh * ny;
  const double p2x = hh * nx, p2y = hh * ny;
  const double span = 2 * std::atan2(hh, 0.5 * D);  // each arc's angle
  double cell[3][3] = {};
  // The two arcs: circle 0 from P1 to P2, circle 1 from P2 to P1 (counter-clockwise).
  for (int k = 0; k < 2; ++k) {
    const double sx = k == 0 ? p1x : p2x, sy = k == 0 ? p1y : p2y;
    const double fx = k == 0 ? p2x : p1x, fy = k == 0 ? p2y : p1y;
    const double phi0 = std::atan2(sy - cy[k], sx - cx[k]);
    Break b[18];
    int n = 0;
    b[n++] = {0, sx, sy};
    const double ox = cx[1 - k], oy = cy[1 - k], inside = r * r * (1 + 1e-12);
    auto add = [&](double px, double py) {
      // On this arc only if inside the other circle (a cheap test before the angle).
      if ((px - ox) * (px - ox) + (py - oy) * (py - oy) > inside) return;
      double t = std::atan2(py - cy[k], px - cx[k]) - phi0;
      if (t < 0) t += 2 * kPi;
      if (t >= 2 * kPi) t -= 2 * kPi;
      if (t > 0 && t < span) b[n++] = {t, px, py};
    };
    for (int i = 0; i < 4; ++i) {
      const double dx = X[i] - cx[k];
      if (std::abs(dx) < r) {
        const double s = std::sqrt((r - dx) * (r + dx));
        add(X[i], cy[k] + s), add(X[i], cy[k] - s);
      }
      const double dy = Y[i] - cy[k];
      if (std::abs(dy) < r) {
        const double s = std::sqrt((r - dy) * (r + dy));
        add(cx[k] + s, Y[i]), add(cx[k] - s, Y[i]);
      }
    }
    b[n++] = {span, fx, fy};
    for (int m = 2; m < n - 1; ++m)  // insertion sort of the crossings (at most 16)
      for (int q = m; q > 1 && b[q].t < b[q - 1].t; --q) std::swap(b[q], b[q - 1]);
    for (int m = 0; m + 1 < n; ++m) {
      const Break &a = b[m], &c = b[m + 1];
      const double dt = c.t - a.t;
      if (!(dt > 0)) continue;
      // The sub-arc's midpoint: along the bisector of its end radii (away from it over pi).
      double vx = (a.x - cx[k]) + (c.x - cx[k]), vy = (a.y - cy[k]) + (c.y - cy[k]);
      double len = std::sqrt(vx * vx + vy * vy);
      if (std::abs(dt - kPi) < 1e-3 || !(len > 1e-9 * r)) {
        vx = -(a.y - cy[k]), vy = a.x - cx[k], len = r;  // a quarter turn on from a
      } else if (dt > kPi) {
        vx = -vx, vy = -vy;
      }
      const int i = Strip(cx[k] + r * vx / len, X), j = Strip(cy[k] + r * vy / len, Y);
      if (i < 0 || j < 0) continue;
      // Its chord a -> c and the segment between chord and arc; a short sub-arc's angle from its
      // end radii (the difference of the sorted angles, ~4e-16 off, would cost it its precision).
      const double ax = a.x - cx[k], ay = a.y - cy[k], bx = c.x - cx[k], by = c.y - cy[k];
      const double cross = ax * by - ay * bx;
      const double t = dt < 1e-2 ? std::atan2(cross, ax * bx + ay * by) : dt;
      cell[i][j] += 0.5 * (a.x * c.y - a.y * c.x) + 0.5 * r * r * SegmentFactor(t, cross / (r * r));
    }
  }
  // The lens's chord on each grid line: the overlap of both circles' chords.
  auto chord = [&](double off0, double off1, double along0, double along1) {
    Chord c;
    if (!(std::abs(off0) < r) || !(std::abs(off1) < r)) return c;
    const double s0 = std::sqrt((r - off0) * (r + off0)), s1 = std::sqrt((r - off1) * (r + off1));
    c.lo = std::max(along0 - s0, along1 - s1);
    c.hi = std::min(along0 + s0, along1 + s1);
    c.hit = c.lo < c.hi;
    return c;
  };
  Chord hor[4], ver[4];  // y = Y[j] (x extent), x = X[i] (y extent)
  for (int i = 0; i < 4; ++i) {
    hor[i] = chord(Y[i] - cy[0], Y[i] - cy[1], cx[0], cx[1]);
    ver[i] = chord(X[i] - cx[0], X[i] - cx[1], cy[0], cy[1]);
  }
  auto overlap = [](const Chord& c, double lo, double hi, double& a, double& b) {
    if (!c.hit) return false;
    a = std::max(c.lo, lo), b = std::min(c.hi, hi);
    return a < b;
  };
  double inner = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = cell[i][j], a = 0, b = 0;
      if (overlap(hor[j], X[i], X[i + 1], a, b)) s += 0.5 * Y[j] * (a - b);          // bottom, +x
      if (overlap(hor[j + 1], X[i], X[i + 1], a, b)) s += 0.5 * Y[j + 1] * (b - a);  // top, -x
      if (overlap(ver[i + 1], Y[j], Y[j + 1], a, b)) s += 0.5 * X[i + 1] * (b - a);  // right, +y
      if (overlap(ver[i], Y[j], Y[j + 1], a, b)) s += 0.5 * X[i] * (a - b);          // left, -y
      const double cell_area = (lines[i + 1] - lines[i]) * (lines[j + 1] - lines[j]);
      s = std::clamp(s, 0.0, std::min(total, cell_area));
      out.area_mm2[static_cast<int>(DetectorLayout::CellPiece(i, j))] = s;
      inner += s;
    }
  out.area_mm2[static_cast<int>(Piece::kOutside)] = std::max(total - inner, 0.0);
  return out;
}

}  // namespace quadsun
