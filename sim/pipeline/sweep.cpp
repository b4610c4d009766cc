#include "sim/pipeline/sweep.h"

#include <omp.h>

#include <algorithm>

#include "sim/pipeline/cancel.h"

namespace quadsun {

SweepResults RunSweep(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                      bool store_areas, size_t index0) {
  SweepResults r;
  RunSweepInto(cfg, set, seed, threads, store_areas, index0, r);
  return r;
}

void RunSweepInto(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                  bool store_areas, size_t index0, SweepResults& r) {
  r.n = set.Size();
  const size_t n = r.n;
  r.areas_mm2.resize(store_areas ? n * kNumPieces : 0);
  r.ideal_V.resize(n * 4);
  r.signals_V.resize(n * 4);
  r.counts.resize(n * 4);
  r.spot_mm.resize(n * 2);
  r.status.resize(n);
  r.lit.resize(n);
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  const std::vector<Channels> rates = EmpiricalUsesRate(cfg.electronics.empirical)
                                          ? SignalRates(cfg, set, nt)
                                          : std::vector<Channels>{};
  constexpr long long kChunk = 256;  // points per task; results do not depend on it
  const long long chunks = (static_cast<long long>(n) + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) num_threads(nt)
  for (long long c = 0; c < chunks; ++c) {
    if (CancelRequested()) continue;  // sim/pipeline/cancel.h: thrown after the loop
    const size_t k0 = static_cast<size_t>(c * kChunk), m = std::min<size_t>(kChunk, n - k0);
    Conditions at[kChunk];
    for (size_t j = 0; j < m; ++j) {
      at[j] = set.At(k0 + j);
      if (!rates.empty()) at[j].rate_V_s = rates[k0 + j];
    }
    SampleBlock b;
    for (size_t b0 = 0; b0 < m; b0 += kBlockPoints) {
      const size_t bn = std::min(kBlockPoints, m - b0), kb = k0 + b0;
      SimulateBlock(cfg, set.sun.data() + kb, bn, seed, index0 + kb, at + b0, b);
      if (store_areas)
        std::copy(b.areas_mm2, b.areas_mm2 + bn * kNumPieces, &r.areas_mm2[kb * kNumPieces]);
      for (size_t j = 0; j < bn; ++j) {
        const size_t k = kb + j;
        for (int i = 0; i < 4; ++i) {
          r.ideal_V[k * 4 + i] = b.ideal_V[i][j];
          r.signals_V[k * 4 + i] = b.electronics.volts[i][j];
          r.counts[k * 4 + i] = b.electronics.counts[i][j];
        }
        r.spot_mm[k * 2] = b.spot_mm[0][j];
        r.spot_mm[k * 2 + 1] = b.spot_mm[1][j];
        r.status[k] = b.status[j];
        r.lit[k] = b.lit[j];
      }
    }
  }
  ThrowIfCancelled();
}

std::vector<Channels> SignalRates(const SensorConfig& cfg, const AttitudeSet& set, int threads) {
  const size_t n = set.Size();
  if (set.t_s.size() != n || n < 3) return std::vector<Channels>(n, Channels{0, 0, 0, 0});
  SensorConfig before = cfg;
  before.electronics.empirical.enabled = false;
  std::vector<Channels> V(n);
  constexpr long long kChunk = 256;
  const long long chunks = (static_cast<long long>(n) + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : omp_get_max_threads())
  for (long long c = 0; c < chunks; ++c) {
    const size_t k0 = static_cast<size_t>(c * kChunk), m = std::min<size_t>(kChunk, n - k0);
    Conditions at[kChunk];
    double scale[kChunk];
    for (size_t j = 0; j < m; ++j) at[j] = set.At(k0 + j), scale[j] = 1;
    NoiselessSignalsMany(before, set.sun.data() + k0, scale, at, m, V.data() + k0);
  }
  return SignalRatesAlong(V, std::vector<double>(set.t_s.begin(), set.t_s.end()));
}

Recording AsRecording(const AttitudeSet& set, const SweepResults& r, const std::string& path) {
  Recording rec;
  rec.path = path;
  std::vector<double>* temp_C = set.HasTemperature() ? &rec.aux["temp_C"] : nullptr;
  for (size_t k = 0; k < r.n; ++k) {
    rec.sun.push_back(set.sun[k]);
    if (k < set.t_s.size()) rec.t_s.push_back(set.t_s[k]);
    rec.signals.push_back({r.signals_V[4 * k], r.signals_V[4 * k + 1], r.signals_V[4 * k + 2],
                           r.signals_V[4 * k + 3]});
    rec.line.push_back(static_cast<int>(k));
    if (temp_C) temp_C->push_back(set.At(k).T_C);
  }
  return rec;
}

}  // namespace quadsun
