// RunElectronicsBlock (models/electronics.h): the electronics chain over a block of samples, one
// body compiled per SIMD width (geometry/simd.h). Built with -ffp-contract=off and
// -fno-trapping-math (models/CMakeLists.txt): no fused multiply-adds, so every lane computes
// exactly what the scalar stages compute; rounding (nearbyint) and comparisons vectorise.
#include <algorithm>
#include <cmath>

#include "models/electronics.h"

namespace quadsun {
namespace {

constexpr size_t B = kBlockPoints;

// The per-block constants of every stage, read once from the parameters.
struct Chain {
  double g[4], o[4], dto[4];
  bool dark_T;
  bool saturation;
  double U_sat, k;
  bool inverted;
  double reference;
  bool swap;
  std::array<int, 4> perm;
  bool noise;
  double sigma, shot;
  bool adc;
  double fs, lsb, max_count;
};

Chain ChainOf(const ElectronicsParams& p) {
  Chain c{};
  for (int i = 0; i < 4; ++i) {
    c.g[i] = p.gain_mismatch.enabled ? p.gain_mismatch.gains[i] : 1.0;
    c.o[i] = p.dark_offset.enabled ? p.dark_offset.offsets_V[i] : 0.0;
    c.dto[i] = p.dark_temperature.offsets_V[i];
  }
  c.dark_T = p.dark_temperature.enabled;
  c.saturation = p.saturation.enabled;
  c.U_sat = p.saturation.U_sat_V;
  c.k = p.saturation.crosstalk_k;
  c.inverted = p.inverted_output.enabled;
  c.reference = p.inverted_output.reference_V;
  c.swap = p.channel_swap.enabled && ParseChannelMapping(p.channel_swap.mapping, c.perm).empty();
  c.noise = p.noise.enabled;
  c.sigma = p.noise.sigma_V;
  c.shot = p.noise.shot_V;
  c.adc = p.adc.enabled;
  c.fs = p.adc.full_scale_V;
  c.lsb = p.adc.Lsb_V();
  c.max_count = std::ldexp(1.0, p.adc.bits) - 1;
  return c;
}

// The stages after the per-sample factors gt (gain temperature) and dt (dark temperature).
QUADSUN_ALWAYS_INLINE void Body(const Chain& c, size_t n, const double (&U)[4][B],
                                const double* ped, const double* gt, const double* dt,
                                const double* normals, ElectronicsBlock& out) {
  double(&V)[4][B] = out.volts;
  // 1. gains, offsets, pedestal: V = g gt U + o + d + p (ApplyGainOffset's order)
  for (int i = 0; i < 4; ++i)
    for (size_t k = 0; k < n; ++k) {
      const double d = c.dark_T ? c.dto[i] * dt[k] : 0.0;
      V[i][k] = c.g[i] * gt[k] * U[i][k] + c.o[i] + d + ped[k];
    }
  // 2. saturation with crosstalk, eq. (18) (ApplySaturation)
  for (size_t k = 0; k < n; ++k) out.saturated[k] = 0;
  if (c.saturation) {
    double e[4][B];
    for (int i = 0; i < 4; ++i)
      for (size_t k = 0; k < n; ++k) e[i][k] = std::max(0.0, V[i][k] - c.U_sat);
    for (size_t k = 0; k < n; ++k)
      out.saturated[k] = e[0][k] > 0 || e[1][k] > 0 || e[2][k] > 0 || e[3][k] > 0;
    for (int i = 0; i < 4; ++i) {
      const double* left = e[(i + 3) % 4];
      const double* right = e[(i + 1) % 4];
      for (size_t k = 0; k < n; ++k) {
        const double leak = 0.5 * c.k * (left[k] + right[k]);
        const double s = std::min(std::min(V[i][k], c.U_sat) + leak, c.U_sat);
        V[i][k] = out.saturated[k] ? s : V[i][k];
      }
    }
  }
  // 2b. wiring (ApplyWiring)
  if (c.inverted)
    for (int i = 0; i < 4; ++i)
      for (size_t k = 0; k < n; ++k) V[i][k] = c.reference - V[i][k];
  if (c.swap) {
    double t[4][B];
    for (int i = 0; i < 4; ++i) std::copy(V[i], V[i] + n, t[i]);
    for (int i = 0; i < 4; ++i) std::copy(t[c.perm[i]], t[c.perm[i]] + n, V[i]);
  }
  // 3. noise (ApplyNoise)
  if (normals && c.noise)
    for (int i = 0; i < 4; ++i)
      for (size_t k = 0; k < n; ++k) {
        const double sigma =
            c.shot > 0 ? std::sqrt(c.sigma * c.sigma + c.shot * std::abs(V[i][k])) : c.sigma;
        V[i][k] += sigma * normals[4 * k + i];
      }
  // 4. ADC (ApplyAdc)
  for (size_t k = 0; k < n; ++k) out.adc_clipped[k] = 0;
  if (c.adc) {
    for (int i = 0; i < 4; ++i)
      for (size_t k = 0; k < n; ++k) {
        const double v = V[i][k];
        out.adc_clipped[k] |= v < 0 || v > c.fs;
        const double q =
            std::clamp(std::nearbyint(std::clamp(v, 0.0, c.fs) / c.lsb), 0.0, c.max_count);
        out.counts[i][k] = static_cast<int32_t>(q);
        V[i][k] = q * c.lsb;
      }
  } else {
    for (int i = 0; i < 4; ++i) std::fill(out.counts[i], out.counts[i] + n, 0);
  }
}

using BodyFn = void (*)(const Chain&, size_t, const double (&)[4][B], const double*, const double*,
                        const double*, const double*, ElectronicsBlock&);

QUADSUN_TARGET_AVX512 void BodyAvx512(const Chain& c, size_t n, const double (&U)[4][B],
                                      const double* ped, const double* gt, const double* dt,
                                      const double* normals, ElectronicsBlock& out) {
  Body(c, n, U, ped, gt, dt, normals, out);
}
QUADSUN_TARGET_AVX2 void BodyAvx2(const Chain& c, size_t n, const double (&U)[4][B],
                                  const double* ped, const double* gt, const double* dt,
                                  const double* normals, ElectronicsBlock& out) {
  Body(c, n, U, ped, gt, dt, normals, out);
}
void BodyBaseline(const Chain& c, size_t n, const double (&U)[4][B], const double* ped,
                  const double* gt, const double* dt, const double* normals,
                  ElectronicsBlock& out) {
  Body(c, n, U, ped, gt, dt, normals, out);
}

}  // namespace

void RunElectronicsBlock(const ElectronicsParams& p, size_t n, const double (&U)[4][B],
                         const double* pedestal_V, const double* T_C, const SampleInputs* in,
                         const double* normals, ElectronicsBlock& out, bool adc) {
  if (p.empirical.enabled) {  // a per-sample function of many inputs: the scalar chain
    for (size_t k = 0; k < n; ++k) {
      const Channels Uk{U[0][k], U[1][k], U[2][k], U[3][k]};
      ElectronicsOutput e;
      if (adc) {
        e = RunElectronics(p, Uk, pedestal_V[k], normals ? normals + 4 * k : nullptr, in[k]);
      } else {
        e.saturated = ApplyNoiseless(p, Uk, pedestal_V[k], e.volts, in[k]);
        if (normals) ApplyNoise(p.noise, normals + 4 * k, e.volts);
      }
      for (int i = 0; i < 4; ++i) {
        out.volts[i][k] = e.volts[i];
        out.counts[i][k] = e.counts[i];
      }
      out.saturated[k] = e.saturated;
      out.adc_clipped[k] = e.adc_clipped;
    }
    return;
  }
  double gt[B], dt[B];
  for (size_t k = 0; k < n; ++k) {
    gt[k] = p.gain_temperature.Factor(T_C[k]);
    dt[k] = p.dark_temperature.enabled ? p.dark_temperature.Factor(T_C[k]) : 0.0;
  }
  Chain c = ChainOf(p);
  c.adc = c.adc && adc;
  static const BodyFn kBodies[] = {BodyBaseline, BodyAvx2, BodyAvx512};
  kBodies[static_cast<int>(ActiveSimd())](c, n, U, pedestal_V, gt, dt, normals, out);
}

}  // namespace quadsun
