#include "sim/attitudes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/recording.h"

namespace quadsun {
namespace {
constexpr double kDeg = std::numbers::pi / 180;

std::string CheckRange(const Range& r, const char* name, double lo, double hi) {
  std::ostringstream m;
  if (!(r.n >= 1 && r.n <= 100000000)) {
    m << "attitudes." << name << ".n must be in [1, 1e8] (got " << r.n << ")";
  } else if (!(r.min >= lo && r.max <= hi && r.min <= r.max)) {
    m << "attitudes." << name << " must satisfy " << lo << " <= min <= max <= " << hi << " (got ["
      << r.min << ", " << r.max << "])";
  }
  return m.str();
}
}  // namespace

std::string AttitudeSpec::Validate() const {
  std::string m;
  if (kind == "grid") {
    m = CheckRange(alpha_x_deg, "alpha_x_deg", -89.9, 89.9);
    if (m.empty()) m = CheckRange(alpha_y_deg, "alpha_y_deg", -89.9, 89.9);
  } else if (kind == "cone") {
    m = CheckRange(theta_deg, "theta_deg", 0, 89.9);
    if (m.empty()) m = CheckRange(phi_deg, "phi_deg", -360, 360);
  } else if (kind == "ground_test") {
    m = CheckRange(rotation_deg, "rotation_deg", -89.9, 89.9);
    if (m.empty() && !(std::abs(inclination_deg) < 89.9))
      m = "attitudes.inclination_deg must be in (-89.9, 89.9)";
  } else if (kind == "spin") {
    if (!(spin_period_s > 0 && rate_hz > 0 && duration_s > 0))
      m = "attitudes.spin_period_s, rate_hz and duration_s must be > 0";
    else if (duration_s * rate_hz > 1e8)
      m = "attitudes.duration_s * rate_hz must not exceed 1e8 samples";
    else if (!(max_off_axis_deg > 0 && max_off_axis_deg < 90))
      m = "attitudes.max_off_axis_deg must be in (0, 90)";
  } else if (kind == "file") {
    if (path.empty())
      m = "attitudes.path must name a CSV file for kind = \"file\"";
    else if (!std::ifstream(path))
      m = "attitudes.path names a file that cannot be opened: " + path;
  } else {
    m = "attitudes.kind must be one of grid, cone, ground_test, spin, file (got \"" + kind + "\")";
  }
  const TemperatureLaw& T = temperature;
  if (!m.empty()) return m;
  if (!(std::isfinite(T.T_C) && T.T_C > -273.15 && T.T_C < 1000))
    m = "temperature.T_C must be a temperature in (-273.15, 1000) deg C";
  else if (!(std::isfinite(T.amplitude_K) && T.amplitude_K >= 0 && T.amplitude_K < 500))
    m = "temperature.amplitude_K must be in [0, 500)";
  else if (!(std::isfinite(T.period_s) && T.period_s > 0))
    m = "temperature.period_s must be finite and > 0";
  else if (!std::isfinite(T.phase_deg))
    m = "temperature.phase_deg must be finite";
  return m;
}

bool BlockwiseAttitudes(const AttitudeSpec& spec) {
  return spec.kind == "grid" || spec.kind == "cone" || spec.kind == "ground_test";
}

double AttitudeCount(const AttitudeSpec& s) {
  if (s.kind == "grid") return double(s.alpha_x_deg.n) * s.alpha_y_deg.n;
  if (s.kind == "cone") return double(s.phi_deg.n) * s.theta_deg.n;
  if (s.kind == "ground_test") return s.rotation_deg.n;
  if (s.kind == "spin") return std::floor(s.duration_s * s.rate_hz);
  return 0;
}

// Samples [k0, k0 + m) of the kinds whose sample k is a function of k; GenerateAttitudes makes the
// whole set with it, the streamed sweep one block at a time. Row-major over (axis1, axis0):
// k = j * n0 + i.
AttitudeSet GenerateAttitudeBlock(const AttitudeSpec& spec, size_t k0, size_t m) {
  if (!BlockwiseAttitudes(spec))
    throw std::logic_error("GenerateAttitudeBlock: kind " + spec.kind + " is generated whole");
  AttitudeSet set;
  set.temperature = spec.temperature;
  auto axis = [](const Range& r, std::vector<double>& v) {
    for (int i = 0; i < r.n; ++i) v.push_back(r.At(i));
  };
  if (spec.kind == "grid") {
    set.axis0_name = "alpha_x_deg";
    set.axis1_name = "alpha_y_deg";
    axis(spec.alpha_x_deg, set.axis0);
    axis(spec.alpha_y_deg, set.axis1);
  } else if (spec.kind == "cone") {
    set.axis0_name = "phi_deg";
    set.axis1_name = "theta_deg";
    axis(spec.phi_deg, set.axis0);
    axis(spec.theta_deg, set.axis1);
  } else {
    set.axis0_name = "rotation_deg";
    axis(spec.rotation_deg, set.axis0);
  }
  set.sun.resize(m);
  set.t_s.assign(m, 0.0);
  const size_t nx = set.axis0.size();
  if (m == 0 || nx == 0) return set;
  if (spec.kind == "grid") {  // the tangents of the axis values the block uses, once each
    const size_t j0 = k0 / nx, j1 = (k0 + m - 1) / nx;
    std::vector<double> tx(nx), ty(j1 - j0 + 1);
    for (size_t i = 0; i < nx; ++i) tx[i] = std::tan(set.axis0[i] * kDeg);
    for (size_t j = j0; j <= j1; ++j) ty[j - j0] = std::tan(set.axis1[j] * kDeg);
    for (size_t q = 0; q < m; ++q) {
      const size_t k = k0 + q;
      set.sun[q] = Eigen::Vector3d(tx[k % nx], ty[k / nx - j0], 1.0).normalized();
    }
  } else if (spec.kind == "cone") {
    for (size_t q = 0; q < m; ++q) {
      const size_t k = k0 + q;
      const double ph = set.axis0[k % nx], th = set.axis1[k / nx];
      set.sun[q] = Eigen::Vector3d(std::sin(th * kDeg) * std::cos(ph * kDeg),
                                   std::sin(th * kDeg) * std::sin(ph * kDeg), std::cos(th * kDeg));
    }
  } else {
    const double b = spec.inclination_deg * kDeg;
    for (size_t q = 0; q < m; ++q) {
      const double g = set.axis0[k0 + q];
      set.sun[q] = Eigen::Vector3d(std::sin(g * kDeg) * std::cos(b), -std::sin(b),
                                   std::cos(g * kDeg) * std::cos(b));
    }
  }
  return set;
}

AttitudeSet SliceAttitudes(const AttitudeSet& s, size_t k0, size_t m) {
  AttitudeSet b;
  b.temperature = s.temperature;
  b.axis0 = s.axis0;
  b.axis1 = s.axis1;
  b.axis0_name = s.axis0_name;
  b.axis1_name = s.axis1_name;
  b.sun.assign(s.sun.begin() + k0, s.sun.begin() + k0 + m);
  b.t_s.assign(s.t_s.begin() + k0, s.t_s.begin() + k0 + m);
  if (!s.temp_C.empty()) b.temp_C.assign(s.temp_C.begin() + k0, s.temp_C.begin() + k0 + m);
  return b;
}

AttitudeSet GenerateAttitudes(const AttitudeSpec& spec) {
  if (BlockwiseAttitudes(spec))
    return GenerateAttitudeBlock(spec, 0, static_cast<size_t>(AttitudeCount(spec)));
  AttitudeSet set;  // spin, file
  set.temperature = spec.temperature;
  auto push = [&](const Eigen::Vector3d& s, double t) {
    set.sun.push_back(s);
    set.t_s.push_back(t);
  };
  if (spec.kind == "spin") {
    const double tilt = spec.axis_tilt_deg * kDeg, eta = spec.sun_angle_deg * kDeg;
    const Eigen::Vector3d axis(std::sin(tilt), 0.0, std::cos(tilt));
    // Sun at angle eta from the axis, starting in the plane of the axis and the boresight.
    const Eigen::Vector3d perp = Eigen::Vector3d(std::cos(tilt), 0.0, -std::sin(tilt));
    const Eigen::Vector3d s0 = std::cos(eta) * axis - std::sin(eta) * perp;
    const long n = static_cast<long>(std::floor(spec.duration_s * spec.rate_hz));
    const double cos_max = std::cos(spec.max_off_axis_deg * kDeg);
    for (long k = 0; k < n; ++k) {
      const double t = spec.t0_s + k / spec.rate_hz;
      const double angle = -2 * std::numbers::pi * t / spec.spin_period_s;
      const Eigen::Vector3d s = Eigen::AngleAxisd(angle, axis) * s0;
      if (s.z() >= cos_max) push(s.normalized(), t);
    }
  } else if (spec.kind == "file") {
    const Recording rec = ReadRecording(spec.path, /*require_signals=*/false);
    for (size_t k = 0; k < rec.sun.size(); ++k)
      push(rec.sun[k], rec.t_s.empty() ? 0.0 : rec.t_s[k]);
    const auto T = rec.aux.find("temp_C");
    if (T != rec.aux.end())
      for (size_t k = 0; k < T->second.size(); ++k) {
        const double v = T->second[k];
        if (!(std::isfinite(v) && v > -273.15 && v < 1000))
          throw InputError(spec.path + ":" + std::to_string(rec.line[k]) +
                           ": column temp_C: not a temperature in (-273.15, 1000) deg C");
        set.temp_C.push_back(v);
      }
  }
  return set;
}

AttitudeBlocks::AttitudeBlocks(const AttitudeSpec& spec) : spec_(&spec) {
  if (BlockwiseAttitudes(spec)) {
    n_ = static_cast<size_t>(AttitudeCount(spec));
  } else {
    whole_ = GenerateAttitudes(spec);
    n_ = whole_.Size();
  }
}

AttitudeSet AttitudeBlocks::Block(size_t k0, size_t m) const {
  return BlockwiseAttitudes(*spec_) ? GenerateAttitudeBlock(*spec_, k0, m)
                                    : SliceAttitudes(whole_, k0, m);
}

}  // namespace quadsun
