#include "sim/calibration/errormap.h"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/pipeline/cancel.h"

namespace quadsun {

ErrorStats ComputeStats(std::vector<double> e, size_t failed) {
  return ComputeStatsInPlace(e, failed);
}

ErrorStats ComputeStatsInPlace(std::vector<double>& e, size_t failed) {
  ErrorStats s;
  s.failed = failed;
  s.n = e.size();
  if (e.empty()) return s;
  double sum = 0, sq = 0, mx = e[0];
  for (double v : e) {
    sum += v;
    sq += v * v;
    mx = std::max(mx, v);
  }
  s.mean = sum / e.size();
  s.rms = std::sqrt(sq / e.size());
  s.max = mx;
  auto pct = [&](double q) {  // nearest rank, by selection (O(n))
    const size_t k =
        std::clamp<size_t>(static_cast<size_t>(std::ceil(q * e.size())), 1, e.size()) - 1;
    std::nth_element(e.begin(), e.begin() + k, e.end());
    return e[k];
  };
  s.p997 = pct(0.997);
  s.p95 = pct(0.95);
  return s;
}

void CheckMapLimits(double radius_deg, double threshold_deg, const std::string& prefix) {
  if (!(radius_deg > 0) || !(threshold_deg > 0))
    throw InputError(prefix + "radius and " + prefix + "threshold must be > 0");
}

Calibration MapCalibration(const Scenario& sc, const Calibration* given, const std::string& source,
                           const CalibrationOptions& self_options, int threads) {
  if (given) {
    CheckDesign(*given, Design::Of(sc.sensor), source);
    return *given;
  }
  return Calibrate(SimulateCalibrationSet(sc, sc.seed + 1, threads), Design::Of(sc.sensor),
                   self_options);
}

ErrorMap ComputeErrorMap(const Scenario& sc, const Calibration& cal, double radius_deg,
                         double threshold_deg, int threads) {
  ErrorMap m;
  ComputeErrorMapInto(sc, cal, radius_deg, threshold_deg, threads, m);
  return m;
}

void ComputeErrorMapInto(const Scenario& sc, const Calibration& cal, double radius_deg,
                         double threshold_deg, int threads, ErrorMap& m) {
  m.radius_deg = radius_deg;
  m.threshold_deg = threshold_deg;
  m.family = sc.sensor.detector.family;
  const bool regenerate = m.set.Size() == 0 || !(m.source_attitudes == sc.attitudes);
  if (regenerate) {
    m.set = GenerateAttitudes(sc.attitudes);
    m.source_attitudes = sc.attitudes;
  }
  const size_t n = m.set.Size();
  if (regenerate || m.off_axis_deg.size() != n || !(m.off_axis_source == m.source_attitudes)) {
    m.off_axis_source = m.source_attitudes;
    m.off_axis_deg.resize(n);
    for (size_t k = 0; k < n; ++k) m.off_axis_deg[k] = OffAxis_deg(m.set.sun[k]);
  }
  m.points = n;
  m.shard.clear();
  // One fused pass: forward model, flight algorithm, error; only what the outputs need is kept.
  m.sweep.n = n;
  m.sweep.signals_V.resize(n * 4);
  m.sweep.status.resize(n);
  m.error_deg.resize(n);
  m.est_flags.resize(n);
  m.est_alpha_x.resize(n);
  m.est_alpha_y.resize(n);
  m.fine.resize(n);
  MapPoints(sc, cal, m.set.sun.data(), n, 0, threads,
            {m.sweep.signals_V.data(), m.sweep.status.data(), m.error_deg.data(),
             m.est_flags.data(), m.est_alpha_x.data(), m.est_alpha_y.data(), m.fine.data()});
  // The statistics into the map's reused buffers, the off-axis angles from its cache.
  std::vector<double>&fine_e = m.scratch_fine, &rad_e = m.scratch_radius;
  fine_e.clear();
  rad_e.clear();
  size_t fine_fail = 0, rad_fail = 0;
  for (size_t k = 0; k < n; ++k) {
    const double e = m.error_deg[k];
    const bool ok = !std::isnan(e);
    if (m.fine[k]) (ok ? fine_e.push_back(e) : void(++fine_fail));
    if (m.off_axis_deg[k] <= radius_deg) (ok ? rad_e.push_back(e) : void(++rad_fail));
  }
  m.fine_stats = ComputeStatsInPlace(fine_e, fine_fail);
  m.radius_stats = ComputeStatsInPlace(rad_e, rad_fail);
  m.fov_at_accuracy_deg = FovAtAccuracy_deg(m, threshold_deg);
}

void MapPoints(const Scenario& sc, const Calibration& cal, const Eigen::Vector3d* sun, size_t n,
               uint64_t index0, int threads, const MapColumns& out) {
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  constexpr long long kChunk = 256;
  const long long chunks = (static_cast<long long>(n) + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) num_threads(nt)
  for (long long c = 0; c < chunks; ++c) {
    if (CancelRequested()) continue;  // sim/pipeline/cancel.h: thrown after the loop
    const size_t k0 = static_cast<size_t>(c * kChunk), cnt = std::min<size_t>(kChunk, n - k0);
    SampleBlock b;
    EstimateBlock e;
    for (size_t b0 = 0; b0 < cnt; b0 += kBlockPoints) {
      const size_t bn = std::min(kBlockPoints, cnt - b0), kb = k0 + b0;
      SimulateBlock(sc.sensor, sun + kb, bn, sc.seed, index0 + kb, nullptr, b);
      ProcessBlock(cal, bn, b.volts(), e);
      for (size_t j = 0; j < bn; ++j) {
        const size_t k = kb + j;
        if (out.signals_V)
          for (int i = 0; i < 4; ++i) out.signals_V[k * 4 + i] = b.electronics.volts[i][j];
        if (out.status) out.status[k] = b.status[j];
        // Fine FOV: 3-4 elements whose ideal (noise-free, unsaturated) signal exceeds the
        // calibration's lit threshold — where the flight algorithm is meant to return an angle.
        if (out.fine) {
          int lit = 0;
          for (int i = 0; i < 4; ++i) lit += b.ideal_V[i][j] > cal.lit_threshold_V;
          out.fine[k] = !(b.status[j] & kStatusInvalidSun) && lit >= 3;
        }
        if (out.est_flags) out.est_flags[k] = e.flags[j];
        double err = NAN, ex = NAN, ey = NAN;
        if (e.valid[j]) {
          err = AngleBetween_deg(e.sun[j], sun[k]);
          ex = AlphaX_deg(e.sun[j]);
          ey = AlphaY_deg(e.sun[j]);
        }
        if (out.error_deg) out.error_deg[k] = err;
        if (out.est_alpha_x) out.est_alpha_x[k] = ex;
        if (out.est_alpha_y) out.est_alpha_y[k] = ey;
      }
    }
  }
  ThrowIfCancelled();
}

double FovAtAccuracy_deg(const ErrorMap& m, double threshold_deg) {
  const bool cached =
      m.off_axis_deg.size() == m.set.Size() && m.off_axis_source == m.source_attitudes;
  double bad_theta = INFINITY, max_theta = 0;
  for (size_t k = 0; k < m.set.Size(); ++k) {
    const double theta = cached ? m.off_axis_deg[k] : OffAxis_deg(m.set.sun[k]);
    max_theta = std::max(max_theta, theta);
    if (std::isnan(m.error_deg[k]) || m.error_deg[k] >= threshold_deg)
      bad_theta = std::min(bad_theta, theta);
  }
  return std::isfinite(bad_theta) ? bad_theta : max_theta;
}

}  // namespace quadsun
