#pragma once
// `quadsun simulate` in bounded memory: the attitude set is generated, simulated and written block
// by block (block_points at a time, the batch engine in parallel within a block), so the memory a
// sweep holds does not grow with its size — except for the kinds generated whole (spin, file:
// their sun vectors and times, 40 B per point, stay in memory).
//   HDF5: the sweep file's datasets (SweepFileLayout: one list, also WriteHdf5's) pre-sized and
//   written chunk by chunk (sim/io/hdf5_stream.h). The datasets' values are those of WriteHdf5 on
//   the whole set, bit for bit, for any block size and thread count
//   (tests/sim/pipeline/sweep_stream_test.cpp).
//   CSV: the header, then each block's rows appended — the same text as WriteCsv.
// Both go to "<path>.tmp", renamed when complete (HDF5: `complete` = 1 written last).
//
// Shards (--shard i/N, HDF5): the points [first, first + count) of ShardRange, with the attributes
// of WriteShardInfo; noise and attitudes are the whole set's (indexed by the global point index),
// so `quadsun merge` of all N shards gives the unsharded file's datasets.
// Resume (--resume, HDF5): after every block the file is flushed and `rows_done` set; a run
// stopped (signal, kill, power) leaves "<path>.tmp", and --resume continues it from rows_done when
// its stored scenario and run options equal this run's (else a one-line refusal).
#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

#include "sim/io/hdf5_stream.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace quadsun {

struct StreamOptions {
  int threads = 0;
  bool store_areas = true;
  Compression compression;
  // float32: areas, ideal, signals and spot_centre stored as floats (HDF5; sim/io/hdf5_stream.h).
  Precision precision = Precision::kFloat64;
  size_t block_points = size_t{1} << 18;    // rounded up to a multiple of kChunkRows
  std::string shard;                        // "i/N"; empty: the whole set
  bool resume = false;                      // continue "<path>.tmp" (HDF5)
  const std::atomic<bool>* stop = nullptr;  // checked after each block: Interrupted, tmp kept
  std::function<void(size_t done, size_t total)> progress;  // after each block; may be empty
  // Called with each block as it is simulated (k0: its first global index); may be empty.
  std::function<void(size_t k0, const AttitudeSet&, const SweepResults&)> on_block;
};

struct StreamSummary {
  size_t points = 0, fine = 0, saturated = 0;  // in this file (the shard's points when sharded)
  ResumeInfo resume;  // rows found done in the temporary file, or why it was not continued
  ShardInfo shard;
};

// Simulates sc's attitude set (or its shard) into `path` (.h5/.hdf5 or .csv).
StreamSummary StreamSimulate(const std::string& path, const Scenario& sc, const StreamOptions& opt);

}  // namespace quadsun
