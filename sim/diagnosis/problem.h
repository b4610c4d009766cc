#pragma once
// The least-squares problem of the diagnosis: the data as the fit sees it, the model of the recorded
// values and the weighted residuals (sim/diagnosis/diagnosis.h gives the equations). The solvers
// that minimise it are in sim/diagnosis/solvers.h.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "models/sensor_model.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/library.h"

namespace quadsun::diagnosis {

inline constexpr double kPi = 3.14159265358979323846;

struct Data {
  std::vector<Eigen::Vector3d> sun;  // truth (truth mode) or the start directions (truthless)
  std::vector<Channels> y;
  std::vector<double> t;     // empty without a t column
  std::vector<uint8_t> use;  // 4 per sample: residual entry used
  size_t M = 0;              // used entries
  double sigma = 0;          // noise per entry [V]
  bool adc = false;
  double fs = 0;
  bool truthless = false, intensity = false;
  int threads = 1;
  double y_max = 0;  // largest recorded value (saturation start value)
};

// Standard normal distribution and density.
inline double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
inline double phi(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * kPi); }

// E[clip(mu + n, 0, fs)], n ~ N(0, s^2): the expected value an ADC records.
double ClipMean(double mu, double s, double fs);

inline Eigen::Vector3d SunFromTan(double u, double v) {
  return Eigen::Vector3d(u, v, 1).normalized();
}

struct Problem {
  const Data* d = nullptr;
  SensorConfig base;  // nominal without noise and ADC, G given
  std::vector<const Candidate*> active;
  std::vector<double> v0, scale, lo, hi;  // natural units, G first
  std::vector<std::string> keys;          // scenario keys, irradiance.G_V first
  // Truthless: per-sample nuisance (u, v, a), the state warm starts come from.
  mutable std::vector<Eigen::Vector3d> nuisance;

  int n() const { return static_cast<int>(v0.size()); }
  int NuisancePerSample() const { return d->truthless ? (d->intensity ? 3 : 2) : 0; }

  // Natural values of scaled parameters x (clamped to the bounds).
  std::vector<double> Natural(const Eigen::VectorXd& x) const;
  // The model configuration for natural values v.
  SensorConfig Build(const std::vector<double>& v) const;
  // The expected recorded value of a noiseless signal V (the ADC's clip when the nominal has one).
  double Expect(double V) const { return d->adc ? ClipMean(V, d->sigma, d->fs) : V; }
  // Weighted residuals at scaled parameters x (length 4 * samples; unused entries 0). Truthless:
  // each sample's direction is solved first (warm-started from `nuisance`, stored when `store`).
  void Residuals(const Eigen::VectorXd& x, Eigen::VectorXd& r, bool store = false) const;
};

// G and the parameters of `active`, starting from the nominal model (or the given values).
Problem MakeProblem(const Data& d, const SensorConfig& base, double G,
                    const std::vector<const Candidate*>& active,
                    const std::vector<double>& values_or_empty, const SensorConfig& nominal);

// The model's expected recorded values at natural values v.
std::vector<Channels> ModelValues(const Problem& p, const std::vector<double>& v);

// Initial directions for truthless mode from the ratios of a round spot (gap ignored).
Eigen::Vector3d StartDirection(const Channels& y, const SensorConfig& c);

}  // namespace quadsun::diagnosis
