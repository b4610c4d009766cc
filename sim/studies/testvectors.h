#pragma once
// Flight-software test vectors: a deterministic set of cases with the inputs as the flight software
// sees them (volts, and ADC counts when the ADC is on) and the outputs the calibrated algorithm
// must give (ratios, gap-corrected ratios, spot position, sun vector, angles, validity flags).
// Cases (ids in this order): grid (11 x 11 over +-5 deg), random (40 directions, seeded, within
// +-15 deg), edge (16 directions on the fine-FOV boundary radius, 8 azimuths x 2 radii), saturated
// (16 directions with the scenario's sensor at U_sat = 0.6 G, crosstalk as configured or 0.1),
// out_of_fov (8 directions at 20-30 deg), dark (4 samples with no light: all channels at their
// dark level). Regenerating from the same scenario and calibration gives byte-identical files.
#include <string>
#include <vector>

#include "models/processing/processor.h"
#include "sim/pipeline/scenario.h"

namespace quadsun {

struct TestVector {
  std::string kind;
  Eigen::Vector3d sun_true = Eigen::Vector3d::UnitZ();
  Channels volts{};
  std::array<int32_t, 4> counts{};
  Ratios ratios, gap_ratios;
  Estimate estimate;
};

// Tolerances stated with the vectors, for an implementation in double precision.
struct TestVectorTolerances {
  double ratio = 1e-12;  // x0, y0
  double position_mm = 1e-9;
  double angle_deg = 1e-8;
};

std::vector<TestVector> MakeTestVectors(const Scenario& sc, const Calibration& cal);
void WriteTestVectorsCsv(const std::string& path, const Scenario& sc, const Calibration& cal,
                         const std::vector<TestVector>& v);
void WriteTestVectorsHdf5(const std::string& path, const Scenario& sc, const Calibration& cal,
                          const std::vector<TestVector>& v);
// A C header with static const arrays, numbers printed with %.17g (exact round trip).
void WriteTestVectorsHeader(const std::string& path, const Scenario& sc, const Calibration& cal,
                            const std::vector<TestVector>& v);

}  // namespace quadsun
