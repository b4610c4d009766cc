#pragma once
// Sweep runner: the forward model over an attitude set, OpenMP over points. Each point depends only
// on (config, sun, seed, index), so results are bit-identical whatever the thread count.
#include <cstdint>
#include <vector>

#include "models/sensor_model.h"
#include "sim/io/recording.h"
#include "sim/pipeline/attitudes.h"
#include "sim/pipeline/big_vector.h"

namespace quadsun {

// Structure of arrays, one entry per point.
struct SweepResults {
  size_t n = 0;
  BigVector<double> areas_mm2;  // n x 10, pieces in Piece order
  BigVector<double> ideal_V;    // n x 4
  BigVector<double> signals_V;  // n x 4
  BigVector<int32_t> counts;    // n x 4 (ADC on)
  BigVector<double> spot_mm;    // n x 2, spot centre in the detector frame
  BigVector<uint32_t> status;   // n
  BigVector<int32_t> lit;       // n
};

// threads <= 0: OpenMP's default. `store_areas` false skips the per-point areas. `index0`: the
// index of the set's first point in a larger sweep (its noise is drawn from (seed, index0 + k)),
// so a sweep run block by block equals the sweep run whole, except with an empirical rate term
// (models/empirical.h), whose rates are differences along the set given: such a sweep must be run
// whole (the streamed sweep does so).
SweepResults RunSweep(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                      bool store_areas = true, size_t index0 = 0);
// The same into `r`, reusing its storage (the streamed sweep's blocks: no fresh pages per block).
void RunSweepInto(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                  bool store_areas, size_t index0, SweepResults& r);

// The time derivative of every sample's noiseless signals before the empirical stage [V/s]:
// central differences along the set's time stamps, one-sided at its ends, 0 where the times do not
// advance or the set has none (what the empirical rate term reads, Conditions::rate_V_s).
std::vector<Channels> SignalRates(const SensorConfig& cfg, const AttitudeSet& set, int threads);

// A sweep as a recording (sun vectors, times, recorded signals): what `quadsun conceal` writes and
// the diagnosis tests read back without a file. `path` names it in messages.
Recording AsRecording(const AttitudeSet& set, const SweepResults& r, const std::string& path);

}  // namespace quadsun
