#include "geometry/disc_moments.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace quadsun {
namespace {

// Antiderivatives in u of the terms the inner integrals produce (disc frame, radius r).
struct Terms {
  double r;
  double W(double u) const { return std::sqrt(std::max(0.0, r * r - u * u)); }
  // ∫ w du
  double IntW(double u) const {
    const double s = std::clamp(u / r, -1.0, 1.0);
    return 0.5 * (u * W(u) + r * r * std::asin(s));
  }
  // ∫ u w du
  double IntUW(double u) const {
    const double w = W(u);
    return -w * w * w / 3;
  }
};

}  // namespace

DiscMoments DiscRectMoments(double cx, double cy, double r, const Rect& rect) {
  DiscMoments m;
  if (!(r > 0)) return m;
  if (cx - r >= rect.x0 && cx + r <= rect.x1 && cy - r >= rect.y0 && cy + r <= rect.y1) {
    m.area = std::numbers::pi * r * r;  // the whole disc: its own centre, no covariance
    m.mx = cx * m.area;
    m.my = cy * m.area;
    m.mxy = cx * cy * m.area;
    return m;
  }
  // The rectangle in the disc's frame, clipped to the disc's bounding box.
  const double u0 = std::max(rect.x0 - cx, -r), u1 = std::min(rect.x1 - cx, r);
  const double v0 = rect.y0 - cy, v1 = rect.y1 - cy;
  if (!(u0 < u1) || !(v0 < r) || !(v1 > -r) || !(v0 < v1)) return m;
  // Breakpoints: where w(u) = |v0| or |v1|.
  double cuts[8];
  int n = 0;
  cuts[n++] = u0;
  for (const double v : {v0, v1}) {
    if (std::abs(v) < r) {
      const double u = std::sqrt(r * r - v * v);
      for (const double c : {-u, u})
        if (c > u0 && c < u1) cuts[n++] = c;
    }
  }
  cuts[n++] = u1;
  for (int i = 1; i < n; ++i)  // at most 6 cuts: insertion sort
    for (int j = i; j > 0 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  const Terms t{r};
  // Disc-frame moments: A = ∫ (b - a), U = ∫ u (b - a), V = ∫ (b^2 - a^2) / 2,
  // UV = ∫ u (b^2 - a^2) / 2 over u.
  double A = 0, U = 0, V = 0, UV = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const double p = cuts[i], q = cuts[i + 1];
    if (!(q > p)) continue;
    const double mid = 0.5 * (p + q), wm = t.W(mid);
    // Which bound is active on this piece: the rectangle's side or the circle.
    const bool b_circle = wm<v1, a_circle = -wm> v0;
    const double bm = b_circle ? wm : v1, am = a_circle ? -wm : v0;
    if (!(bm > am)) continue;
    const double du = q - p, du2 = 0.5 * (q * q - p * p), du3 = (q * q * q - p * p * p) / 3;
    const double du4 = 0.25 * (q * q * q * q - p * p * p * p);
    const double iw = t.IntW(q) - t.IntW(p), iuw = t.IntUW(q) - t.IntUW(p);
    // b - a and u (b - a): each bound contributes +-(w or constant).
    const double b1 = b_circle ? iw : v1 * du, a1 = a_circle ? -iw : v0 * du;
    const double bu = b_circle ? iuw : v1 * du2, au = a_circle ? -iuw : v0 * du2;
    A += b1 - a1;
    U += bu - au;
    // b^2 and u b^2: w^2 = r^2 - u^2 on the circle, a constant squared on a side.
    const double b2 = b_circle ? r * r * du - du3 : v1 * v1 * du;
    const double a2 = a_circle ? r * r * du - du3 : v0 * v0 * du;
    const double ub2 = b_circle ? r * r * du2 - du4 : v1 * v1 * du2;
    const double ua2 = a_circle ? r * r * du2 - du4 : v0 * v0 * du2;
    V += 0.5 * (b2 - a2);
    UV += 0.5 * (ub2 - ua2);
  }
  // Back to the rectangle's frame: x = u + cx, y = v + cy.
  m.area = A;
  m.mx = U + cx * A;
  m.my = V + cy * A;
  m.mxy = UV + cx * V + cy * U + cx * cy * A;
  return m;
}

}  // namespace quadsun
