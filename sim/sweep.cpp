#include "sim/sweep.h"

#include <omp.h>

namespace quadsun {

SweepResults RunSweep(const SensorConfig& cfg, const AttitudeSet& set, uint64_t seed, int threads,
                      bool store_areas) {
  SweepResults r;
  r.n = set.Size();
  const size_t n = r.n;
  if (store_areas) r.areas_mm2.resize(n * kNumPieces);
  r.ideal_V.resize(n * 4);
  r.signals_V.resize(n * 4);
  r.counts.resize(n * 4);
  r.spot_mm.resize(n * 2);
  r.status.resize(n);
  r.lit.resize(n);
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(nt)
  for (long long k = 0; k < static_cast<long long>(n); ++k) {
    const Sample s = Simulate(cfg, set.sun[k], seed, static_cast<uint64_t>(k));
    if (store_areas)
      for (int i = 0; i < kNumPieces; ++i) r.areas_mm2[k * kNumPieces + i] = s.pieces.area_mm2[i];
    for (int i = 0; i < 4; ++i) {
      r.ideal_V[k * 4 + i] = s.ideal_V[i];
      r.signals_V[k * 4 + i] = s.volts[i];
      r.counts[k * 4 + i] = s.counts[i];
    }
    r.spot_mm[k * 2] = s.spot_centre_D_mm.x();
    r.spot_mm[k * 2 + 1] = s.spot_centre_D_mm.y();
    r.status[k] = s.status;
    r.lit[k] = s.lit_elements;
  }
  return r;
}

}  // namespace quadsun
