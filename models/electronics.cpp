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
  if (saturation.enabled && !(std::isfinite(saturation.U_sat_V) && saturation.U_sat_V > 0)) {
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

Channels ApplyGainOffset(const ElectronicsParams& p, const Channels& U, double pedestal_V) {
  Channels V;
  for (int i = 0; i < 4; ++i) {
    const double g = p.gain_mismatch.enabled ? p.gain_mismatch.gains[i] : 1.0;
    const double o = p.dark_offset.enabled ? p.dark_offset.offsets_V[i] : 0.0;
    V[i] = g * U[i] + o + pedestal_V;
  }
  return V;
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

bool ApplyNoiseless(const ElectronicsParams& p, const Channels& U, double pedestal_V, Channels& V) {
  V = ApplyGainOffset(p, U, pedestal_V);
  return ApplySaturation(p.saturation, V);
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
                                 const double* normals4) {
  ElectronicsOutput out;
  out.saturated = ApplyNoiseless(p, U, pedestal_V, out.volts);
  if (normals4) ApplyNoise(p.noise, normals4, out.volts);
  ApplyAdc(p.adc, out);
  return out;
}

ElectronicsOutput RunElectronics(const ElectronicsParams& p, const Channels& U, double pedestal_V,
                                 uint64_t seed, uint64_t index) {
  double n[4];
  if (p.noise.enabled) CounterNormals(seed, index, 1, n);
  return RunElectronics(p, U, pedestal_V, p.noise.enabled ? n : nullptr);
}

}  // namespace quadsun
