#pragma once
// Design trade studies: sweep a grid of sensor designs, and for each simulate an attitude grid,
// calibrate the chosen algorithm and measure the design.
//
// Axes (each a list of values; one value = fixed): pinhole diameter, height, gap, element size,
// saturation level U_sat (as a fraction of G; 0 = saturation off), noise sigma [V].
// Metrics per design (NaN for invalid designs, with the reason kept):
//   fine_fov_deg                  largest off-axis radius inside which every grid point is in fine
//                                 mode (3-4 lit)
//   total_fov_deg                 largest off-axis radius inside which every grid point lights an
//                                 element
//   mean/rms/max/p997_error_deg   angle error over the fine FOV (sim/calibration/errormap.h)
//   fov_at_accuracy_deg           largest radius with every angle under the target accuracy
//   sat_margin_1au, sat_margin_perihelion   U_sat / (peak element signal) - 1 at 1 AU and 0.983 AU
//   snr                           peak element signal / noise sigma
//   gap_gain                      (with gap_gain on) 1 - mean error of poly_gap / mean error of
//                                 poly: the paper's "accounting for gaps decreases the average
//                                 error" (its 15 %), per design
// Each design depends only on (scenario, design values, seed), so any slice of the grid (--shard)
// and any resumed run reproduce the unsharded, uninterrupted result exactly.
#include <atomic>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "models/processing/processor.h"
#include "sim/io/hdf5_stream.h"  // ParseShard
#include "sim/pipeline/scenario.h"

namespace quadsun {

struct TradeAxis {
  // diameter_mm, height_mm, gap_mm, element_size_mm, usat_fraction, noise_V; psd_length_mm (the
  // PSD's resistance length L, for a PSD scenario only)
  std::string name;
  std::vector<double> values;
};
// "min:max:n" or "v1,v2,..."; InputError naming the option otherwise.
TradeAxis ParseTradeAxis(const std::string& name, const std::string& spec,
                         const std::string& option = "");

inline const std::vector<std::string>& TradeMetricNames() {
  static const std::vector<std::string> k = {"fine_fov_deg",
                                             "total_fov_deg",
                                             "mean_error_deg",
                                             "rms_error_deg",
                                             "max_error_deg",
                                             "p997_error_deg",
                                             "fov_at_accuracy_deg",
                                             "sat_margin_1au",
                                             "sat_margin_perihelion",
                                             "snr",
                                             "gap_gain"};
  return k;
}

struct TradeSpec {
  std::vector<TradeAxis> axes;  // in order; design index is row-major (last axis fastest)
  Algorithm algorithm = Algorithm::kPoly;
  int grid_n = 101;
  double target_accuracy_deg = 0.1;
  bool gap_gain = false;      // also calibrate poly and poly_gap and report their ratio
  int shard = 0, shards = 1;  // this run computes designs q with q % shards == shard
  size_t NumDesigns() const;
  std::vector<double> DesignValues(size_t q) const;  // one value per axis
};

struct DesignResult {
  size_t index = 0;
  bool valid = false;
  std::string reason;           // why invalid
  std::vector<double> metrics;  // TradeMetricNames() order
};

struct TradeResult {
  TradeSpec spec;
  std::vector<DesignResult> designs;  // this shard's, by index
};

// Runs the designs of spec's shard not already in `done` (resume); calls `progress(done, total)`
// after each; stops early (returning what is done) when `stop` becomes true. `on_design` is called
// under a lock for each finished design (checkpointing).
TradeResult RunTrade(const Scenario& base, const TradeSpec& spec, int threads,
                     const std::vector<DesignResult>& done,
                     const std::function<void(size_t, size_t)>& progress,
                     const std::function<void(const DesignResult&)>& on_design,
                     const std::atomic<bool>& stop);

// The checkpoint of --resume (<out>.partial): a first line "# run <identity>", the run it belongs
// to (the stored scenario's digest and the study's options, TradeRunIdentity), then one line per
// finished design "index,valid,metric...,reason" (%.17g), appended as designs finish (they finish
// out of order, so the streams' rows_done mark does not fit; the run check is theirs:
// CheckSameRun's refusal).
std::string TradeRunIdentity(const Scenario& base, const TradeSpec& spec);
std::string DesignToLine(const DesignResult& d);
// Opens the checkpoint for appending. With `resume`, the designs it holds are read into `done`;
// a checkpoint of another run is refused (InputError naming the file), a missing one or one whose
// first line a kill cut is started afresh. Without `resume`, it is started afresh.
FILE* OpenCheckpoint(const std::string& path, const std::string& run, bool resume,
                     std::vector<DesignResult>& done);
std::vector<DesignResult> ReadCheckpoint(const std::string& path);  // the design lines

void WriteTradeHdf5(const std::string& path, const Scenario& base, const TradeResult& r);
void WriteTradeCsv(const std::string& path, const TradeResult& r);
// Heat maps of every metric over the first two axes with more than one value, plus the Pareto
// front of mean error against fine FOV; files <dir>/<metric>.png and <dir>/pareto.png.
void WriteTradePlots(const std::string& dir, const TradeResult& r);
// Merges shard files into one whose data equal an unsharded run's.
void MergeTradeFiles(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace quadsun
