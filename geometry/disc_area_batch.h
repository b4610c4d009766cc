#pragma once
// Vectorised exact areas for many discs of one radius on one detector (the sweep's inner loop).
//
// The same closed form as geometry/disc_area.h (corner function over the 16 grid corners), written
// branch-free over blocks of 8 spots: per spot 8 inverse cosines (glibc's libmvec vector acos,
// <= 4 ulp), 8 square roots, 16 corner terms, 9 cells, all 8 lanes at once. Built as
// AVX-512 intrinsics (with libmvec's vector acos) where the CPU has AVX-512F/DQ, chosen once at
// start-up; elsewhere a portable scalar path with the same formulas.
// Every spot is computed by the full-width block code — a partial block is padded — so a spot's
// areas do not depend on where it falls in a batch or on the thread count.
// Guarantees as DiscPieces: no area below 0 or above pi r^2 (or its cell); pieces sum to pi r^2.
#include <cstddef>

#include "geometry/detector_layout.h"

namespace quadsun {

inline constexpr int kBatchLanes = 8;

// out: n x 10 areas [mm^2] in Piece order (row-major). cx, cy: n spot centres [mm]; r >= 0.
void DiscPiecesBatch(size_t n, const double* cx, const double* cy, double r,
                     const DetectorLayout& layout, double* out);
// The portable path DiscPiecesBatch takes on machines without AVX-512: DiscPieces per spot (the
// same formulas, scalar std::acos); exposed so the tests cover it on every machine.
void DiscPiecesBatchPortable(size_t n, const double* cx, const double* cy, double r,
                             const DetectorLayout& layout, double* out);

}  // namespace quadsun
