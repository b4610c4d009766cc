#pragma once
// Exact closed-form area of a disc intersected with axis-aligned rectangles.
//
// For the unit disc and a corner (u, v), the area of {X >= u, Y >= v} (upper-right quadrant) is
//   corner inside the disc (u^2 + v^2 < 1):
//     P(u, v) = 1/2 [acos u + acos v - pi/2 - u sqrt(1-u^2) - v sqrt(1-v^2) + 2 u v]
//   (Green's theorem over the horizontal chord, the arc and the vertical chord), and otherwise
//     u >= 0, v >= 0: 0;   u < 0 <= v: T(v);   v < 0 <= u: T(u);   u, v < 0: T(u) + T(v) - pi,
//   with T(w) = acos w - w sqrt(1-w^2), the area of {X >= w} (w clamped to [-1, 1]).
// A rectangle's area follows by inclusion-exclusion over its four corners. This is the paper's
// eq. (7)-(11) (which integrate the same circle piecewise) in a form without case splits per piece.
//
// Numerics: 1 - w^2 is evaluated as (1-w)(1+w); results are clamped to [0, min(pi r^2, rect)],
// which removes the O(1e-16 pi r^2) negative values that cancellation leaves at tangency.
#include "geometry/detector_layout.h"

namespace quadsun {

// pi r^2, rounded once: the bound every piece is clamped to.
double DiscArea(double r);

// Area [mm^2] of the disc (centre cx, cy; radius r) inside rect. r >= 0.
double DiscRectArea(double cx, double cy, double r, const Rect& rect);

// The ten pieces of a disc on the detector: four elements, five gap pieces, outside.
// Shares the 16 corner terms between cells so that the ten pieces sum to pi r^2 up to rounding.
SpotPieces DiscPieces(double cx, double cy, double r, const DetectorLayout& layout);

// Plain scalar reference of DiscPieces: nine independent DiscRectArea calls (kept as the test and
// benchmark reference for optimised kernels).
SpotPieces DiscPiecesScalar(double cx, double cy, double r, const DetectorLayout& layout);

}  // namespace quadsun
