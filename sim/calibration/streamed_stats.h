#pragma once
// Error-map statistics without holding the map: the same numbers as ComputeStats and
// FovAtAccuracy_deg on the whole map in memory, bit for bit, from passes over the points (a map
// file read back block by block, sim/calibration/errormap_stream.h).
//   mean, RMS, max, counts, FOV at accuracy: accumulated in index order in the first pass (the
//   in-memory order, so the sums round alike);
//   P95, P99.7 (nearest rank, k = ceil(q n) - 1): exact, by radix selection on the values'
//   order-preserving 64-bit keys — each pass counts the next 16 bits of the keys that share the
//   target's prefix found so far (65 536 counters per target), and once at most 2^20 candidates
//   are left they are collected and the k-th is selected among them. 2-3 passes for 10^6-10^9
//   points, at most 5; memory <= 4 x (0.5 MB + 8 MB) whatever the number of points.
#include <cstddef>
#include <cstdint>
#include <functional>

#include "sim/calibration/errormap.h"

namespace quadsun {

struct MapStats {
  ErrorStats fine, radius;
  double fov_at_accuracy_deg = 0;
};

// One block of points of a pass: error [deg] (NaN: no angle), fine-FOV flag, off-axis angle [deg].
using MapBlockVisitor =
    std::function<void(const double* error, const uint8_t* fine, const double* theta, size_t m)>;
// `pass(visit)` delivers every point once, in index order, as blocks to `visit`; it is called as
// many times as the selection needs (`passes`, may be null, receives the count).
MapStats StatsByPasses(const std::function<void(const MapBlockVisitor&)>& pass, double radius_deg,
                       double threshold_deg, int* passes = nullptr);

}  // namespace quadsun
