#pragma once
// Applying a calibration to a recording (quadsun process, the Python module's process): the flight
// algorithm of the calibration file on every sample, and, when the recording has sun vectors, the
// angle error of each sample and its statistics — errormap's scoring, on recorded data.
//   error_k   = angle between the estimated and the recorded sun vector [deg] (NaN: no angle)
//   fine      = the samples whose recorded signals have 3-4 elements above the calibration's lit
//               threshold (without a forward model the fine FOV is what the algorithm sees)
//   within R  = the samples whose true off-axis angle is <= R
// Statistics over each: mean, RMS, max, P95, P99.7 (nearest rank, sim/calibration/errormap.h) and
// the count of samples where the algorithm returned no angle. FOV at accuracy: the largest
// off-axis radius inside which every sample has an angle with error below the threshold.
#include <string>
#include <vector>

#include "models/processing/processor.h"
#include "sim/calibration/errormap.h"
#include "sim/io/recording.h"

namespace quadsun {

struct ProcessedRecording {
  std::vector<Estimate> estimates;  // one per sample
  std::vector<double> error_deg;    // NaN without an angle or without truth
  std::vector<uint8_t> fine;
  bool has_truth = false;
  ErrorStats fine_stats, radius_stats;
  double radius_deg = 5, threshold_deg = 0.1, fov_at_accuracy_deg = NAN;
};

ProcessedRecording ProcessRecording(const Calibration& cal, const Recording& rec, double radius_deg,
                                    double threshold_deg, int threads);

// Statistics as JSON text (the keys of errormap's, plus samples and has_truth).
std::string ProcessedStatsJson(const ProcessedRecording& p, const Calibration& cal,
                               const Recording& rec);
// Per-sample table: line, t, est_sun_x/y/z, est_alpha_x_deg, est_alpha_y_deg, lit, flags, and with
// truth sun_x/y/z, alpha_x_deg, alpha_y_deg, error_deg. CSV, or HDF5 (.h5: one dataset per column,
// the statistics and the calibration as string datasets), written atomically.
void WriteProcessed(const std::string& path, const ProcessedRecording& p, const Calibration& cal,
                    const Recording& rec);
// PNG (gnuplot): the error of each sample coloured over (alpha_x, alpha_y); for a line scan (one
// of the two angles constant) the error against the angle that varies. Needs truth.
void WriteProcessedPng(const std::string& path, const ProcessedRecording& p, const Recording& rec,
                       const std::string& title);

}  // namespace quadsun
