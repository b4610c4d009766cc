#pragma once
// Exact areas of a lens (the thick-mask spot: the intersection K = D1 n D2 of two discs of one
// radius R) on the detector's 3 x 3 cells, without the general arc-polygon clipper.
//
// Green's theorem on each cell Q: area(K n Q) = 1/2 \oint (x dy - y dx) over the boundary of K n Q,
// which for two convex sets is the part of dK inside Q plus the part of dQ inside K, both taken
// counter-clockwise:
//   arc of circle c from p to q, CCW by t:  1/2 (p x q) + 1/2 R^2 (t - sin t)
//                                           (its chord, and the segment between chord and arc)
//   segment p -> q:                         1/2 (p x q)
// dK is cut once per spot at its crossings with the 8 grid lines (x = X_i, y = Y_j: per circle a
// crossing at c_x +- sqrt(R^2 - (X - c_x)^2) ...) and at the lens vertices; each sub-arc lies in one
// cell (it crosses no line), found from its midpoint, c + R (p + q - 2c)/|p + q - 2c| (the opposite
// for a sub-arc over pi). A cell edge y = Y inside K is [x_a, x_b], the overlap of both circles'
// chords at Y and the edge's extent. Cost: one atan2 per crossing or vertex (about 12 per spot),
// one square root per line and circle; no sine or cosine.
// Coordinates relative to the lens's centre, the segments' t - sin t by its series for short
// arcs and the lens's angles by atan2 of the half chord keep the sums accurate to ~1e-16 of the
// lens's own area, however thin. Guarantees as
// DiscPieces: no area below 0 or above the lens or its cell; pieces sum to the lens area.
#include "geometry/detector_layout.h"

namespace quadsun {

// Area of the lens of two discs of radius r whose centres are D apart [mm^2]:
//   r^2 (2 alpha - sin 2 alpha), cos alpha = D / 2r (0 for D >= 2r).
double LensArea(double D, double r);
// The ten pieces of the lens of circles (c1x, c1y) and (c2x, c2y), radius r [mm]. Coincident
// centres: the disc's closed form (DiscPieces); disjoint discs (|c2 - c1| >= 2r): all zero.
SpotPieces LensPieces(double c1x, double c1y, double c2x, double c2y, double r,
                      const DetectorLayout& layout);

}  // namespace quadsun
