#include "sim/diagnosis/fit/samples.h"

#include <algorithm>
#include <cmath>

#include "sim/diagnosis/fit/path.h"
#include "sim/diagnosis/fmt.h"
#include "sim/io/errors.h"

namespace quadsun::diagnosis {

std::string SkippedNote(const Recording& rec) {
  return rec.skipped.empty() ? std::string()
                             : " (" + std::to_string(rec.skipped.size()) +
                                   " rows skipped; first: " + rec.skipped.front() + ")";
}

double CheckRecording(const Recording& rec, double G0, double lsb) {
  double ymax = -1e300;
  size_t lit_samples = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    ymax = std::max(ymax, m);
    lit_samples += m > DarkLevel_V(G0);
  }
  if (lit_samples == 0)
    throw InputError(rec.path + ": recording is dark: no channel exceeds " +
                     Fmt(100 * kLitFraction) + " % of G (" + Fmt(DarkLevel_V(G0)) +
                     " V) in any row");
  size_t at_top = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    at_top += m > DarkLevel_V(G0) && m >= ymax - 0.002 * std::abs(ymax) - 2 * lsb;
  }
  if (at_top > 0.95 * lit_samples && lit_samples > 10)
    throw InputError(rec.path + ": recording is saturated throughout: " + std::to_string(at_top) +
                     " of " + std::to_string(lit_samples) +
                     " lit rows have a channel at the plateau " + Fmt(ymax, 4) + " V");
  return ymax;
}

double ProvisionalSigma(const Scenario& nominal, const DiagnosisOptions& opt) {
  const SensorConfig& nom = nominal.sensor;
  if (opt.noise_sigma_V > 0) return opt.noise_sigma_V;
  if (!opt.truthless) return 2e-3;
  if (!nom.electronics.noise.enabled || !(nom.electronics.noise.sigma_V > 0))
    throw InputError(
        "truthless mode needs the noise level: give --noise or switch on "
        "effects.noise in " +
        nominal.source);
  return nom.electronics.noise.sigma_V;
}

void SelectSamples(const Recording& rec, const DiagnosisOptions& opt, double lit_V, Data& d,
                   const LightOf& light) {
  const auto T = rec.aux.find("temp_C");
  d.has_temperature = T != rec.aux.end();
  if (!rec.t_s.empty())
    d.t_span = *std::max_element(rec.t_s.begin(), rec.t_s.end()) -
               *std::min_element(rec.t_s.begin(), rec.t_s.end());
  // Time stamps that do not advance (a grid's t column of zeros) place nothing on a path.
  const bool timed = !rec.t_s.empty() && d.t_span > 0;
  for (size_t k = 0; k < rec.sun.size(); ++k) {
    const Channels& y = rec.signals[k];
    if (opt.truthless) {
      int lit = 0;
      for (double v : light ? light(y) : y) lit += v > lit_V;
      const bool fine = lit >= (opt.fit_intensity ? 4 : 3);
      // A sample whose own channels do not determine its direction is placed on the direction path
      // in time (needs time stamps that advance, and light).
      if (!fine && (!timed || lit == 0)) {
        if (lit > 0) d.untested.push_back(y);
        continue;
      }
      d.coarse.push_back(!fine);
    }
    d.y.push_back(y);
    d.sun.push_back(opt.truthless ? SunFromTan(0, 0) : rec.sun[k]);
    if (!rec.t_s.empty()) d.t.push_back(rec.t_s[k]);
    d.at.push_back({rec.t_s.empty() ? 0.0 : rec.t_s[k],
                    d.has_temperature ? T->second[k] : kDefaultTemperature_C});
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  if (opt.truthless) BuildPasses(d);
  d.M = std::count(d.use.begin(), d.use.end(), 1);
}

Data SubsampleAt(const Data& d, const std::vector<size_t>& keep) {
  Data s = d;
  s.ClearSamples();
  for (size_t k : keep) {
    s.sun.push_back(d.sun[k]);
    s.y.push_back(d.y[k]);
    if (!d.t.empty()) s.t.push_back(d.t[k]);
    s.at.push_back(d.at[k]);
    for (int i = 0; i < 4; ++i) s.use.push_back(d.use[4 * k + i]);
  }
  // Truthless with direction paths: the kept coarse samples, their weights, and the passes
  // renumbered (a coarse sample is placed through the kept fine samples of its pass).
  const bool any_coarse = std::any_of(keep.begin(), keep.end(),
                                      [&](size_t k) { return !d.coarse.empty() && d.coarse[k]; });
  if (any_coarse) {
    std::vector<size_t> at(d.y.size(), SIZE_MAX);
    for (size_t j = 0; j < keep.size(); ++j) at[keep[j]] = j;
    for (size_t k : keep) s.coarse.push_back(d.coarse[k]);
    for (const Data::Pass& pass : d.passes) {
      Data::Pass q;
      q.t_mid = pass.t_mid, q.t_half = pass.t_half;
      for (size_t k : pass.fine)
        if (at[k] != SIZE_MAX) q.fine.push_back(at[k]);
      for (size_t k : pass.coarse)
        if (at[k] != SIZE_MAX) q.coarse.push_back(at[k]);
      if (!q.coarse.empty()) s.passes.push_back(std::move(q));
    }
  }
  s.M = std::count(s.use.begin(), s.use.end(), 1);
  return s;
}

std::vector<size_t> WholePasses(const Data& d, const std::vector<size_t>& keep, size_t budget) {
  const size_t N = d.y.size();
  std::vector<uint8_t> chosen(N, 0);
  for (size_t k : keep)
    if (d.coarse.empty() || !d.coarse[k]) chosen[k] = 1;
  const size_t P = d.passes.size();
  auto size = [&](size_t p) { return d.passes[p].fine.size() + d.passes[p].coarse.size(); };
  std::vector<uint8_t> taken(P, 0);
  size_t used = 0;
  auto take = [&](size_t p) {
    if (taken[p] || used + size(p) > budget) return;
    taken[p] = 1, used += size(p);
    for (size_t k : d.passes[p].fine) chosen[k] = 1;
    for (size_t k : d.passes[p].coarse) chosen[k] = 1;
  };
  // Half the budget: the passes with the brightest coarse samples (saturated elements and their
  // neighbours' leaked signal), the brightest first ...
  std::vector<double> peak(P, 0);
  for (size_t p = 0; p < P; ++p)
    for (size_t k : d.passes[p].coarse)
      for (int i = 0; i < 4; ++i) peak[p] = std::max(peak[p], d.y[k][i]);
  std::vector<size_t> order(P);
  for (size_t p = 0; p < P; ++p) order[p] = p;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return peak[a] > peak[b]; });
  for (size_t p : order) {
    if (used >= budget / 2) break;
    take(p);
  }
  // ... the rest evenly spaced in recording order (time, temperature, the orbit's phases).
  const size_t room = budget - std::min(budget, used);
  size_t mean = 0;
  for (size_t p = 0; p < P; ++p) mean += size(p);
  mean = P ? std::max<size_t>(1, mean / P) : 1;
  const size_t want = std::min(P, room / mean);
  for (size_t j = 0; j < want; ++j) take(j * P / want);
  std::vector<size_t> out;
  for (size_t k = 0; k < N; ++k)
    if (chosen[k]) out.push_back(k);
  return out;
}

Data Subsample(const Data& d, size_t n) {
  std::vector<size_t> fine, keep;
  for (size_t k = 0; k < d.y.size(); ++k)
    if (d.coarse.empty() || !d.coarse[k]) fine.push_back(k);
  const size_t step = std::max<size_t>(1, fine.size() / n);
  for (size_t j = 0; j < fine.size(); j += step) keep.push_back(fine[j]);
  return SubsampleAt(d, keep);
}

std::vector<size_t> ScreeningSamples(const Data& d, const std::vector<double>& misfit,
                                     const std::vector<Eigen::Vector3d>& directions, size_t n) {
  const size_t N = d.y.size();
  std::vector<uint8_t> chosen(N, 0);
  auto take_top = [&](size_t count, auto key) {
    std::vector<size_t> idx(N);
    for (size_t k = 0; k < N; ++k) idx[k] = k;
    count = std::min(count, N);
    std::partial_sort(idx.begin(), idx.begin() + count, idx.end(), [&](size_t a, size_t b) {
      const double ka = key(a), kb = key(b);
      return ka > kb || (ka == kb && a < b);
    });
    for (size_t j = 0; j < count; ++j) chosen[idx[j]] = 1;
  };
  // Five eighths evenly spaced in recording order (time, temperature, the whole field) ...
  const size_t even = std::min(N, 5 * n / 8);
  for (size_t j = 0; j < even; ++j) chosen[j * N / even] = 1;
  // ... an eighth the brightest (saturation, crosstalk, gains), an eighth at the field's edge ...
  take_top(n / 8, [&](size_t k) {
    return std::max(std::max(d.y[k][0], d.y[k][1]), std::max(d.y[k][2], d.y[k][3]));
  });
  take_top(n / 8, [&](size_t k) { return 1 - directions[k].z(); });
  // ... and an eighth from the directions where the model misses most: a 16 x 16 grid over the
  // field's tan alpha, its cells ranked by their mean misfit (cells of at least 8 samples), the
  // samples of the worst cells taken evenly spaced (by cell, not by a sample's own residual: no
  // sample is chosen for its noise).
  double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
  for (const Eigen::Vector3d& s : directions) {
    u0 = std::min(u0, s.x() / s.z()), u1 = std::max(u1, s.x() / s.z());
    v0 = std::min(v0, s.y() / s.z()), v1 = std::max(v1, s.y() / s.z());
  }
  constexpr int kCells = 16;
  auto cell = [&](size_t k) {
    const Eigen::Vector3d& s = directions[k];
    const int i =
        std::clamp(int(kCells * (s.x() / s.z() - u0) / std::max(u1 - u0, 1e-12)), 0, kCells - 1);
    const int j =
        std::clamp(int(kCells * (s.y() / s.z() - v0) / std::max(v1 - v0, 1e-12)), 0, kCells - 1);
    return j * kCells + i;
  };
  std::vector<std::vector<size_t>> members(kCells * kCells);
  std::vector<double> mean(kCells * kCells, 0);
  for (size_t k = 0; k < N; ++k) members[cell(k)].push_back(k), mean[cell(k)] += misfit[k];
  std::vector<int> cells;
  for (int c = 0; c < kCells * kCells; ++c)
    if (members[c].size() >= 8) mean[c] /= double(members[c].size()), cells.push_back(c);
  std::stable_sort(cells.begin(), cells.end(), [&](int a, int b) { return mean[a] > mean[b]; });
  size_t left = n / 8;
  for (size_t r = 0; r < cells.size() && r < 8 && left > 0; ++r) {
    const std::vector<size_t>& m = members[cells[r]];
    const size_t take = std::min(m.size(), std::max<size_t>(left / 2, 1));
    for (size_t j = 0; j < take; ++j) chosen[m[j * m.size() / take]] = 1;
    left -= take;
  }
  std::vector<size_t> keep;
  for (size_t k = 0; k < N; ++k)
    if (chosen[k]) keep.push_back(k);
  return keep;
}

}  // namespace quadsun::diagnosis
