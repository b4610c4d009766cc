#pragma once
// `quadsun errormap` in bounded memory: the map of a calibrated algorithm computed block by block
// (MapPoints, the fused forward model + flight algorithm) and written as it goes, like the
// streamed sweep (sim/pipeline/sweep_stream.h): the same chunked datasets, compression, shards, --resume.
// The values equal ComputeErrorMap's on the whole set, bit for bit, for any block size, thread
// count and shard split (tests/sim/calibration/errormap_stream_test.cpp).
//   File: alpha_x, alpha_y, error, estimate_alpha_x, estimate_alpha_y [deg], flags, status
//   [bits], fine [1]; config_toml, calibration_toml, stats_json; root attributes radius_deg,
//   threshold_deg, grid_shape (grids).
//   Statistics: by passes over the file's error and fine columns once the map is written (the
//   off-axis angles regenerated from the attitude set), exactly ComputeErrorMap's numbers
//   (sim/calibration/streamed_stats.h).
//   Preview: a grid's map for the PNGs is kept in memory at most preview_max points per axis
//   (every s-th column and row, s = ceil(n / preview_max)); a smaller grid is kept whole, so its
//   PNG is the whole map's.
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "sim/calibration/errormap.h"
#include "sim/calibration/streamed_stats.h"
#include "sim/io/hdf5_stream.h"
#include "sim/run/merge.h"

namespace quadsun {

// Grid points per axis kept for the PNGs: beyond the 900 x 760 picture's pixels.
inline constexpr size_t kPreviewMaxPerAxis = 1024;

struct ErrorMapStreamOptions {
  double radius_deg = 5.0, threshold_deg = 0.1;
  int threads = 0;
  Compression compression;
  // float32: error, estimate_alpha_x/y stored as floats; the statistics are computed from the
  // stored values (read back), so a file's stats_json describes the file.
  Precision precision = Precision::kFloat64;
  size_t block_points = size_t{1} << 18;  // rounded up to a multiple of kChunkRows
  std::string shard;                      // "i/N"; empty: the whole set
  bool resume = false;
  const std::atomic<bool>* stop = nullptr;
  size_t preview_max = kPreviewMaxPerAxis;  // per grid axis; 0: no preview
  std::function<void(const std::string& stage, size_t done, size_t total)> progress;
};

// Writes the map of `cal` over sc's attitude set (or shard) to `path` (HDF5) and returns its
// statistics with the preview (arrays of the kept grid points; empty without a grid).
// `resume` (may be null) receives what --resume found in the temporary file.
ErrorMap StreamErrorMap(const std::string& path, const Scenario& sc, const Calibration& cal,
                        const ErrorMapStreamOptions& o, ResumeInfo* resume = nullptr);

// The statistics of a map file's points (error, fine), the off-axis angles from `spec` (the
// points [shard.first, shard.first + rows)).
MapStats MapFileStats(const H5::Group& root, const AttitudeSpec& spec, const ShardInfo& shard,
                      double radius_deg, double threshold_deg, int* passes = nullptr);

// The preview of a map file (grids; nothing otherwise): its error, fine, flags, status and
// estimate columns at the kept points, as StreamErrorMap keeps them (the signals, not in the file,
// are zero: PNGs of the error only).
void ReadMapPreview(const H5::Group& root, const AttitudeSpec& spec, size_t preview_max,
                    ErrorMap& m);

// `quadsun merge` of error-map shards: the datasets concatenated (MergeSweepShards), the
// statistics recomputed over the whole map and written as stats_json; returns them. With `png`,
// also the error PNG of the merged map (grids), the unsharded run's picture.
ErrorMap MergeErrorMapShards(const std::vector<std::string>& inputs, const std::string& out,
                             int threads, const Compression& c, const std::string& png = "");

}  // namespace quadsun
