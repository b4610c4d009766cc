#pragma once
// Error maps: the angle error of a calibrated algorithm at every point of an attitude set, and its
// statistics.
//   error = angle between the estimated and the true sun vector [deg]
//   fine FOV = points where 3-4 elements' ideal signals (forward model, before noise and
//   saturation) exceed the calibration's lit threshold — the paper's working region as the
//   calibrated algorithm sees it; statistics over it and over the points within a user-given
//   off-axis radius: mean, RMS, max, 95th and 99.7th percentiles (nearest-rank), and the count of
//   fine points where the algorithm returned no angle (e.g. compensation assumptions failing). FOV
//   at accuracy: the largest off-axis radius R such that every point with off-axis angle <= R has
//   an angle with error below the threshold (the largest centred disc of the sky).
#include <string>
#include <vector>

#include "models/processing/processor.h"
#include "sim/calibration/calibration.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace quadsun {

struct ErrorStats {
  size_t n = 0, failed = 0;
  double mean = NAN, rms = NAN, max = NAN, p95 = NAN, p997 = NAN;
};
ErrorStats ComputeStats(std::vector<double> errors, size_t failed);
// The same on `errors` itself, which it reorders (no copy: repeated maps reuse the buffer).
ErrorStats ComputeStatsInPlace(std::vector<double>& errors, size_t failed);

struct ErrorMap {
  DetectorFamily family = DetectorFamily::kQuadrant;  // whose ratio formula the x0, y0 maps use
  AttitudeSet set;
  SweepResults sweep;
  BigVector<double> error_deg;  // NaN where no angle
  BigVector<uint32_t> est_flags;
  BigVector<double> est_alpha_x, est_alpha_y;  // [deg]
  BigVector<uint8_t> fine;                     // forward model: 3-4 lit
  ErrorStats fine_stats, radius_stats;
  double radius_deg = 5.0, threshold_deg = 0.1, fov_at_accuracy_deg = 0;
  // Points the statistics cover: set.Size() for a map in memory; the whole set (or shard) for a
  // streamed map, whose arrays are only its preview (errormap_stream.h).
  size_t points = 0;
  std::string shard;               // "i/N" for a shard's map; empty otherwise
  AttitudeSpec source_attitudes;   // what `set` was generated from (reused while unchanged)
  BigVector<double> off_axis_deg;  // OffAxis_deg of set.sun, computed from off_axis_source
  AttitudeSpec off_axis_source;
  std::vector<double> scratch_fine, scratch_radius;  // the statistics' buffers (reused)
};

// The error map's policy, one for the CLI and the Python module:
//  - the statistics' radius and threshold must be > 0 (`prefix` spells the parameters as the
//    caller's user writes them: "--" for the CLI, "" for Python);
//  - a given calibration must be of the scenario's design (CheckDesign; `source` names it);
//  - without one, the map calibrates itself on the scenario's own attitude set with an independent
//    noise seed (seed + 1), so the map is held out from its calibration.
void CheckMapLimits(double radius_deg, double threshold_deg, const std::string& prefix);
Calibration MapCalibration(const Scenario& sc, const Calibration* given, const std::string& source,
                           const CalibrationOptions& self_options, int threads);

ErrorMap ComputeErrorMap(const Scenario& sc, const Calibration& cal, double radius_deg,
                         double threshold_deg, int threads);
// The same into `m`, reusing its storage (repeated maps, trade studies: no fresh memory per call).
void ComputeErrorMapInto(const Scenario& sc, const Calibration& cal, double radius_deg,
                         double threshold_deg, int threads, ErrorMap& m);

// The fused pass of a map over sun[0, n) with noise indices index0..: forward model, flight
// algorithm, error; the columns receive n values each (signals 4 per point; any may be null).
struct MapColumns {
  double* signals_V = nullptr;
  uint32_t* status = nullptr;
  double* error_deg = nullptr;
  uint32_t* est_flags = nullptr;
  double *est_alpha_x = nullptr, *est_alpha_y = nullptr;
  uint8_t* fine = nullptr;
};
void MapPoints(const Scenario& sc, const Calibration& cal, const Eigen::Vector3d* sun, size_t n,
               uint64_t index0, int threads, const MapColumns& out);

// The largest off-axis radius inside which every point of `m` has an angle with error below
// `threshold_deg` (the map's own fov_at_accuracy_deg, for another threshold).
double FovAtAccuracy_deg(const ErrorMap& m, double threshold_deg);

// Statistics as JSON text (the map's file is written by StreamErrorMap, errormap_stream.h).
std::string ErrorMapStatsJson(const ErrorMap& m, const std::string& algorithm);
std::string ErrorMapStatsJson(const ErrorMap& m, const Calibration& cal);
// The error PNG's title: "<scenario>: angle error, <algorithm> (fine FOV boundary in black)".
std::string ErrorMapPngTitle(const std::string& scenario_name, const std::string& algorithm);
// PNG heat map with gnuplot (axes and colour bar in degrees, fine-FOV boundary drawn); grid
// attitude sets only. `field` is "error" or one of "A","B","C","D","x0","y0".
void WriteMapPng(const std::string& path, const ErrorMap& m, const std::string& field,
                 const std::string& title);

}  // namespace quadsun
