#pragma once
// Electronics: ideal element signals U_i [V] -> recorded signals, one stage per switch, in order
//   1. gain_mismatch, gain_temperature, dark_offset, dark_temperature, stray_light:
//        V_i = g_i (1 + tc (T - T_ref)) U_i + o_i + d_i 2^((T - T_dref) / doubling_K) + p(t)
//      g_i the gains (signs free), tc the gain's temperature coefficient [1/K], o_i the constant
//      offsets, d_i the dark offsets at T_dref doubling every doubling_K kelvin (dark current of a
//      Si photodiode doubles every ~8 K), p(t) the stray-light pedestal (models/irradiance.h); T the
//      sample's detector temperature (models/conditions.h)
//   2. saturation (reverse-bias limit) with crosstalk, paper eq. (18):
//        e_i = max(0, V_i - U_sat);   V_i' = min(V_i, U_sat) + k/2 (e_{i-1} + e_{i+1}),
//      neighbours around the ring A-B-C-D-A (A<->B, B<->C, C<->D, D<->A; none to the diagonal),
//      the rest (1 - k) e_i is lost. A channel pushed over U_sat by leaked signal is clipped again.
//      Compensation (processing) inverts this with eq. (19)-(26).
//   2b. inverted_output: V_i'' = reference_V - V_i' (an inverting transimpedance stage sitting on a
//      reference voltage); channel_swap: recorded channel i carries true channel m(i) (a harness
//      fault; m a permutation of A..D written "A=A,B=D,C=C,D=B", recorded=true).
//   2c. empirical: one or two signatures modelled from a recording's residual, a function of the
//      level, the sun direction, time, temperature, rate or another channel (models/empirical.h);
//      a multiplicative one scales the light's part of the signal, V_i - reference_V when the
//      output is inverted.
//   3. noise: white Gaussian, independent per sample and channel, sigma_i^2 = sigma^2 + q |V_i'|
//      (q the optional shot-like term [V]); drawn from (seed, sample index, channel),
//      models/random.h.
//   4. adc: v = round(clip(V, 0, FS) / lsb) * lsb, lsb = FS / (2^bits - 1); counts = v / lsb.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "geometry/simd.h"
#include "models/conditions.h"
#include "models/empirical.h"
#include "models/spot_role.h"

namespace quadsun {

struct GainMismatchParams {  // switch gain_mismatch
  bool enabled = false;
  Channels gains{1, 1, 1, 1};  // dimensionless
  static constexpr const char* kName = "gain_mismatch";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("gains", gains, "");
  }
};
struct GainTemperatureParams {  // switch gain_temperature
  bool enabled = false;
  double tc_per_K = 0.0;  // relative gain change per kelvin, |tc| < 0.1
  double T_ref_C = 25.0;  // temperature of unit gain [deg C]
  static constexpr const char* kName = "gain_temperature";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("tc_per_K", tc_per_K, "1/K");
    v("T_ref_C", T_ref_C, "degC");
  }
  double Factor(double T_C) const { return enabled ? 1 + tc_per_K * (T_C - T_ref_C) : 1.0; }
};
struct DarkOffsetParams {  // switch dark_offset
  bool enabled = false;
  Channels offsets_V{0, 0, 0, 0};
  static constexpr const char* kName = "dark_offset";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("offsets_V", offsets_V, "V");
  }
};
struct DarkTemperatureParams {  // switch dark_temperature
  bool enabled = false;
  Channels offsets_V{0, 0, 0, 0};  // dark offsets at T_ref_C
  double T_ref_C = 25.0;           // [deg C]
  double doubling_K = 8.0;         // the dark current doubles every doubling_K kelvin, > 0
  static constexpr const char* kName = "dark_temperature";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("offsets_V", offsets_V, "V");
    v("T_ref_C", T_ref_C, "degC");
    v("doubling_K", doubling_K, "K");
  }
  double Factor(double T_C) const { return std::exp2((T_C - T_ref_C) / doubling_K); }
};
struct SaturationParams {  // switch saturation (crosstalk k on top of it)
  bool enabled = false;
  double U_sat_V = 1.7;      // reverse-bias limit of one element
  double crosstalk_k = 0.0;  // fraction of the excess leaked, k/2 into each neighbour, in [0, 1)
  static constexpr const char* kName = "saturation";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("U_sat_V", U_sat_V, "V");
    v("crosstalk_k", crosstalk_k, "");
  }
};
struct InvertedOutputParams {  // switch inverted_output
  bool enabled = false;
  double reference_V = 3.3;  // V_recorded = reference_V - V, > 0
  static constexpr const char* kName = "inverted_output";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("reference_V", reference_V, "V");
  }
};
struct ChannelSwapParams {  // switch channel_swap
  bool enabled = false;
  std::string mapping = "A=A,B=B,C=C,D=D";  // recorded=true, each channel once on each side
  static constexpr const char* kName = "channel_swap";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("mapping", mapping, "");
  }
};
// The permutation of a mapping: m[recorded] = true channel (0..3). Empty string on success, else
// what is wrong with it.
std::string ParseChannelMapping(const std::string& text, std::array<int, 4>& m);
// The mapping's text of a permutation.
std::string ChannelMappingText(const std::array<int, 4>& m);

struct NoiseParams {  // switch noise
  bool enabled = false;
  double sigma_V = 0.002;  // white, per channel
  double shot_V = 0.0;     // shot-like term: variance += shot_V * |V|
  static constexpr const char* kName = "noise";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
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
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("bits", bits, "");
    v("full_scale_V", full_scale_V, "V");
  }
};

struct ElectronicsParams {
  GainMismatchParams gain_mismatch;
  GainTemperatureParams gain_temperature;
  DarkOffsetParams dark_offset;
  DarkTemperatureParams dark_temperature;
  SaturationParams saturation;
  InvertedOutputParams inverted_output;
  ChannelSwapParams channel_swap;
  EmpiricalParams empirical;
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

// Stage 1: gains, offsets, pedestal, at detector temperature T_C.
Channels ApplyGainOffset(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                         double T_C = kDefaultTemperature_C);
// Stage 2, eq. (18). Returns whether any channel saturated.
bool ApplySaturation(const SaturationParams& p, Channels& V);
// Stage 2b: polarity and harness.
void ApplyWiring(const ElectronicsParams& p, Channels& V);
// Stages 1, 2, 2b and 2c: the noiseless recorded signals V of ideal signals U (what every path of
// the forward model runs before the noise) for a sample with inputs `in` (its temperature, time,
// sun direction). Returns whether any channel saturated.
bool ApplyNoiseless(const ElectronicsParams& p, const Channels& U, double pedestal_V, Channels& V,
                    const SampleInputs& in = SampleInputs{});
// Stage 3, with the point's four standard normals (models/random.h) ...
void ApplyNoise(const NoiseParams& p, const double* normals4, Channels& V);
// ... or drawing them from (seed, index).
void ApplyNoise(const NoiseParams& p, uint64_t seed, uint64_t index, Channels& V);
// Stage 4.
void ApplyAdc(const AdcParams& p, ElectronicsOutput& out);

ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 uint64_t seed, uint64_t index,
                                 const SampleInputs& in = SampleInputs{});
// The same with the point's normals already drawn (nullptr when noise is off).
ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 const double* normals4, const SampleInputs& in = SampleInputs{});

// Stages 1-4 for n <= kBlockPoints samples at once in structure-of-arrays form (the sweeps' and
// maps' path, geometry/simd.h): U[i][k] the ideal signal of channel i of sample k, pedestal_V[k]
// and T_C[k] its pedestal and detector temperature, in[k] its inputs (read only with the
// empirical switch on: may be nullptr otherwise; in[k].at.T_C == T_C[k]), normals its four
// standard normals at normals[4 k + i] (nullptr: noise off). Sample k's outputs equal
// RunElectronics(p, U_k, pedestal_V[k], normals + 4 k, in[k]) bit for bit on every SIMD width: the
// same operations in the same order per lane. The empirical stage (a per-sample function of many
// inputs) runs sample by sample through RunElectronics.
struct ElectronicsBlock {
  alignas(64) double volts[4][kBlockPoints];
  alignas(64) int32_t counts[4][kBlockPoints];
  uint8_t saturated[kBlockPoints], adc_clipped[kBlockPoints];
};
// adc false: stages 1-2c and the noise only (with normals nullptr: ApplyNoiseless's values).
void RunElectronicsBlock(const ElectronicsParams& p, size_t n, const double (&U)[4][kBlockPoints],
                         const double* pedestal_V, const double* T_C, const SampleInputs* in,
                         const double* normals, ElectronicsBlock& out, bool adc = true);

}  // namespace quadsun
