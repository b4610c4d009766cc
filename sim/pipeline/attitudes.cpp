#include "sim/pipeline/attitudes.h"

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

namespace {
template <class... T>
struct Overloaded : T... {
  using T::operator()...;
};
// Clang 14 (Debian 12) has no class template argument deduction for aggregates.
template <class... T>
Overloaded(T...) -> Overloaded<T...>;

std::string CheckKind(const GridAttitudes& g) {
  std::string m = CheckRange(g.alpha_x_deg, "alpha_x_deg", -89.9, 89.9);
  return m.empty() ? CheckRange(g.alpha_y_deg, "alpha_y_deg", -89.9, 89.9) : m;
}
std::string CheckKind(const ConeAttitudes& c) {
  std::string m = CheckRange(c.theta_deg, "theta_deg", 0, 89.9);
  return m.empty() ? CheckRange(c.phi_deg, "phi_deg", -360, 360) : m;
}
std::string CheckKind(const GroundTestAttitudes& g) {
  std::string m = CheckRange(g.rotation_deg, "rotation_deg", -89.9, 89.9);
  if (m.empty() && !(std::abs(g.inclination_deg) < 89.9))
    m = "attitudes.inclination_deg must be in (-89.9, 89.9)";
  return m;
}
std::string CheckKind(const SpinAttitudes& s) {
  if (!(s.spin_period_s > 0 && s.rate_hz > 0 && s.duration_s > 0))
    return "attitudes.spin_period_s, rate_hz and duration_s must be > 0";
  if (s.duration_s * s.rate_hz > 1e8)
    return "attitudes.duration_s * rate_hz must not exceed 1e8 samples";
  if (!(s.max_off_axis_deg > 0 && s.max_off_axis_deg < 90))
    return "attitudes.max_off_axis_deg must be in (0, 90)";
  return "";
}
std::string CheckKind(const FileAttitudes& f) {
  if (f.path.empty()) return "attitudes.path must name a CSV file for kind = \"file\"";
  if (!std::ifstream(f.path)) return "attitudes.path names a file that cannot be opened: " + f.path;
  return "";
}
}  // namespace

bool AttitudeKindNamed(const std::string& name, AttitudeKind& out) {
  bool found = false;
  auto each = [&]<class T>(T) {
    if (!found && name == T::kKind) out = T{}, found = true;
  };
  each(GridAttitudes{}), each(ConeAttitudes{}), each(GroundTestAttitudes{}), each(SpinAttitudes{}),
      each(FileAttitudes{});
  return found;
}

std::string AttitudeKindNames() { return "grid, cone, ground_test, spin, file"; }

std::string AttitudeSpec::Validate() const {
  const std::string m = std::visit([](const auto& k) { return CheckKind(k); }, set);
  const TemperatureLaw& T = temperature;
  if (!m.empty()) return m;
  if (!(std::isfinite(T.T_C) && T.T_C > -273.15 && T.T_C < 1000))
    return "temperature.T_C must be a temperature in (-273.15, 1000) deg C";
  if (!(std::isfinite(T.amplitude_K) && T.amplitude_K >= 0 && T.amplitude_K < 500))
    return "temperature.amplitude_K must be in [0, 500)";
  if (!(std::isfinite(T.period_s) && T.period_s > 0))
    return "temperature.period_s must be finite and > 0";
  if (!std::isfinite(T.phase_deg)) return "temperature.phase_deg must be finite";
  return "";
}

bool BlockwiseAttitudes(const AttitudeSpec& spec) {
  return spec.As<GridAttitudes>() || spec.As<ConeAttitudes>() || spec.As<GroundTestAttitudes>();
}

double AttitudeCount(const AttitudeSpec& s) {
  return std::visit(
      Overloaded{
          [](const GridAttitudes& g) { return double(g.alpha_x_deg.n) * g.alpha_y_deg.n; },
          [](const ConeAttitudes& c) { return double(c.phi_deg.n) * c.theta_deg.n; },
          [](const GroundTestAttitudes& g) { return double(g.rotation_deg.n); },
          [](const SpinAttitudes& p) { return std::floor(p.duration_s * p.rate_hz); },
          [](const FileAttitudes&) { return 0.0; },
      },
      s.set);
}

// Samples [k0, k0 + m) of the kinds whose sample k is a function of k; GenerateAttitudes makes the
// whole set with it, the streamed sweep one block at a time. Row-major over (axis1, axis0):
// k = j * n0 + i.
AttitudeSet GenerateAttitudeBlock(const AttitudeSpec& spec, size_t k0, size_t m) {
  if (!BlockwiseAttitudes(spec))
    throw std::logic_error(std::string("GenerateAttitudeBlock: kind ") + spec.Kind() +
                           " is generated whole");
  AttitudeSet set;
  set.temperature = spec.temperature;
  set.first = k0;
  auto axis = [](const Range& r, std::vector<double>& v) {
    for (int i = 0; i < r.n; ++i) v.push_back(r.At(i));
  };
  const GridAttitudes* grid = spec.As<GridAttitudes>();
  const ConeAttitudes* cone = spec.As<ConeAttitudes>();
  const GroundTestAttitudes* ground = spec.As<GroundTestAttitudes>();
  if (grid) {
    set.axis0_name = "alpha_x_deg";
    set.axis1_name = "alpha_y_deg";
    axis(grid->alpha_x_deg, set.axis0);
    axis(grid->alpha_y_deg, set.axis1);
  } else if (cone) {
    set.axis0_name = "phi_deg";
    set.axis1_name = "theta_deg";
    axis(cone->phi_deg, set.axis0);
    axis(cone->theta_deg, set.axis1);
  } else {
    set.axis0_name = "rotation_deg";
    axis(ground->rotation_deg, set.axis0);
  }
  set.sun.resize(m);
  set.t_s.assign(m, 0.0);
  const size_t nx = set.axis0.size();
  if (m == 0 || nx == 0) return set;
  if (grid) {  // the tangents of the axis values the block uses, once each
    const size_t j0 = k0 / nx, j1 = (k0 + m - 1) / nx;
    std::vector<double> tx(nx), ty(j1 - j0 + 1);
    for (size_t i = 0; i < nx; ++i) tx[i] = std::tan(set.axis0[i] * kDeg);
    for (size_t j = j0; j <= j1; ++j) ty[j - j0] = std::tan(set.axis1[j] * kDeg);
    for (size_t q = 0; q < m; ++q) {
      const size_t k = k0 + q;
      set.sun[q] = Eigen::Vector3d(tx[k % nx], ty[k / nx - j0], 1.0).normalized();
    }
  } else if (cone) {
    for (size_t q = 0; q < m; ++q) {
      const size_t k = k0 + q;
      const double ph = set.axis0[k % nx], th = set.axis1[k / nx];
      set.sun[q] = Eigen::Vector3d(std::sin(th * kDeg) * std::cos(ph * kDeg),
                                   std::sin(th * kDeg) * std::sin(ph * kDeg), std::cos(th * kDeg));
    }
  } else {
    const double b = ground->inclination_deg * kDeg;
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
  b.first = s.first + k0;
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
  if (const SpinAttitudes* spin = spec.As<SpinAttitudes>()) {
    const SpinAttitudes& p = *spin;
    const double tilt = p.axis_tilt_deg * kDeg, eta = p.sun_angle_deg * kDeg;
    const Eigen::Vector3d axis(std::sin(tilt), 0.0, std::cos(tilt));
    // Sun at angle eta from the axis, starting in the plane of the axis and the boresight.
    const Eigen::Vector3d perp = Eigen::Vector3d(std::cos(tilt), 0.0, -std::sin(tilt));
    const Eigen::Vector3d s0 = std::cos(eta) * axis - std::sin(eta) * perp;
    const long n = static_cast<long>(std::floor(p.duration_s * p.rate_hz));
    const double cos_max = std::cos(p.max_off_axis_deg * kDeg);
    for (long k = 0; k < n; ++k) {
      const double t = p.t0_s + k / p.rate_hz;
      const double angle = -2 * std::numbers::pi * t / p.spin_period_s;
      const Eigen::Vector3d s = Eigen::AngleAxisd(angle, axis) * s0;
      if (s.z() >= cos_max) push(s.normalized(), t);
    }
  } else if (const FileAttitudes* file = spec.As<FileAttitudes>()) {
    const Recording rec = ReadRecording(file->path, {.require_signals = false});
    for (size_t k = 0; k < rec.sun.size(); ++k)
      push(rec.sun[k], rec.t_s.empty() ? 0.0 : rec.t_s[k]);
    const auto T = rec.aux.find("temp_C");
    if (T != rec.aux.end())
      for (size_t k = 0; k < T->second.size(); ++k) {
        const double v = T->second[k];
        if (!(std::isfinite(v) && v > -273.15 && v < 1000))
          throw InputError(file->path + ":" + std::to_string(rec.line[k]) +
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
