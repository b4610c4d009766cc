#pragma once
// Attitude sets: the sun directions a sweep visits, in the sensor frame (models/optics.h).
//   grid:        alpha_x x alpha_y, s = normalise(tan ax, tan ay, 1) (angles at interfaces [deg])
//   cone:        off-axis angle theta x azimuth phi, s = (sin t cos p, sin t sin p, cos t)
//   ground_test: the paper's Figure 8-a: sensor inclined about X by beta, rotated about Y by gamma:
//                s = R_y(gamma) R_x(beta) z = (sin g cos b, -sin b, cos g cos b)
//   spin:        spinning satellite: spin axis a at `axis_tilt_deg` from the boresight (in the x-z
//                plane), sun at `sun_angle_deg` from a; s(t) rotates about a at 2 pi / period;
//                samples more than `max_off_axis_deg` off the boresight are dropped
//   file:        sun vectors (and t, temp_C) from a CSV or HDF5 recording: sun_x, sun_y, sun_z
//                [, t] [, temp_C]
// Each sample also has its conditions (models/conditions.h): its time and its detector
// temperature, from the file's temp_C column when it has one, else from the [temperature] law
//   T(t) = T_C + amplitude_K sin(2 pi t / period_s + phase_deg)     [deg C]
// (a constant T_C with amplitude 0; 25 deg C when the scenario has no [temperature]).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "models/conditions.h"
#include "sim/io/sun_angles.h"
#include "sim/pipeline/big_vector.h"

namespace quadsun {

struct Range {
  double min = 0, max = 0;
  int n = 1;
  double At(int i) const { return n == 1 ? min : min + (max - min) * i / (n - 1); }
  bool operator==(const Range&) const = default;
};

struct TemperatureLaw {  // [temperature]
  bool given = false;    // the scenario has a [temperature] table (written back only then)
  double T_C = kDefaultTemperature_C;
  double amplitude_K = 0, period_s = 5400, phase_deg = 0;
  double At(double t_s) const {
    return amplitude_K == 0 ? T_C
                            : T_C + amplitude_K * std::sin(2 * std::numbers::pi * t_s / period_s +
                                                           phase_deg * std::numbers::pi / 180);
  }
  bool operator==(const TemperatureLaw&) const = default;
};

// The kinds of attitude set, one type each with its own parameters ([attitudes] keys). Fields(f)
// visits each key with its member and unit (the scenario's reader and writer use it).
struct GridAttitudes {
  static constexpr const char* kKind = "grid";
  Range alpha_x_deg{-15, 15, 61}, alpha_y_deg{-15, 15, 61};
  template <class F>
  void Fields(F&& f) {
    f("alpha_x_deg", alpha_x_deg);
    f("alpha_y_deg", alpha_y_deg);
  }
  bool operator==(const GridAttitudes&) const = default;
};
struct ConeAttitudes {
  static constexpr const char* kKind = "cone";
  Range theta_deg{0, 15, 16}, phi_deg{0, 345, 24};
  template <class F>
  void Fields(F&& f) {
    f("theta_deg", theta_deg);
    f("phi_deg", phi_deg);
  }
  bool operator==(const ConeAttitudes&) const = default;
};
struct GroundTestAttitudes {
  static constexpr const char* kKind = "ground_test";
  double inclination_deg = 5.0;
  Range rotation_deg{-20, 20, 401};
  template <class F>
  void Fields(F&& f) {
    f("inclination_deg", inclination_deg);
    f("rotation_deg", rotation_deg);
  }
  bool operator==(const GroundTestAttitudes&) const = default;
};
struct SpinAttitudes {
  static constexpr const char* kKind = "spin";
  double spin_period_s = 40, rate_hz = 10, duration_s = 400, axis_tilt_deg = 80, sun_angle_deg = 85,
         max_off_axis_deg = 20, t0_s = 0;
  template <class F>
  void Fields(F&& f) {
    f("spin_period_s", spin_period_s);
    f("rate_hz", rate_hz);
    f("duration_s", duration_s);
    f("axis_tilt_deg", axis_tilt_deg);
    f("sun_angle_deg", sun_angle_deg);
    f("max_off_axis_deg", max_off_axis_deg);
    f("t0_s", t0_s);
  }
  bool operator==(const SpinAttitudes&) const = default;
};
struct FileAttitudes {
  static constexpr const char* kKind = "file";
  std::string path;  // resolved relative to the scenario file
  template <class F>
  void Fields(F&& f) {
    f("path", path);
  }
  bool operator==(const FileAttitudes&) const = default;
};
using AttitudeKind =
    std::variant<GridAttitudes, ConeAttitudes, GroundTestAttitudes, SpinAttitudes, FileAttitudes>;

// The kind named `name` with its defaults; false when there is none.
bool AttitudeKindNamed(const std::string& name, AttitudeKind& out);
// "grid, cone, ground_test, spin, file".
std::string AttitudeKindNames();

struct AttitudeSpec {
  AttitudeKind set;            // the kind and its parameters (default: the grid)
  TemperatureLaw temperature;  // the conditions along the path

  const char* Kind() const {
    return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::kKind; }, set);
  }
  template <class T>
  const T* As() const {
    return std::get_if<T>(&set);
  }
  template <class T>
  T* As() {
    return std::get_if<T>(&set);
  }
  std::string Validate() const;  // names the violated constraint as "attitudes.<key> ..."
  bool operator==(const AttitudeSpec&) const = default;
};

struct AttitudeSet {
  BigVector<Eigen::Vector3d> sun;
  BigVector<double> t_s;               // time stamps (0 when not a time series)
  BigVector<double> temp_C;            // per-sample temperature (file column), else empty
  TemperatureLaw temperature;          // the law when temp_C is empty
  std::vector<double> axis0, axis1;    // grid/cone/ground_test axes [deg]; empty otherwise
  std::string axis0_name, axis1_name;  // e.g. "alpha_x_deg"
  size_t first = 0;  // a block's: the index in the whole set of its point 0 (GenerateAttitudeBlock)
  size_t Size() const { return sun.size(); }
  Conditions At(size_t k) const {
    const double t = k < t_s.size() ? t_s[k] : 0.0;
    return {t, k < temp_C.size() ? temp_C[k] : temperature.At(t)};
  }
  // Whether the temperature varies or was given (a recording of the set carries a temp_C column).
  bool HasTemperature() const { return !temp_C.empty() || temperature.given; }
};

// alpha_x, alpha_y [deg] of point k of `set` (a whole set or a block of one): of a grid, exactly
// the axis values the grid is made of (its point set.first + k = j n0 + i), not their round trip
// through the sun vector's tangents, which is off by up to 1e-14 deg; of any other set, AlphaX_deg
// and AlphaY_deg of the sun vector.
inline void PointAngles(const AttitudeSet& set, size_t k, double& ax, double& ay) {
  const size_t n0 = set.axis0.size(), row = set.first + k;
  if (set.axis0_name == "alpha_x_deg" && n0 > 0 && row / n0 < set.axis1.size()) {
    ax = set.axis0[row % n0];
    ay = set.axis1[row / n0];
    return;
  }
  ax = AlphaX_deg(set.sun[k]);
  ay = AlphaY_deg(set.sun[k]);
}

AttitudeSet GenerateAttitudes(const AttitudeSpec& spec);
// Samples [k0, k0 + m) of GenerateAttitudes(spec), bit for bit, without generating the rest (the
// streamed sweeps): for the kinds whose sample k is a function of k (grid, cone, ground_test;
// BlockwiseAttitudes); the axes are whole. Other kinds: std::logic_error.
bool BlockwiseAttitudes(const AttitudeSpec& spec);
// Points the spec generates (an upper bound for spin: samples beyond max_off_axis are dropped; 0
// for file: unknown before reading). A double: a 1e8 x 1e8 grid must be countable to be refused.
double AttitudeCount(const AttitudeSpec& spec);
AttitudeSet GenerateAttitudeBlock(const AttitudeSpec& spec, size_t k0, size_t m);
// Samples [k0, k0 + m) of a generated set (sun, t, temperature).
AttitudeSet SliceAttitudes(const AttitudeSet& set, size_t k0, size_t m);

// An attitude set read block by block: generated per block for the blockwise kinds, generated
// whole (40 B per point kept) and sliced for the others (spin, file).
class AttitudeBlocks {
 public:
  explicit AttitudeBlocks(const AttitudeSpec& spec);
  size_t size() const { return n_; }
  AttitudeSet Block(size_t k0, size_t m) const;  // samples [k0, k0 + m)

 private:
  const AttitudeSpec* spec_;
  AttitudeSet whole_;
  size_t n_ = 0;
};

}  // namespace quadsun
