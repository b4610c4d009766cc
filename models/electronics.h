#pragma once
// Electronics: ideal element signals U_i [V] -> recorded signals, one stage per switch, in order
//   1. gain_mismatch, dark_offset, stray_light:   V_i = g_i U_i + o_i + p     (signs free: some
//      front ends invert and sit on a reference voltage, g_i < 0, o_i = V_ref)
//   2. saturation (reverse-bias limit) with crosstalk, paper eq. (18):
//        e_i = max(0, V_i - U_sat);   V_i' = min(V_i, U_sat) + k/2 (e_{i-1} + e_{i+1}),
//      neighbours around the ring A-B-C-D-A (A<->B, B<->C, C<->D, D<->A; none to the diagonal),
//      the rest (1 - k) e_i is lost. A channel pushed over U_sat by leaked signal is clipped again.
//      Compensation (processing) inverts this with eq. (19)-(26).
//   3. noise: white Gaussian, independent per sample and channel, sigma_i^2 = sigma^2 + q |V_i'|
//      (q the optional shot-like term [V]); drawn from (seed, sample index, channel),
//      models/random.h.
//   4. adc: v = round(clip(V, 0, FS) / lsb) * lsb, lsb = FS / (2^bits - 1); counts = v / lsb.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

namespace quadsun {

using Channels = std::array<double, 4>;  // A, B, C, D

struct GainMismatchParams {  // switch gain_mismatch
  bool enabled = false;
  Channels gains{1, 1, 1, 1};  // dimensionless
  static constexpr const char* kName = "gain_mismatch";
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("gains", gains, "");
  }
};
struct DarkOffsetParams {  // switch dark_offset
  bool enabled = false;
  Channels offsets_V{0, 0, 0, 0};
  static constexpr const char* kName = "dark_offset";
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("offsets_V", offsets_V, "V");
  }
};
struct SaturationParams {  // switch saturation (crosstalk k on top of it)
  bool enabled = false;
  double U_sat_V = 1.7;      // reverse-bias limit of one element
  double crosstalk_k = 0.0;  // fraction of the excess leaked, k/2 into each neighbour, in [0, 1)
  static constexpr const char* kName = "saturation";
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("U_sat_V", U_sat_V, "V");
    v("crosstalk_k", crosstalk_k, "");
  }
};
struct NoiseParams {  // switch noise
  bool enabled = false;
  double sigma_V = 0.002;  // white, per channel
  double shot_V = 0.0;     // shot-like term: variance += shot_V * |V|
  static constexpr const char* kName = "noise";
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("sigma_V", sigma_V, "V");
    v("shot_V", shot_V, "V");
  }
};
struct AdcParams {  // switch adc
  bool enabled = false;
  int bits = 12;
  double full_scale_V = 3.3;
  double Lsb_V() const { return full_scale_V / (std::ldexp(1.0, bits) - 1); }
  static constexpr const char* kName = "adc";
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("bits", bits, "");
    v("full_scale_V", full_scale_V, "V");
  }
};

struct ElectronicsParams {
  GainMismatchParams gain_mismatch;
  DarkOffsetParams dark_offset;
  SaturationParams saturation;
  NoiseParams noise;
  AdcParams adc;
  std::string Validate() const;
};

struct ElectronicsOutput {
  Channels volts{};                 // recorded signals [V]
  std::array<int32_t, 4> counts{};  // ADC counts (adc on), else 0
  bool saturated = false;           // some channel reached U_sat
  bool adc_clipped = false;
};

// Stage 1: gains, offsets, pedestal.
Channels ApplyGainOffset(const ElectronicsParams& p, const Channels& U, double pedestal_V);
// Stage 2, eq. (18). Returns whether any channel saturated.
bool ApplySaturation(const SaturationParams& p, Channels& V);
// Stages 1 and 2: the noiseless recorded signals V of ideal signals U (what every path of the forward
// model runs before the noise). Returns whether any channel saturated.
bool ApplyNoiseless(const ElectronicsParams& p, const Channels& U, double pedestal_V, Channels& V);
// Stage 3, with the point's four standard normals (models/random.h) ...
void ApplyNoise(const NoiseParams& p, const double* normals4, Channels& V);
// ... or drawing them from (seed, index).
void ApplyNoise(const NoiseParams& p, uint64_t seed, uint64_t index, Channels& V);
// Stage 4.
void ApplyAdc(const AdcParams& p, ElectronicsOutput& out);

ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 uint64_t seed, uint64_t index);
// The same with the point's normals already drawn (nullptr when noise is off).
ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 const double* normals4);

}  // namespace quadsun
