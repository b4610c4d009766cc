#pragma once
// Sweep runner: the forward model over an attitude set, OpenMP over points. Each point depends only
// on (config, sun, seed, index), so results are bit-identical whatever the thread count.
#include <cstdint>
#include <vector>

#include "models/sensor_model.h"
#include "sim/attitudes.h"

namespace quadsun {

// Structure of arrays, one entry per point.
struct SweepResults {
  size_t n = 0;
  std::vector<double> areas_mm2;  // n x 10, pieces in Piece order
  std::vector<double> ideal_V;    // n x 4
  std::vector<double> signals_V;  // n x 4
  std::vector<int32_t> counts;    // n x 4 (ADC on)
  std::vector<double> spot_mm;    // n x 2, spot centre in the detector frame
  std::vector<uint32_t> status;   // n
  std::vector<int32_t> lit;       // n
};

// threads <= 0: OpenMP's default. `store_areas` false skips the per-point areas.
SweepResults RunSweep(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                      bool store_areas = true);

}  // namespace quadsun
