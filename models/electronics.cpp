#include "models/electronics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "models/random.h"

namespace quadsun {

std::string ElectronicsParams::Validate() const {
  std::ostringstream m;
  for (int i = 0; i < 4; ++i) {
    if (gain_mismatch.enabled &&
        !(std::isfinite(gain_mismatch.gains[i]) && gain_mismatch.gains[i] != 0)) {
      m << "effects.gain_mismatch.gains[" << i << "] must be finite and non-zero";
      return m.str();
    }
    if (dark_offset.enabled && !std::isfinite(dark_offset.offsets_V[i])) {
      m << "effects.dark_offset.offsets_V[" << i << "] must be finite";
      return m.str();
    }
  }
  std::array<int, 4> perm;
  const std::string mapping_error =
      channel_swap.enabled ? ParseChannelMapping(channel_swap.mapping, perm) : std::string();
  for (int i = 0; i < 4; ++i)
    if (dark_temperature.enabled && !std::isfinite(dark_temperature.offsets_V[i])) {
      m << "effects.dark_temperature.offsets_V[" << i << "] must be finite";
      return m.str();
    }
  if (gain_temperature.enabled && !(std::abs(gain_temperature.tc_per_K) < 0.1)) {
    m << "effects.gain_temperature.tc_per_K must satisfy |tc| < 0.1 /K (got "
      << gain_temperature.tc_per_K << ")";
  } else if (gain_temperature.enabled && !std::isfinite(gain_temperature.T_ref_C)) {
    m << "effects.gain_temperature.T_ref_C must be finite";
  } else if (dark_temperature.enabled &&
             !(std::isfinite(dark_temperature.doubling_K) && dark_temperature.doubling_K > 0)) {
    m << "effects.dark_temperature.doubling_K must be finite and > 0 (got "
      << dark_temperature.doubling_K << ")";
  } else if (dark_temperature.enabled && !std::isfinite(dark_temperature.T_ref_C)) {
    m << "effects.dark_temperature.T_ref_C must be finite";
  } else if (inverted_output.enabled &&
             !(std::isfinite(inverted_output.reference_V) && inverted_output.reference_V > 0)) {
    m << "effects.inverted_output.reference_V must be finite and > 0 (got "
      << inverted_output.reference_V << ")";
  } else if (const std::string e = ValidateEmpirical(empirical); !e.empty()) {
    m << e;
  } else if (!mapping_error.empty()) {
    m << "effects.channel_swap.mapping " << mapping_error;
  } else if (saturation.enabled && !(std::isfinite(saturation.U_sat_V) && saturation.U_sat_V > 0)) {
    m << "effects.saturation.U_sat_V must be finite and > 0 (got " << saturation.U_sat_V << ")";
  } else if (saturation.enabled && !(saturation.crosstalk_k >= 0 && saturation.crosstalk_k < 1)) {
    m << "effects.saturation.crosstalk_k must be in [0, 1) (got " << saturation.crosstalk_k << ")";
  } else if (noise.enabled && !(noise.sigma_V >= 0 && std::isfinite(noise.sigma_V))) {
    m << "effects.noise.sigma_V must be finite and >= 0 (got " << noise.sigma_V << ")";
  } else if (noise.enabled && !(noise.shot_V >= 0 && std::isfinite(noise.shot_V))) {
    m << "effects.noise.shot_V must be finite and >= 0 (got " << noise.shot_V << ")";
  } else if (adc.enabled && !(adc.bits >= 1 && adc.bits <= 24)) {
    m << "effects.adc.bits must be in [1, 24] (got " << adc.bits << ")";
  } else if (adc.enabled && !(adc.full_scale_V > 0 && std::isfinite(adc.full_scale_V))) {
    m << "effects.adc.full_scale_V must be finite and > 0 (got " << adc.full_scale_V << ")";
  }
  return m.str();
}

namespace {

// The permutation of "A=A,B=D,C=C,D=B" (four pairs recorded=true separated by commas, blanks
// ignored), without building any string: the forward model reads it for every sample.
bool MappingPermutation(const std::string& text, std::array<int, 4>& m) {
  char s[15];
  size_t n = 0;
  for (char c : text) {
    if (c == ' ' || c == '\t') continue;
    if (n == 15) return false;
    s[n++] = c;
  }
  if (n != 15) return false;
  m = {-1, -1, -1, -1};
  std::array<bool, 4> used{};
  for (int k = 0; k < 4; ++k) {
    const char rec = s[4 * k], eq = s[4 * k + 1], tru = s[4 * k + 2];
    if (eq != '=' || (k < 3 && s[4 * k + 3] != ',')) return false;
    if (rec < 'A' || rec > 'D' || tru < 'A' || tru > 'D') return false;
    if (m[rec - 'A'] >= 0 || used[tru - 'A']) return false;
    m[rec - 'A'] = tru - 'A';
    used[tru - 'A'] = true;
  }
  return true;
}

}  // namespace

std::string ParseChannelMapping(const std::string& text, std::array<int, 4>& m) {
  if (MappingPermutation(text, m)) return "";
  return "must be four pairs recorded=true of the channels A-D, each once on each side (a "
         "permutation), e.g. \"A=A,B=D,C=C,D=B\"; got \"" +
         text + "\"";
}

std::string ChannelMappingText(const std::array<int, 4>& m) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    if (i) s += ',';
    s += char('A' + i);
    s += '=';
    s += char('A' + m[i]);
  }
  return s;
}

Channels ApplyGainOffset(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                         double T_C) {
  Channels V;
  const double gt = p.gain_temperature.Factor(T_C);
  const double dt = p.dark_temperature.enabled ? p.dark_temperature.Factor(T_C) : 0.0;
  for (int i = 0; i < 4; ++i) {
    const double g = p.gain_mismatch.enabled ? p.gain_mismatch.gains[i] : 1.0;
    const double o = p.dark_offset.enabled ? p.dark_offset.offsets_V[i] : 0.0;
    const double d = p.dark_temperature.enabled ? p.dark_temperature.offsets_V[i] * dt : 0.0;
    V[i] = g * gt * U[i] + o + d + pedestal_V;
  }
  return V;
}

void ApplyWiring(const ElectronicsParams& p, Channels& V) {
  if (p.inverted_output.enabled)
    for (double& v : V) v = p.inverted_output.reference_V - v;
  if (p.channel_swap.enabled) {
    std::array<int, 4> m;
    if (!MappingPermutation(p.channel_swap.mapping, m)) return;  // refused by Validate
    const Channels t = V;
    for (int i = 0; i < 4; ++i) V[i] = t[m[i]];
  }
}

bool ApplySaturation(const SaturationParams& p, Channels& V) {
  if (!p.enabled) return false;
  Channels excess;
  bool any = false;
  for (int i = 0; i < 4; ++i) {
    excess[i] = std::max(0.0, V[i] - p.U_sat_V);
    any = any || excess[i] > 0;
  }
  if (!any) return false;
  for (int i = 0; i < 4; ++i) {
    const double leak = 0.5 * p.crosstalk_k * (excess[(i + 3) % 4] + excess[(i + 1) % 4]);
    V[i] = std::min(std::min(V[i], p.U_sat_V) + leak, p.U_sat_V);
  }
  return true;
}

bool ApplyNoiseless(const ElectronicsParams& p, const Channels& U, double pedestal_V, Channels& V,
                    const SampleInputs& in) {
  V = ApplyGainOffset(p, U, pedestal_V, in.at.T_C);
  const bool saturated = ApplySaturation(p.saturation, V);
  ApplyWiring(p, V);
  ApplyEmpirical(p.empirical, in, V,
                 p.inverted_output.enabled ? p.inverted_output.reference_V : 0.0);
  return saturated;
}

void ApplyNoise(const NoiseParams& p, const double* n, Channels& V) {
  if (!p.enabled) return;
  for (int i = 0; i < 4; ++i) {
    const double sigma =
        p.shot_V > 0 ? std::sqrt(p.sigma_V * p.sigma_V + p.shot_V * std::abs(V[i])) : p.sigma_V;
    V[i] += sigma * n[i];
  }
}

void ApplyNoise(const NoiseParams& p, uint64_t seed, uint64_t index, Channels& V) {
  if (!p.enabled) return;
  double n[4];
  CounterNormals(seed, index, 1, n);
  ApplyNoise(p, n, V);
}

void ApplyAdc(const AdcParams& p, ElectronicsOutput& out) {
  if (!p.enabled) return;
  const double lsb = p.Lsb_V();
  const double max_count = std::ldexp(1.0, p.bits) - 1;
  for (int i = 0; i < 4; ++i) {
    const double v = out.volts[i];
    if (v < 0 || v > p.full_scale_V) out.adc_clipped = true;
    const double c =
        std::clamp(std::nearbyint(std::clamp(v, 0.0, p.full_scale_V) / lsb), 0.0, max_count);
    out.counts[i] = static_cast<int32_t>(c);
    out.volts[i] = c * lsb;
  }
}

ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 const double* normals4, const SampleInputs& in) {
  ElectronicsOutput out;
  out.saturated = ApplyNoiseless(p, U, pedestal_V, out.volts, in);
  if (normals4) ApplyNoise(p.noise, normals4, out.volts);
  ApplyAdc(p.adc, out);
  return out;
}

ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 uint64_t seed, uint64_t index, const SampleInputs& in) {
  double n[4];
  if (p.noise.enabled) CounterNormals(seed, index, 1, n);
  return RunElectronics(p, U, pedestal_V, p.noise.enabled ? n : nullptr, in);
}

}  // namespace quadsun
