#pragma once
// The flight algorithm: four signals -> spot position -> sun vector, with the calibrated constants.
//   1. (optional) saturation compensation, eq. (19)-(26)   models/processing/saturation_compensation.h
//   2. fine-mode check: 3 or 4 elements lit (paper sec. 2.1.2); otherwise no angle (flag kEstCoarse)
//   3. ratios, eq. (1)-(2)                                  models/processing/ratios.h
//   4. ratio -> position by the chosen algorithm:
//        poly      odd polynomial, eq. (13)-(14)
//        poly_gap  gap-corrected ratios, eq. (3)-(5), (12), iterated with the polynomial:
//                  x^(0) = P(x0);  x^(k+1) = P(x0_gc(x^(k)))  until |dx| < tol (iterations reported)
//        poly2d    2-D polynomial with cross terms (baseline)
//        lut       look-up table with bilinear interpolation (baseline)
//   5. sun vector from the spot centre c and h: s = normalise(-c_x / h, -c_y / h, 1)
// Depends on geometry only (the gap areas), as flight software would.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/detector_layout.h"
#include "geometry/simd.h"
#include "models/processing/lut.h"
#include "models/processing/polynomial.h"
#include "models/processing/ratios.h"
#include "models/processing/saturation_compensation.h"

namespace quadsun {

enum class Algorithm { kPoly, kPolyGap, kPoly2D, kLut };
const char* AlgorithmName(Algorithm a);
// Throws std::invalid_argument for an unknown name.
Algorithm ParseAlgorithm(const std::string& name);

struct Calibration {
  Algorithm algorithm = Algorithm::kPoly;
  // The sensor design the calibration was made for.
  DetectorLayout layout;
  double pinhole_diameter_mm = 1.0;
  double height_mm = 3.16;
  // The detector family, whose position formula the ratios are (models/detector.h).
  DetectorFamily family = DetectorFamily::kQuadrant;
  // Fitted maps (the one the algorithm uses is set).
  OddPolynomial poly;
  Poly2D poly2d;
  Lut lut;
  double k_G = 1.0;  // gap coefficient, eq. (12)
  int gap_max_iterations = 50;
  double gap_tol_mm = 1e-9;
  double lit_threshold_V = 0.01;
  SaturationCompensationParams compensation;
  FitReport fit;        // of the ratio -> position map
  size_t outliers = 0;  // calibration samples left out of the final fit
  std::string source;   // what it was calibrated from
  // What the calibration found doubtful (a constant on its search bound, a map that cannot fit the
  // data's shape), one line each; written to the calibration file and printed by calibrate.
  std::vector<std::string> warnings;
};

enum EstimateFlags : uint32_t {
  kEstDark = 1u << 0,                // sum <= 0 or non-finite: nothing lit
  kEstCoarse = 1u << 1,              // fewer than 3 elements lit: no fine angle
  kEstSaturated = 1u << 2,           // a channel at or above the saturation level
  kEstCompensated = 1u << 3,         // eq. (24)-(26) applied
  kEstCompensationFailed = 1u << 4,  // saturated, but the compensation's assumptions fail
  kEstNotConverged = 1u << 5,        // gap iteration or LUT inversion did not converge
};

struct Estimate {
  bool valid = false;
  Eigen::Vector3d sun = Eigen::Vector3d::UnitZ();
  double x_mm = 0, y_mm = 0;  // estimated spot centre
  double x0 = 0, y0 = 0;      // ratios used (gap-corrected for poly_gap)
  int lit = 0;
  int iterations = 0;  // gap iterations / LUT Newton steps
  uint32_t flags = 0;
};

Estimate Process(const Calibration& cal, const Channels& signals);

// Process over a block of n <= kBlockPoints samples, signals[i][k] channel i of sample k (the
// maps' path): entry k's valid, flags and sun equal Process(cal, signals_k)'s bit for bit. poly and
// poly2d without compensation run steps 2-4 as one vectorised body per SIMD width
// (geometry/simd.h: ratios, Horner evaluation of the polynomial in the same operation order as
// OddPolynomial::Eval and Poly2D::Eval); the other algorithms sample by sample through Process.
struct EstimateBlock {
  bool valid[kBlockPoints];
  uint32_t flags[kBlockPoints];
  Eigen::Vector3d sun[kBlockPoints];
};
void ProcessBlock(const Calibration& cal, size_t n, const double (&signals)[4][kBlockPoints],
                  EstimateBlock& out);

// Unsaturated sum expected at spot position (x, y) and incidence cos(theta): U_full cos(theta)
// (S_A + S_B + S_C + S_D) / (pi r^2) (the gap-aware U_max; quadsun's extension of eq. 21).
double ExpectedSum_V(const Calibration& cal, double x_mm, double y_mm, double cos_theta);

// The ten gap/element areas of a round spot of radius r at (x, y), in the form eq. (5) needs.
GapPieceAreas AreasAt(const DetectorLayout& layout, double x_mm, double y_mm, double r_mm);

// Angle between two directions [deg], accurate for small angles (atan2 of |a x b| and a . b).
double AngleBetween_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace quadsun
