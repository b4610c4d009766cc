#include "sim/diagnosis/fit/locate.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/diagnosis/fmt.h"
#include "sim/io/format.h"
#include "sim/pipeline/attitudes.h"

namespace quadsun::diagnosis {
namespace {

std::string Pct(double v) { return FormatPercent(v); }
double AlphaX(const Eigen::Vector3d& s) { return AlphaX_deg(s); }
double AlphaY(const Eigen::Vector3d& s) { return AlphaY_deg(s); }

// Per channel: chi^2 excess of each channel's residuals.
void LocateChannels(const Data& d, const std::vector<Channels>& model, std::vector<Region>& out) {
  const size_t N = d.y.size();
  const char* ch = "ABCD";
  auto res = [&](size_t k, int i) { return d.y[k][i] - model[k][i]; };
  for (int i = 0; i < 4; ++i) {
    double ss = 0, sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < N; ++k)
      if (d.use[4 * k + i]) {
        ss += res(k, i) * res(k, i);
        sum += res(k, i);
        ++n;
      }
    if (n < 2) continue;
    const double chi = ss / (n * d.sigma * d.sigma);
    const double z = (chi - 1) / std::sqrt(2.0 / n);
    if (z > 5)
      out.push_back({RegionKind::kChannel,
                     std::string("channel ") + ch[i] + ": residual RMS " + Fmt(std::sqrt(chi), 3) +
                         " sigma (" + Fmt(1e3 * std::sqrt(ss / n), 3) + " mV) over " +
                         std::to_string(n) + " samples, mean " + Fmt(1e3 * sum / n, 3) + " mV",
                     z, ch[i]});
  }
}

// Against signal level: quantile bins of the model's level among lit samples.
void LocateLevels(const Data& d, const std::vector<Channels>& model, double G,
                  std::vector<Region>& out) {
  const size_t N = d.y.size();
  const char* ch = "ABCD";
  auto res = [&](size_t k, int i) { return d.y[k][i] - model[k][i]; };
  for (int i = 0; i < 4; ++i) {
    std::vector<size_t> lit;
    for (size_t k = 0; k < N; ++k)
      if (d.use[4 * k + i] && model[k][i] > DarkLevel_V(G)) lit.push_back(k);
    if (lit.size() < 50) continue;
    // Bands of the model's level (noise-free: bands of the measured value would sort the noise,
    // biasing neighbouring bands by a fraction of sigma where many samples share a level), and
    // only where the level varies (not for one direction recorded many times).
    double mlo = 1e300, mhi = -1e300;
    for (size_t k : lit) mlo = std::min(mlo, model[k][i]), mhi = std::max(mhi, model[k][i]);
    if (mhi - mlo < 20 * d.sigma) continue;
    std::stable_sort(lit.begin(), lit.end(),
                     [&](size_t a, size_t b) { return model[a][i] < model[b][i]; });
    constexpr int kBins = 10;
    struct Bin {
      size_t b0, b1;
      double mean, model, z;
    };
    std::vector<Bin> bins;
    for (int b = 0; b < kBins; ++b) {
      const size_t b0 = lit.size() * b / kBins, b1 = lit.size() * (b + 1) / kBins;
      double s = 0, mo = 0;
      for (size_t j = b0; j < b1; ++j) {
        s += res(lit[j], i);
        mo += model[lit[j]][i];
      }
      const double n = double(b1 - b0), mean = s / n;
      bins.push_back({b0, b1, mean, mo / n, mean / (d.sigma / std::sqrt(n))});
    }
    for (int b = 0; b < kBins;) {
      auto flagged = [&](int q) {
        return std::abs(bins[q].z) > 5 && std::abs(bins[q].mean) > 0.5 * d.sigma;
      };
      if (!flagged(b)) {
        ++b;
        continue;
      }
      int e = b;
      while (e + 1 < kBins && flagged(e + 1) && (bins[e + 1].mean > 0) == (bins[b].mean > 0)) ++e;
      const size_t j0 = bins[b].b0, j1 = bins[e].b1;
      double s = 0, mo = 0;
      for (size_t j = j0; j < j1; ++j) {
        s += res(lit[j], i);
        mo += model[lit[j]][i];
      }
      const double n = double(j1 - j0), mean = s / n, z = mean / (d.sigma / std::sqrt(n));
      std::ostringstream t;
      t << "channel " << ch[i] << " where the model gives " << Fmt(model[lit[j0]][i], 3) << "-"
        << Fmt(model[lit[j1 - 1]][i], 3) << " V (" << size_t(n) << " samples): residual "
        << Pct(mean / (mo / n)) << " of the model (" << Fmt(1e3 * mean, 3) << " mV, "
        << Fmt(std::abs(z), 3) << " standard errors)";
      std::string others;
      for (int o = 0; o < 4; ++o) {
        if (o == i) continue;
        double so = 0, mo2 = 0;
        size_t no = 0;
        for (size_t j = j0; j < j1; ++j)
          if (d.use[4 * lit[j] + o]) {
            so += res(lit[j], o);
            mo2 += model[lit[j]][o];
            ++no;
          }
        if (no < 5) continue;
        const double mm = so / no, zz = mm / (d.sigma / std::sqrt(double(no)));
        if (std::abs(zz) > 5 && std::abs(mm) > 0.5 * d.sigma)
          others += std::string(others.empty() ? "" : ", ") + "channel " + ch[o] + " " +
                    (mo2 > 0 ? Pct(mm / (mo2 / no)) : Fmt(1e3 * mm, 3) + " mV");
      }
      if (!others.empty()) t << "; in the same samples " << others;
      out.push_back({RegionKind::kLevel, t.str(), std::abs(z), ch[i]});
      b = e + 1;
    }
  }
}

// Over attitude: the hot cells of the residual map.
void LocateAttitude(const ResidualMap& map, std::vector<Region>& out) {
  {
    size_t occupied = 0, hot = 0;
    double worst = 0;
    int wi = 0, wj = 0;
    for (int j = 0; j < map.ny; ++j)
      for (int i = 0; i < map.nx; ++i) {
        const double v = map.value[j * map.nx + i];
        if (std::isnan(v)) continue;
        ++occupied;
        if (v > 3) ++hot;
        if (v > worst) {
          worst = v;
          wi = i;
          wj = j;
        }
      }
    if (hot > 0) {
      const double cx = map.ax0 + (wi + 0.5) * (map.ax1 - map.ax0) / map.nx,
                   cy = map.ay0 + (wj + 0.5) * (map.ay1 - map.ay0) / map.ny;
      std::string where;
      if (map.dims == 2)
        where = "over attitude: residual RMS above 3 sigma in " + std::to_string(hot) + " of " +
                std::to_string(occupied) + " occupied cells (" + Fmt(100.0 * hot / occupied, 3) +
                " %); the largest, " + Fmt(worst, 3) + " sigma, at alpha = (" + Fmt(cx, 3) + ", " +
                Fmt(cy, 3) + ") deg";
      else if (map.dims == 1)
        where = std::string("along the scan (alpha_") + (map.ny == 1 ? "x" : "y") +
                "): residual RMS above 3 sigma in " + std::to_string(hot) + " of " +
                std::to_string(occupied) + " occupied bins; the largest, " + Fmt(worst, 3) +
                " sigma, at alpha_" + (map.ny == 1 ? "x = " + Fmt(cx, 3) : "y = " + Fmt(cy, 3)) +
                " deg";
      else
        where = "at the one direction of the recording (alpha = (" + Fmt(cx, 3) + ", " +
                Fmt(cy, 3) + ") deg): residual RMS " + Fmt(worst, 3) + " sigma";
      out.push_back({RegionKind::kAttitude, where, worst});
    }
  }
}

// Along a per-sample axis (time, temperature): runs of hot bins, as kind `kind` with the axis
// written "<label> a-b <unit>".
void LocateAlong(const Data& d, const std::vector<double>& axis, RegionKind kind, const char* label,
                 const char* unit, const std::vector<Channels>& model, std::vector<Region>& out) {
  const size_t N = d.y.size();
  auto res = [&](size_t k, int i) { return d.y[k][i] - model[k][i]; };
  if (axis.size() != N) return;
  constexpr int kBins = 20;
  const auto [lo, hi] = std::minmax_element(axis.begin(), axis.end());
  if (!(*hi > *lo)) return;  // no axis (a grid without time stamps, a constant temperature)
  const double t0 = *lo, t1 = std::max(*hi, *lo + 1e-9);
  std::vector<double> ss(kBins, 0);
  std::vector<size_t> cnt(kBins, 0);
  for (size_t k = 0; k < N; ++k) {
    const int b = std::min(kBins - 1, int((axis[k] - t0) / (t1 - t0) * kBins));
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) {
        ss[b] += res(k, i) * res(k, i) / (d.sigma * d.sigma);
        ++cnt[b];
      }
  }
  for (int b = 0; b < kBins;) {
    auto hot = [&](int q) {
      return cnt[q] > 8 && ss[q] / cnt[q] > 1 + 5 * std::sqrt(2.0 / cnt[q]) &&
             ss[q] / cnt[q] > 2.25;
    };
    if (!hot(b)) {
      ++b;
      continue;
    }
    int e = b;
    double s2 = 0;
    size_t c2 = 0;
    while (e < kBins && hot(e)) {
      s2 += ss[e];
      c2 += cnt[e];
      ++e;
    }
    const double w = (t1 - t0) / kBins;
    out.push_back({kind,
                   std::string(label) + " " + Fmt(t0 + b * w, 5) + "-" + Fmt(t0 + e * w, 5) + " " +
                       unit + ": residual RMS " + Fmt(std::sqrt(s2 / c2), 3) + " sigma",
                   std::sqrt(s2 / c2)});
    b = e;
  }
}

}  // namespace

ResidualMap MakeMap(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                    const std::vector<Channels>& model, int n) {
  ResidualMap m;
  m.ax0 = m.ay0 = 1e300;
  m.ax1 = m.ay1 = -1e300;
  for (const auto& s : dirs) {
    m.ax0 = std::min(m.ax0, AlphaX(s));
    m.ax1 = std::max(m.ax1, AlphaX(s));
    m.ay0 = std::min(m.ay0, AlphaY(s));
    m.ay1 = std::max(m.ay1, AlphaY(s));
  }
  constexpr double kTiny_deg = 1e-3;
  const double sx = m.ax1 - m.ax0, sy = m.ay1 - m.ay0;
  const int line_bins = std::clamp(int(dirs.size() / 10), 5, 40);
  if (sx < kTiny_deg && sy < kTiny_deg) {
    m.dims = 0, m.nx = m.ny = 1;
  } else if (sy < 0.02 * sx) {
    m.dims = 1, m.nx = line_bins, m.ny = 1;
  } else if (sx < 0.02 * sy) {
    m.dims = 1, m.nx = 1, m.ny = line_bins;
  } else {
    m.dims = 2, m.nx = m.ny = n;
  }
  // A degenerate extent widened to 1 deg about its centre (a plot needs a range).
  auto widen = [&](double& a0, double& a1) {
    if (a1 - a0 >= kTiny_deg) return;
    const double c = 0.5 * (a0 + a1);
    a0 = c - 0.5, a1 = c + 0.5;
  };
  widen(m.ax0, m.ax1);
  widen(m.ay0, m.ay1);
  std::vector<double> ss(m.nx * m.ny, 0);
  std::vector<size_t> cnt(m.nx * m.ny, 0);
  for (size_t k = 0; k < dirs.size(); ++k) {
    const int i = std::clamp(int((AlphaX(dirs[k]) - m.ax0) / (m.ax1 - m.ax0) * m.nx), 0, m.nx - 1);
    const int j = std::clamp(int((AlphaY(dirs[k]) - m.ay0) / (m.ay1 - m.ay0) * m.ny), 0, m.ny - 1);
    for (int c = 0; c < 4; ++c)
      if (d.use[4 * k + c]) {
        const double r = (d.y[k][c] - model[k][c]) / d.sigma;
        ss[j * m.nx + i] += r * r;
        ++cnt[j * m.nx + i];
      }
  }
  m.value.assign(m.nx * m.ny, NAN);
  for (size_t c = 0; c < ss.size(); ++c)
    if (cnt[c]) m.value[c] = std::sqrt(ss[c] / cnt[c]);
  return m;
}

}  // namespace quadsun::diagnosis

namespace quadsun {

const char* RegionKindName(RegionKind k) {
  switch (k) {
    case RegionKind::kChannel:
      return "channel";
    case RegionKind::kLevel:
      return "level";
    case RegionKind::kAttitude:
      return "attitude";
    case RegionKind::kTime:
      return "time";
    case RegionKind::kTemperature:
      return "temperature";
  }
  return "";
}

}  // namespace quadsun

namespace quadsun::diagnosis {

std::vector<Region> Locate(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                           const std::vector<Channels>& model, double G, ResidualMap& map) {
  std::vector<Region> out;
  LocateChannels(d, model, out);
  LocateLevels(d, model, G, out);
  map = MakeMap(d, dirs, model);
  LocateAttitude(map, out);
  if (!d.t.empty()) LocateAlong(d, d.t, RegionKind::kTime, "t", "s", model, out);
  if (d.has_temperature) {
    std::vector<double> T(d.at.size());
    for (size_t k = 0; k < T.size(); ++k) T[k] = d.at[k].T_C;
    LocateAlong(d, T, RegionKind::kTemperature, "T", "deg C", model, out);
  }
  // Most significant first, whatever the kind: the verdict's "first" is the worst.
  std::stable_sort(out.begin(), out.end(), [](const Region& a, const Region& b) {
    return a.significance > b.significance;
  });
  return out;
}

}  // namespace quadsun::diagnosis
