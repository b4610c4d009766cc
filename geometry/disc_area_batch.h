#pragma once
// Vectorised exact areas for many discs of one radius on one detector (the sweep's inner loop).
//
// The same closed form as geometry/disc_area.h (corner function over the 16 grid corners), written
// over blocks of 8 spots: per spot up to 8 inverse cosines (glibc's libmvec vector acos, <= 4 ulp),
// 8 square roots, 16 corner terms, 9 cells, all lanes of a vector at once. Built as
// AVX-512 intrinsics (8 lanes, libmvec's vector acos) or AVX2 (the same formulas 4 lanes at a
// time, libmvec's AVX2 acos), by the SIMD level in use (geometry/simd.h, chosen from the CPU at
// start-up); elsewhere a portable scalar path with the same formulas. A line all spots of a vector
// lie beyond (|w| = 1) takes no acos, and its corners no inside formula: T(+-1) is exactly 0 or
// pi, which libmvec's acos is checked at start-up to return (else the skip is off), so the numbers
// are those of computing it.
// The widths differ in acos only (<= 4 ulp each): their areas agree to ~1e-16 of pi r^2.
// Every spot is computed by the full-width block code — a partial block is padded — so a spot's
// areas do not depend on where it falls in a batch or on the thread count.
// Guarantees as DiscPieces: no area below 0 or above pi r^2 (or its cell); pieces sum to pi r^2.
#include <cstddef>

#include "geometry/detector_layout.h"
#include "geometry/simd.h"

namespace quadsun {

inline constexpr int kBatchLanes = 8;

// out: n x 10 areas [mm^2] in Piece order (row-major). cx, cy: n spot centres [mm]; r >= 0.
void DiscPiecesBatch(size_t n, const double* cx, const double* cy, double r,
                     const DetectorLayout& layout, double* out);
// The same at a given SIMD level (above what the CPU has: the widest it has), for tests and
// benchmarks.
void DiscPiecesBatchAt(SimdLevel level, size_t n, const double* cx, const double* cy, double r,
                       const DetectorLayout& layout, double* out);
// The portable path DiscPiecesBatch takes on machines without AVX2: DiscPieces per spot (the
// same formulas, scalar std::acos); exposed so the tests cover it on every machine.
void DiscPiecesBatchPortable(size_t n, const double* cx, const double* cy, double r,
                             const DetectorLayout& layout, double* out);

}  // namespace quadsun
