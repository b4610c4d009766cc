#pragma once
// Exact moments of the part of a disc inside an axis-aligned rectangle: what a position-sensitive
// detector's electrodes integrate (models/detector.h).
//
//   M_pq = ∫∫_{disc ∩ rect} x^p y^q dA,   (p, q) in {(0,0), (1,0), (0,1), (1,1)}
//
// for the disc of radius r centred at (cx, cy) and the rectangle [x0, x1] x [y0, y1], all in the
// same frame [mm]. Method: in the disc's frame (u = x - cx, v = y - cy) the inner integral over v
// of the chord [a(u), b(u)] = [max(v0, -w), min(v1, w)], w = sqrt(r^2 - u^2), is a polynomial in
// b and a; the outer integral over u is split where a or b switches between the rectangle's side
// and the circle (u = ±sqrt(r^2 - v0^2), ±sqrt(r^2 - v1^2)) and at the rectangle's sides, and on
// each piece integrated in closed form from the antiderivatives of 1, u, u^2, w and u w:
//   ∫ w du = (u w + r^2 asin(u / r)) / 2,   ∫ u w du = -w^3 / 3.
// The raw moments follow from the disc-frame ones by the shift (x = u + cx, y = v + cy).
// Checked against an independent integration (the other order, numerically, in
// tests/geometry/disc_moments_test.cpp) to 1e-12 of the disc's area.
#include "geometry/detector_layout.h"

namespace quadsun {

struct DiscMoments {
  double area = 0;  // M_00 [mm^2]
  double mx = 0;    // M_10 [mm^3]
  double my = 0;    // M_01 [mm^3]
  double mxy = 0;   // M_11 [mm^4]
  // The centroid and the covariance of x and y of the light inside (area > 0).
  double CentroidX() const { return mx / area; }
  double CentroidY() const { return my / area; }
  double CovXY() const { return mxy / area - CentroidX() * CentroidY(); }
};

DiscMoments DiscRectMoments(double cx, double cy, double r, const Rect& rect);

}  // namespace quadsun
