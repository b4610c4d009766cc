#pragma once
// The whole forward model: sun direction -> four signals, as a fixed chain of the stages in
// models/optics.h -> models/irradiance.h -> models/electronics.h.
// With every switch off (cosine included) this is the paper's ideal model: U_i = G S_i / (pi r^2).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "geometry/detector_layout.h"
#include "models/conditions.h"
#include "models/detector.h"
#include "models/electronics.h"
#include "models/irradiance.h"
#include "models/optics.h"

namespace quadsun {

// An element is lit when it holds more than this fraction of the spot's area: a closed form on an
// element the spot misses leaves a rounding residue (~1e-19 mm^2) that must not count.
inline constexpr double kLitAreaFraction = 1e-12;

// Per-point status bits.
enum StatusBits : uint32_t {
  kStatusOk = 0,
  kStatusInvalidSun = 1u << 0,  // not a finite unit vector with sz > 0: nothing computed
  kStatusSpotOff = 1u << 1,     // no element lit (lit: see kLitAreaFraction)
  kStatusCoarse = 1u << 2,      // fewer than 3 elements lit (outside fine mode)
  kStatusSaturated = 1u << 3,   // some channel at U_sat
  kStatusAdcClipped = 1u << 4,  // some channel outside [0, FS] before the ADC
};

struct SensorConfig {
  DetectorFamily family() const { return detector.family; }
  DetectorParams detector;  // the family: the quadrant of `layout`, or a PSD (models/detector.h)
  DetectorLayout layout;
  OpticsParams optics;
  IrradianceParams irradiance;
  ElectronicsParams electronics;
  std::string Validate() const;  // first violated constraint, or empty
};

struct Sample {
  // Mean spot areas [mm^2] (solar-disc average). A PSD: A..D the electrode areas
  // (models/detector.h), the gap pieces 0, kOutside the spot's area off the active square.
  SpotPieces pieces;
  Channels ideal_V{};  // U_i before the electronics
  Channels volts{};    // recorded signals [V]
  std::array<int32_t, 4> counts{};
  Eigen::Vector2d spot_centre_D_mm = Eigen::Vector2d::Zero();
  double cos_theta = 0;
  int lit_elements = 0;  // elements holding more than kLitAreaFraction of the spot's area
  uint32_t status = kStatusOk;
};

// Tolerance on a unit sun vector's norm.
inline constexpr double kUnitNormTol = 1e-6;

// The forward model for one sun direction under conditions `at` (time, temperature); `index`
// seeds the noise with `seed`.
Sample Simulate(const SensorConfig& cfg, const Eigen::Vector3d& sun_S, uint64_t seed,
                uint64_t index, const Conditions& at = Conditions{});
// The same for n directions with indices index0.. (the sweep's path), conditions cond[k] (nullptr:
// the default conditions for all): a plain round pinhole goes through the vectorised area kernel
// (geometry/disc_area_batch.h) and the noise through the block normals (models/random.h). Sample k
// equals Simulate(cfg, sun[k], seed, index0 + k, cond[k]) bit for bit.
void SimulateMany(const SensorConfig& cfg, const Eigen::Vector3d* sun_S, size_t n, uint64_t seed,
                  uint64_t index0, Sample* out, const Conditions* cond = nullptr);

// The forward model over a block of n <= kBlockPoints directions in structure-of-arrays form (the
// sweeps' and maps' path: SimulateMany runs it and copies into Samples). Entry k equals the field
// of Simulate(cfg, sun[k], seed, index0 + k, cond[k]) bit for bit: areas through the batch kernel
// for a plain round pinhole (point by point otherwise), the electronics through
// RunElectronicsBlock. A direction not valid has status kStatusInvalidSun, NaN volts and zeros.
struct SampleBlock {
  size_t n = 0;
  alignas(64) double ideal_V[4][kBlockPoints];              // U_i
  alignas(64) double spot_mm[2][kBlockPoints];              // spot centre in the detector frame
  alignas(64) double areas_mm2[kBlockPoints * kNumPieces];  // n x 10 in Piece order
  ElectronicsBlock electronics;                             // volts, counts, saturated, adc_clipped
  uint32_t status[kBlockPoints];
  int32_t lit[kBlockPoints];
  const double (&volts() const)[4][kBlockPoints] { return electronics.volts; }
};
void SimulateBlock(const SensorConfig& cfg, const Eigen::Vector3d* sun_S, size_t n, uint64_t seed,
                   uint64_t index0, const Conditions* cond, SampleBlock& out);

// Ideal signals only (optics + irradiance, the angular response included), for fitting and
// processing.
Channels IdealSignals(const SensorConfig& cfg, const Eigen::Vector3d& sun_S,
                      SpotPieces* pieces = nullptr);
// The recorded signals without noise and ADC, the ideal signals scaled by `scale` (a per-sample
// intensity; 1 is the model itself): the forward model's per-point path (IdealSignals, which
// SimulateMany runs for every optics but the plain round pinhole) and its electronics stages 1-2
// (ApplyNoiseless, which RunElectronics runs). With scale 1 it equals Simulate with noise and ADC
// off: bit for bit on the per-point path, to the area kernels' agreement (~1e-15 relative) where
// Simulate takes the vectorised kernel. The truthless diagnosis fits directions with it one sample at
// a time, where the scalar kernel is the faster (147 vs 249 ns per call for a single point).
Channels NoiselessSignals(const SensorConfig& cfg, const Eigen::Vector3d& sun_S, double scale = 1,
                          const Conditions& at = Conditions{});
// NoiselessSignals for n directions at once, scale[k] and at[k] per direction: a plain round pinhole
// through the vectorised area kernel and the electronics block (stages 1-2c, RunElectronicsBlock
// without ADC: ApplyNoiseless's values), other optics point by point. Direction k's signals do not
// depend on n or on its place in the batch (the kernels pad partial blocks).
void NoiselessSignalsMany(const SensorConfig& cfg, const Eigen::Vector3d* sun_S,
                          const double* scale, const Conditions* at, size_t n, Channels* out);
// The stray-light pedestal the electronics add at time t [V] (0 with the switch off).
inline double Pedestal_V(const IrradianceParams& p, double t_s = 0) {
  return p.stray_light.enabled ? p.stray_light.At(t_s) : 0.0;
}

}  // namespace quadsun
