#include "sim/calibration/calibration.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "geometry/disc_area.h"
#include "models/golden_section.h"
#include "sim/io/errors.h"
#include "sim/io/format.h"
#include "sim/io/sun_angles.h"
#include "sim/io/toml_reader.h"
#include "sim/pipeline/sweep.h"

namespace quadsun {
namespace {

constexpr size_t kMinFineSamples = 10;

int Lit(const Channels& s, double thr) {
  int n = 0;
  for (double v : s) n += v > thr;
  return n;
}

struct Prepared {
  std::vector<size_t> fine;       // unsaturated, 3-4 lit
  std::vector<size_t> saturated;  // one channel at the saturation level, 3-4 lit
  std::vector<double> xt, yt;     // true spot centres, all samples
};

// Median absolute deviation based outlier mask: keep |r| <= 6 * 1.4826 * MAD (a glitch or a
// noise-lit element in a calibration set must not bend the fit).
std::vector<bool> InlierMask(const std::vector<double>& res) {
  std::vector<double> a(res.size());
  for (size_t i = 0; i < res.size(); ++i) a[i] = std::abs(res[i]);
  std::vector<double> sorted = a;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double mad = sorted[sorted.size() / 2];
  const double limit = std::max(6 * 1.4826 * mad, 1e-9);
  std::vector<bool> keep(res.size());
  for (size_t i = 0; i < res.size(); ++i) keep[i] = a[i] <= limit;
  return keep;
}

// Fits the ratio -> position map on the fine samples, then once more without the outliers.
void FitMap(Calibration& cal, const CalibrationSet& set, const Prepared& p,
            const CalibrationOptions& opt, double k_G) {
  std::vector<double> x0s, y0s, xs, ys;
  const double radius = 0.5 * cal.pinhole_diameter_mm;
  for (size_t k : p.fine) {
    Ratios q = ComputeRatios(set.signals[k], RatioFormulaOf(cal.family));
    if (cal.algorithm == Algorithm::kPolyGap)
      q = GapCorrectedRatios(set.signals[k], AreasAt(cal.layout, p.xt[k], p.yt[k], radius), k_G);
    x0s.push_back(q.x0);
    y0s.push_back(q.y0);
    xs.push_back(p.xt[k]);
    ys.push_back(p.yt[k]);
  }
  std::vector<bool> keep(xs.size(), true);
  try {
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<double> a0, b0, a, b;
      for (size_t i = 0; i < xs.size(); ++i) {
        if (!keep[i]) continue;
        a0.push_back(x0s[i]);
        b0.push_back(y0s[i]);
        a.push_back(xs[i]);
        b.push_back(ys[i]);
      }
      std::vector<double> res(xs.size());
      if (cal.algorithm == Algorithm::kPoly2D) {
        cal.poly2d = FitPoly2D(a0, b0, a, b, opt.order_2d, &cal.fit);
        for (size_t i = 0; i < xs.size(); ++i) {
          double x, y;
          cal.poly2d.Eval(x0s[i], y0s[i], x, y);
          res[i] = std::hypot(x - xs[i], y - ys[i]);
        }
      } else {
        std::vector<double> r(a0), pos(a);
        r.insert(r.end(), b0.begin(), b0.end());
        pos.insert(pos.end(), b.begin(), b.end());
        cal.poly = FitOddPolynomial(r, pos, opt.order, &cal.fit);
        for (size_t i = 0; i < xs.size(); ++i)
          res[i] = std::hypot(cal.poly.Eval(x0s[i]) - xs[i], cal.poly.Eval(y0s[i]) - ys[i]);
      }
      if (pass == 0) keep = InlierMask(res);
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(set.source + ": " + e.what());
  }
  cal.outliers = 0;
  for (bool k : keep) cal.outliers += !k;
  cal.k_G = k_G;
}

// The ratios tabulated at the grid nodes; repeated samples at a node (a turntable dwelling on each
// direction) are averaged. Needs every node of the grid the positions span.
void BuildLut(Calibration& cal, const CalibrationSet& set, const Prepared& p) {
  // Grid coordinates: the sorted positions grouped where they lie within kTol of each other (a
  // recording's sun vectors carry its text precision: 9 digits put one grid line's positions a few
  // nm apart); a group wider than kTol is not a grid line.
  constexpr double kTol = 1e-5;  // [mm], 10 nm (0.0002 deg at h = 3 mm)
  auto lines = [&](std::vector<double> v, const char* axis) {
    std::sort(v.begin(), v.end());
    std::vector<double> u;
    size_t first = 0;
    for (size_t i = 1; i <= v.size(); ++i) {
      if (i < v.size() && v[i] - v[i - 1] <= kTol) continue;
      if (v[i - 1] - v[first] > kTol)
        throw InputError(set.source +
                         ": the lut algorithm needs a rectilinear calibration grid; "
                         "the spot positions along " +
                         std::string(axis) +
                         " do not fall on grid "
                         "lines (positions spread continuously from " +
                         FormatShortest(v[first]) + " to " + FormatShortest(v[i - 1]) +
                         " mm): use poly2d");
      u.push_back(0.5 * (v[first] + v[i - 1]));
      first = i;
    }
    return u;
  };
  Lut lut;
  lut.xs = lines(p.xt, "x");
  lut.ys = lines(p.yt, "y");
  const size_t nx = lut.xs.size(), ny = lut.ys.size();
  auto index = [](const std::vector<double>& u, double v) {  // the nearest line
    const size_t i = static_cast<size_t>(std::lower_bound(u.begin(), u.end(), v) - u.begin());
    if (i == u.size() || (i > 0 && v - u[i - 1] < u[i] - v)) return i - 1;
    return i;
  };
  // Per node: samples, and the sums of the valid ratios.
  std::vector<size_t> count(nx * ny, 0), valid(nx * ny, 0);
  std::vector<double> sx(nx * ny, 0), sy(nx * ny, 0);
  for (size_t k = 0; k < set.sun.size(); ++k) {
    const size_t node = index(lut.ys, p.yt[k]) * nx + index(lut.xs, p.xt[k]);
    ++count[node];
    const Ratios q = ComputeRatios(set.signals[k], RatioFormulaOf(cal.family));
    if (!q.valid) continue;
    ++valid[node];
    sx[node] += q.x0;
    sy[node] += q.y0;
  }
  const size_t filled = nx * ny - std::count(count.begin(), count.end(), size_t{0});
  if (filled != nx * ny || nx < 2 || ny < 2)
    throw InputError(
        set.source +
        ": the lut algorithm needs a rectilinear calibration grid (alpha_x x alpha_y, repeats "
        "allowed); the " +
        std::to_string(set.sun.size()) + " samples sit on " + std::to_string(filled) +
        " distinct positions, which do not fill the " + std::to_string(nx) + " x " +
        std::to_string(ny) + " grid of their coordinates");
  lut.rx.resize(nx * ny);
  lut.ry.resize(nx * ny);
  for (size_t j = 0; j < ny; ++j)
    for (size_t i = 0; i < nx; ++i) {
      const size_t node = j * nx + i;
      // A node where no sample has a ratio (all dark): the ratio's limit on that side.
      lut.rx[node] = valid[node] ? sx[node] / valid[node] : (lut.xs[i] > 0 ? 1.0 : -1.0);
      lut.ry[node] = valid[node] ? sy[node] / valid[node] : (lut.ys[j] > 0 ? 1.0 : -1.0);
    }
  cal.lut = lut;
  cal.fit = FitReport{0, 0, set.sun.size()};
}

// poly and poly_gap are odd in the ratio: P(0) = 0. When the recorded ratios are offset at the
// centre (a die off the pinhole axis, unequal gains) they cannot fit, and the warning says so with
// the figures: the mean miss of the map near the centre (samples within a quarter element of it)
// and its standard error, and the residual of poly2d — which has a constant term — on the same
// samples. Warns when the miss exceeds 5 standard errors and the residual RMS is over twice
// poly2d's.
void CheckCentreOffset(Calibration& cal, const CalibrationSet& set, const Prepared& p,
                       const CalibrationOptions& opt) {
  std::vector<double> x0s, y0s, xs, ys;
  double mx = 0, my = 0, sq = 0;
  size_t near = 0;
  const double r_near = 0.25 * cal.layout.element_size_mm;
  for (size_t k : p.fine) {
    const Ratios q = ComputeRatios(set.signals[k], RatioFormulaOf(cal.family));
    x0s.push_back(q.x0);
    y0s.push_back(q.y0);
    xs.push_back(p.xt[k]);
    ys.push_back(p.yt[k]);
    if (std::hypot(p.xt[k], p.yt[k]) > r_near) continue;
    const Estimate e = Process(cal, set.signals[k]);
    if (!e.valid) continue;
    const double dx = e.x_mm - p.xt[k], dy = e.y_mm - p.yt[k];
    mx += dx, my += dy, sq += dx * dx + dy * dy;
    ++near;
  }
  if (near < 10) return;
  mx /= near, my /= near;
  const double var = std::max(0.0, sq / near - mx * mx - my * my) / 2;  // per axis
  const double se = std::sqrt(var / near), miss = std::hypot(mx, my);
  FitReport f2;
  try {
    FitPoly2D(x0s, y0s, xs, ys, opt.order_2d, &f2);
  } catch (const std::invalid_argument&) {
    return;  // too few samples for the comparison: no claim
  }
  if (!(miss > 5 * se && cal.fit.rms_mm > 2 * f2.rms_mm)) return;
  std::ostringstream w;
  w.precision(3);
  w << AlgorithmName(cal.algorithm)
    << " has no constant term and the ratios are offset at the centre: near alpha = 0 the map "
       "misses the true spot position by ("
    << mx * 1e3 << ", " << my * 1e3 << ") um (" << std::atan(miss / cal.height_mm) * 180 / M_PI
    << " deg; " << near << " samples, " << miss / std::max(se, 1e-300)
    << " standard errors); its residual RMS is " << cal.fit.rms_mm * 1e3
    << " um where poly2d, which has one, reaches " << f2.rms_mm * 1e3
    << " um on the same samples: use --algorithm poly2d";
  cal.warnings.push_back(w.str());
}

// Inverted outputs (signal = reference - photocurrent voltage) still give ratios that move with the
// spot, so every algorithm fits them — badly, and with every sample "lit". Two signs give them
// away, both tested at significance rather than by a correlation's size (on a restricted field —
// the spot well inside the detector, the sum varying only with cos theta and the gaps — the
// correlation of an inverted recording is weak: -0.41 on a real turntable's |alpha| <= 20 deg, yet
// tens of standard errors):
//  - the light the design lets through at each true position (the element areas times cos theta:
//    `expected`, per fine sample, computed once for U_full) predicts the recorded sum with a
//    negative slope: t = r sqrt(n - 2) / sqrt(1 - r^2) < -5;
//  - the ratios move against the spot: x0 against the true spot x and y0 against y, each with
//    t < -5 (raw_i = ref - V_i flips the numerators' sign; a pinhole or height unlike the design's
//    can turn the sum's slope negative — a 2 mm pinhole on the 1 mm design does — but not these).
// Warned when both hold; the warning says the field the fine samples covered. With the ratios
// against the spot and the sum undecided (|t| < 5: a field of +-1 deg, where the design's light
// varies by less than the noise), inverted outputs and a detector turned 180 deg read alike: the
// warning names both.
void CheckPolarity(Calibration& cal, const CalibrationSet& set, const Prepared& p,
                   const std::vector<double>& expected) {
  struct Pearson {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, n = 0;
    void Add(double a, double b) {
      sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b, ++n;
    }
    double R() const {
      const double va = saa / n - (sa / n) * (sa / n), vb = sbb / n - (sb / n) * (sb / n);
      if (!(va > 0 && vb > 0)) return 0;
      return std::clamp((sab / n - (sa / n) * (sb / n)) / std::sqrt(va * vb), -1.0, 1.0);
    }
    double T() const {
      const double r = R();
      return n > 2 ? r * std::sqrt(n - 2) / std::sqrt(std::max(1 - r * r, 1e-300)) : 0;
    }
  } sum, rx, ry;
  double ax_lo = INFINITY, ax_hi = -INFINITY, ay_lo = INFINITY, ay_hi = -INFINITY;
  for (size_t i = 0; i < p.fine.size(); ++i) {
    const size_t k = p.fine[i];
    const auto& s = set.signals[k];
    sum.Add(s[0] + s[1] + s[2] + s[3], expected[i]);
    const Ratios q = ComputeRatios(s, RatioFormulaOf(cal.family));
    if (q.valid) rx.Add(q.x0, p.xt[k]), ry.Add(q.y0, p.yt[k]);
    const double ax = AlphaX_deg(set.sun[k]), ay = AlphaY_deg(set.sun[k]);
    ax_lo = std::min(ax_lo, ax), ax_hi = std::max(ax_hi, ax);
    ay_lo = std::min(ay_lo, ay), ay_hi = std::max(ay_hi, ay);
  }
  if (!(rx.T() < -5 && ry.T() < -5) || sum.T() >= 5) return;
  std::ostringstream ratios, field;  // the ratios' figures; the field they were judged on
  ratios.precision(3), field.precision(3);
  ratios << "correlation of x0 with the true spot x " << rx.R() << ", of y0 with y " << ry.R();
  field << "over the " << p.fine.size() << " fine samples, alpha_x " << ax_lo << ".." << ax_hi
        << " deg, alpha_y " << ay_lo << ".." << ay_hi << " deg";
  std::ostringstream w;
  w.precision(3);
  if (sum.T() > -5) {
    w << "the ratios move against the spot (" << ratios.str() << ", " << field.str()
      << "): the outputs are inverted (--invert --reference-V V) or the detector is turned "
         "180 deg (--channels A=C,B=D,C=A,D=B); the recorded sum cannot tell which on this field "
         "(its slope against the design's light is "
      << sum.T() << " standard errors): calibrate on a wider field to decide";
    cal.warnings.push_back(w.str());
    return;
  }
  w << "the recorded sum of the four signals falls where the design lets more light through "
       "(slope against the design's light negative at "
    << -sum.T() << " standard errors, correlation " << sum.R()
    << ") and the ratios move against the spot (" << ratios.str() << "), " << field.str()
    << ": the outputs look inverted; calibrate with --invert --reference-V V";
  cal.warnings.push_back(w.str());
}

// The design says which training samples should light 3-4 elements (its spot, at the true
// position, with U_full and the calibration's lit threshold: the samples it can give an angle);
// when fewer than 80 % of those get one from the calibration (a recording whose spot is not the
// design's: another pinhole or height, an offset die), every figure of the calibration leaves the
// rest out — said here with the counts. (A field wider than the fine FOV leaves samples without an
// angle by design: those are not counted.)
void CheckCoverage(Calibration& cal, const CalibrationSet& set, const Prepared& p) {
  size_t expected = 0, got = 0;
  const double r = 0.5 * cal.pinhole_diameter_mm, full = DiscArea(r);
  for (size_t k = 0; k < set.sun.size(); ++k) {
    const GapPieceAreas a = AreasAt(cal.layout, p.xt[k], p.yt[k], r);
    int lit = 0;
    for (int i = 0; i < 4; ++i)
      lit += cal.compensation.U_full_V * set.sun[k].z() * a.el[i] / full > cal.lit_threshold_V;
    if (lit < 3) continue;
    ++expected;
    got += Process(cal, set.signals[k]).valid;
  }
  if (!(got < 0.8 * expected)) return;
  std::ostringstream w;
  w << "the design lights 3-4 elements on " << expected << " of the " << set.sun.size()
    << " training samples, but only " << got << " get an angle from the calibrated "
    << AlgorithmName(cal.algorithm)
    << " map, and every figure of it leaves the others out: the recording's spot is not the "
       "design's (pinhole, height, die offset; quadsun diagnose the recording)";
  cal.warnings.push_back(w.str());
}

// A fitted constant that ends on its search bound is not a measurement of it.
void CheckBound(Calibration& cal, const std::string& name, double value, double lo, double hi,
                double tol) {
  if (value - lo > tol && hi - value > tol) return;
  std::ostringstream w;
  w.precision(6);
  w << name << " = " << value << " ended on its search bound [" << lo << ", " << hi
    << "]: the data do not determine it within the range (the model may not describe them); "
       "give it explicitly or use another algorithm";
  cal.warnings.push_back(w.str());
}

// Detection level of the saturation plateau: the channel values within 3 % of the largest form the
// plateau; level = median - max(5 sigma, 0.2 % of the median), sigma = 1.4826 MAD of the plateau.
// (The largest value alone sits 3-4 noise sigma above the plateau and would miss half of it.)
double SaturationLevel(const CalibrationSet& set) {
  double max_v = -INFINITY;
  for (const auto& s : set.signals)
    for (double v : s) max_v = std::max(max_v, v);
  std::vector<double> top;
  for (const auto& s : set.signals)
    for (double v : s)
      if (v >= 0.97 * max_v) top.push_back(v);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double m = median(top);
  std::vector<double> dev;
  for (double v : top) dev.push_back(std::abs(v - m));
  const double sigma = 1.4826 * median(dev);
  return m - std::max(5 * sigma, 0.002 * m);
}

// poly_gap with k_G not given: the k_G minimising the mean angle error on at most ~1000 evenly spread
// fine samples (golden section in ln k_G over [1/4, 8]), then the map fitted with it on all.
void FitMapAndGapCoefficient(Calibration& cal, const CalibrationSet& set, const Prepared& p,
                             const CalibrationOptions& opt) {
  // The k_G objective on at most ~1000 evenly spread fine samples (the fit itself uses all).
  CalibrationSet fine_set;
  const size_t stride = std::max<size_t>(1, p.fine.size() / 1000);
  for (size_t i = 0; i < p.fine.size(); i += stride) {
    fine_set.sun.push_back(set.sun[p.fine[i]]);
    fine_set.signals.push_back(set.signals[p.fine[i]]);
  }
  const double best = GoldenMin(
      [&](double lk) {
        Calibration c = cal;
        FitMap(c, set, p, opt, std::exp(lk));
        return MeanAngleError_deg(c, fine_set);
      },
      std::log(0.25), std::log(8.0), 24);
  FitMap(cal, set, p, opt, std::exp(best));
  CheckBound(cal, "k_G", cal.k_G, 0.25, 8.0, 1e-3 * cal.k_G);
}

// The crosstalk k of eq. (18) minimising the mean angle error of the compensated samples with one
// channel saturated (golden section over [0, 0.6]).
double FitCrosstalk(const Calibration& cal, const CalibrationSet& set, const Prepared& p) {
  const std::string& src = set.source;
  if (p.saturated.size() < 3)
    throw InputError(src + ": cannot fit the crosstalk k: " + std::to_string(p.saturated.size()) +
                     " samples with one channel saturated (need 3; or give --k)");
  CalibrationSet sat_set;
  for (size_t k : p.saturated) {
    sat_set.sun.push_back(set.sun[k]);
    sat_set.signals.push_back(set.signals[k]);
  }
  return GoldenMin(
      [&](double kk) {
        Calibration c = cal;
        c.compensation.k = kk;
        return MeanAngleError_deg(c, sat_set);
      },
      0.0, 0.6, 40);
}

}  // namespace

CalibrationSet SimulateCalibrationSet(const Scenario& sc, uint64_t seed, int threads) {
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r = RunSweep(sc.sensor, set, seed, threads, false);
  CalibrationSet c;
  c.source = sc.source + " (simulated, seed " + std::to_string(seed) + ")";
  for (size_t k = 0; k < r.n; ++k) {
    if (r.status[k] & kStatusInvalidSun) continue;
    c.sun.push_back(set.sun[k]);
    c.signals.push_back({r.signals_V[k * 4], r.signals_V[k * 4 + 1], r.signals_V[k * 4 + 2],
                         r.signals_V[k * 4 + 3]});
  }
  return c;
}

void AddAngleErrors(const Calibration& cal, const CalibrationSet& set, double& sum, size_t& used) {
  for (size_t k = 0; k < set.sun.size(); ++k) {
    const Estimate e = Process(cal, set.signals[k]);
    if (!e.valid) continue;
    sum += AngleBetween_deg(e.sun, set.sun[k]);
    ++used;
  }
}

double MeanAngleError_deg(const Calibration& cal, const CalibrationSet& set, size_t* used) {
  double sum = 0;
  size_t n = 0;
  AddAngleErrors(cal, set, sum, n);
  if (used) *used = n;
  return n ? sum / n : INFINITY;
}

Calibration Calibrate(const CalibrationSet& set, const Design& design,
                      const CalibrationOptions& opt) {
  const std::string& src = set.source;
  if (set.sun.size() != set.signals.size())
    throw InputError(src + ": sun vectors and signals differ in count");
  if (set.sun.empty()) throw InputError(src + ": no calibration samples");
  if (IsPsd(design.family) && (opt.algorithm == Algorithm::kPolyGap || opt.compensate))
    throw InputError(std::string(opt.algorithm == Algorithm::kPolyGap ? "--algorithm poly_gap"
                                                                      : "--compensate-saturation") +
                     ": the quadrant's gap and saturation corrections do not apply to a " +
                     DetectorFamilyName(design.family) + " detector");
  double max_v = -INFINITY, max_sum = 0;
  for (size_t k = 0; k < set.sun.size(); ++k) {
    for (double v : set.signals[k]) {
      if (!std::isfinite(v))
        throw InputError(src + ": sample " + std::to_string(k) + " has a non-finite signal");
      max_v = std::max(max_v, v);
    }
    const auto& s = set.signals[k];
    max_sum = std::max(max_sum, s[0] + s[1] + s[2] + s[3]);
  }
  if (!(max_sum > 0)) throw InputError(src + ": all samples are dark (no positive signal)");

  Calibration cal;
  cal.algorithm = opt.algorithm;
  cal.layout = design.layout;
  cal.pinhole_diameter_mm = design.pinhole_diameter_mm;
  cal.height_mm = design.height_mm;
  cal.family = design.family;
  cal.source = src;
  const double sat_level = opt.saturation_level_V > 0 ? opt.saturation_level_V
                           : opt.compensate           ? SaturationLevel(set)
                                                      : INFINITY;

  Prepared p;
  p.xt.resize(set.sun.size());
  p.yt.resize(set.sun.size());
  for (size_t k = 0; k < set.sun.size(); ++k) {
    p.xt[k] = -design.height_mm * set.sun[k].x() / set.sun[k].z();
    p.yt[k] = -design.height_mm * set.sun[k].y() / set.sun[k].z();
  }
  // Two passes: a provisional lit threshold from the largest sum, then lit_fraction of U_max.
  double thr = opt.lit_fraction * max_sum, u_max = max_sum;
  for (int pass = 0; pass < 2; ++pass) {
    p.fine.clear();
    p.saturated.clear();
    double sum = 0;
    for (size_t k = 0; k < set.sun.size(); ++k) {
      const auto& s = set.signals[k];
      int sat = 0;
      for (double v : s) sat += v >= sat_level;
      if (Lit(s, thr) < 3) continue;
      if (sat == 0) {
        p.fine.push_back(k);
        sum += s[0] + s[1] + s[2] + s[3];
      } else if (sat == 1) {
        p.saturated.push_back(k);
      }
    }
    if (p.fine.size() < kMinFineSamples)
      throw InputError(src + ": too few calibration points: " + std::to_string(p.fine.size()) +
                       " unsaturated samples with 3-4 elements lit, need at least " +
                       std::to_string(kMinFineSamples));
    u_max = sum / p.fine.size();
    thr = opt.lit_fraction * u_max;
  }
  cal.lit_threshold_V = thr;
  cal.compensation.lit_threshold_V = thr;
  cal.compensation.gap_aware_sum = opt.gap_aware_sum;
  // U_full: the full-spot level the unsaturated sums imply, element areas at the true positions.
  std::vector<double> expected(p.fine.size());  // the sum at U_full = 1, per fine sample
  {
    Calibration unit = cal;
    unit.compensation.U_full_V = 1.0;
    double acc = 0;
    for (size_t i = 0; i < p.fine.size(); ++i) {
      const size_t k = p.fine[i];
      const auto& s = set.signals[k];
      expected[i] = ExpectedSum_V(unit, p.xt[k], p.yt[k], set.sun[k].z());
      acc += (s[0] + s[1] + s[2] + s[3]) / expected[i];
    }
    cal.compensation.U_full_V = acc / p.fine.size();
  }
  cal.compensation.U_max_V = u_max;
  cal.compensation.U_sat_V = std::isfinite(sat_level) ? sat_level : 0.0;

  if (opt.algorithm == Algorithm::kLut) {
    BuildLut(cal, set, p);
  } else if (opt.algorithm == Algorithm::kPolyGap && opt.k_G <= 0) {
    FitMapAndGapCoefficient(cal, set, p, opt);
  } else {
    FitMap(cal, set, p, opt, opt.k_G > 0 ? opt.k_G : 1.0);
  }

  CheckPolarity(cal, set, p, expected);
  CheckCoverage(cal, set, p);
  if (opt.algorithm == Algorithm::kPoly || opt.algorithm == Algorithm::kPolyGap)
    CheckCentreOffset(cal, set, p, opt);
  if (opt.compensate) {
    cal.compensation.enabled = true;
    cal.compensation.k = opt.k >= 0 ? opt.k : FitCrosstalk(cal, set, p);
    if (opt.k < 0) CheckBound(cal, "saturation.k", cal.compensation.k, 0.0, 0.6, 1e-4);
  }
  return cal;
}

}  // namespace quadsun
