#pragma once
// What a sweep will take, estimated before it starts, and the refusal when it cannot be done
// (simulate, errormap, conceal): one line naming the estimate and the limit, exit 2, no output.
//   points  from the attitude spec (grid nx*ny, cone, ground test, spin: duration x rate, an upper
//           bound as samples beyond max_off_axis are dropped; file: its rows once read)
//   memory  simulate streams (sim/pipeline/sweep_stream.h): one block, ~110 MB whatever the size, plus the
//           sun vectors and times of the kinds generated whole (spin, file: 40 B per point); an
//           error map streams too (sim/calibration/errormap_stream.h): ~250 MB with its PNG
//           preview and the statistics' selection
//   output  an upper bound: HDF5 uncompressed (232 B per point with areas, 152 B without, an
//           error map 49 B; gzip makes it 2-3x smaller on grids), CSV about 520 / 290 B per point
//   time    points x the measured whole-command cost per point on 2 cores (simulate with the
//           default gzip: 0.8 us with areas, 0.6 us without; bench/stream_bench; an error map
//           0.4 us)
// Refused unless `force`: more points than kMaxSweepPoints, more memory than the machine has
// available (MemAvailable), or an output larger than the free space of its file system.
#include <cstddef>
#include <string>

#include "sim/pipeline/attitudes.h"

namespace quadsun {

inline constexpr double kMaxSweepPoints = 1e9;  // beyond it: --force

struct SweepEstimate {
  double points = 0, memory_bytes = 0, output_bytes = 0, seconds = 0;
  std::string Summary() const;  // "4e+06 points, ~1 GB of memory, <= 928 MB of output, ~12 s"
};

// The points of shard "i/N" of a set of `points` (about points / N; `points` for no shard): what
// one run of a sharded sweep computes, and is estimated and refused by.
double ShardPoints(double points, const std::string& shard);

// The process's peak resident memory so far [MB] (getrusage's ru_maxrss; 0 when unavailable):
// what a run used, for reports and benchmarks.
double PeakResidentMemory_MB();

// Keeps freed blocks up to 64 MiB on the heap (glibc's mallopt: mmap threshold 64 MiB, trim
// threshold 256 MiB), called first in a program's main: repeated calibrations, maps and the
// diagnosis' residual vectors and Jacobians otherwise mmap and fault fresh pages for every
// temporary until glibc's own threshold has adapted. Measured on the diagnosis of a 60 000-sample
// spin: 2.11 s in a process without it (the bench, until 2026-12-19), 1.68-1.74 s with it, as
// the CLI, which had it; 600 000 samples 30.8 -> 28 s, peak memory unchanged (872 MB).
void KeepLargeFreedBlocks();

enum class SweepJob { kSimulate, kErrorMap };
// errormap without --calibration first calibrates on the scenario's own set, held in memory:
// measured 892 MB and 24.7 s for 2000 x 2000 (poly), 234 MB and 4.0 s for 1000 x 1000.
inline constexpr double kSelfCalibrationBytesPerPoint = 230, kSelfCalibrationSecondsPerPoint = 6e-6;
SweepEstimate EstimateSweep(const AttitudeSpec& spec, double points, SweepJob job, bool areas,
                            const std::string& out_path);

// InputError naming the estimate and the exceeded limit; nothing when it fits or `force`.
void CheckSweepResources(const SweepEstimate& e, const std::string& out_path, bool force);

// Bytes of memory the system says are available (MemAvailable), 0 when unknown.
double AvailableMemoryBytes();

}  // namespace quadsun
