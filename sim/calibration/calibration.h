#pragma once
// Calibration: fit the flight algorithm's constants (polynomial coefficients, k_G, U_max, U_sat, k)
// from a calibration set with truth, simulated or recorded; calibration files (TOML) in and out.
//
// Method, for a set of (sun_S, A..D) samples and the design (layout, d, h):
//  1. saturation level (when compensating): the plateau of the largest channel values less 5 noise
//     sigma, or given; unsaturated samples have no channel at or above it.
//  2. U_max: mean sum over unsaturated samples with 3-4 elements lit; an element is lit above
//     lit_fraction (2 %) of U_max — at 2 V and 2 mV noise that is 15 sigma, so noise never lights
//     an element in thousands of samples (0.5 %, 4 sigma, did in a 14 641-point grid).
//  3. true spot centres c = -h (sx/sz, sy/sz); the map ratio -> position fitted by least squares:
//     poly pools (x0, c_x) and (y0, c_y); poly_gap the same on gap-corrected ratios at the true
//     positions, with k_G chosen by golden-section search (log scale, [0.25, 8]) to minimise the
//     mean angle error of the iterated algorithm on the set; poly2d fits both axes with cross
//     terms; lut tabulates the ratios on the calibration grid (which must be rectilinear in spot
//     position).
//     U_full (for the gap-aware sum): mean of sum / (cos(theta) sum(S_i) / (pi r^2)) over the same.
//  4. k (compensating): golden-section search on [0, 0.6] minimising the mean angle error of the
//     compensated saturated samples.
// Bad calibration sets (too few fine samples, all dark, non-finite, an order the data cannot
// support, no saturated samples to fit k) throw InputError with a one-line reason.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "models/processing/processor.h"
#include "models/sensor_model.h"
#include "sim/pipeline/scenario.h"

namespace quadsun {

struct CalibrationSet {
  std::vector<Eigen::Vector3d> sun;  // truth, sensor frame
  std::vector<Channels> signals;
  std::string source;
};

struct CalibrationOptions {
  Algorithm algorithm = Algorithm::kPoly;
  int order = 7;                  // odd polynomial (poly, poly_gap)
  int order_2d = 5;               // poly2d
  bool compensate = false;        // fit the saturation compensation
  bool gap_aware_sum = false;     // compensate with U_max at the estimated position (processor.h)
  double saturation_level_V = 0;  // 0: estimate from the data
  double k = -1;                  // < 0: fit
  double k_G = -1;                // < 0: fit (poly_gap)
  double lit_fraction = 0.02;     // lit threshold as a fraction of U_max
};

struct Design {
  DetectorLayout layout;
  double pinhole_diameter_mm = 1.0, height_mm = 3.16;
  DetectorFamily family = DetectorFamily::kQuadrant;  // its position formula (models/detector.h)
  static Design Of(const SensorConfig& c) {
    return {c.layout, c.optics.pinhole.diameter_mm, c.optics.pinhole.height_mm, c.detector.family};
  }
};

Calibration Calibrate(const CalibrationSet& set, const Design& design,
                      const CalibrationOptions& opt);

// The scenario's attitude set simulated with noise seed `seed`, as a calibration set (truth kept).
CalibrationSet SimulateCalibrationSet(const Scenario& sc, uint64_t seed, int threads);

// Mean angle error [deg] of `cal` over the fine-mode samples of `set` (diagnostic for fitting).
double MeanAngleError_deg(const Calibration& cal, const CalibrationSet& set,
                          size_t* used = nullptr);
// Its parts, for a set seen block by block: adds the angle errors of the samples that get an angle
// to `sum` (in sample order) and their count to `used`; the mean is sum / used.
void AddAngleErrors(const Calibration& cal, const CalibrationSet& set, double& sum, size_t& used);

// ParseAlgorithm with its error ("algorithm must be one of ...") as an InputError prefixed by
// `where`: "file:line: ", or "--" for the command-line option ("--algorithm must be one of ...").
Algorithm AlgorithmNamed(const std::string& name, const std::string& where);

std::string CalibrationToToml(const Calibration& cal);
Calibration ReadCalibration(const std::string& path);
// The same from the file's text (`name` stands for the file in messages).
Calibration ParseCalibration(const std::string& text, const std::string& name);
// InputError when the calibration was made for another design than `design`.
void CheckDesign(const Calibration& cal, const Design& design, const std::string& cal_path);

}  // namespace quadsun
