#include "sim/diagnosis.h"

#include <omp.h>

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>
#include <unsupported/Eigen/NonLinearOptimization>

#include "sim/calibration.h"
#include "sim/errors.h"

namespace quadsun {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad = 180.0 / kPi;

// ---------------------------------------------------------------------------------------------
// The data as the fit sees it.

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

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double phi(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * kPi); }

// E[clip(mu + n, 0, fs)], n ~ N(0, s^2): the expected value an ADC records.
double ClipMean(double mu, double s, double fs) {
  if (mu > 8 * s && mu < fs - 8 * s) return mu;
  const double a = -mu / s, b = (fs - mu) / s;
  return fs * (1 - Phi(b)) + mu * (Phi(b) - Phi(a)) + s * (phi(a) - phi(b));
}

Eigen::Vector3d SunFromTan(double u, double v) { return Eigen::Vector3d(u, v, 1).normalized(); }

// ---------------------------------------------------------------------------------------------
// The library of candidate effects.

struct ParamDef {
  const char* key;
  double scale, lo, hi;  // typical size of a change (the fit's unit), bounds
};

struct EffectDef {
  const char* name;
  const char* physics;   // what it is, in words
  bool moves_spot_only;  // absorbed by a free direction (not a truthless candidate)
  std::vector<ParamDef> params;
  // Start values: from the nominal model (its value when the switch is on there) and the data.
  std::function<void(const SensorConfig&, const Data&, double*)> init;
  // Switches the effect on in `c` with parameter values v.
  std::function<void(SensorConfig&, const double*)> apply;
  // The parameter values of a configuration (planted truth).
  std::function<void(const SensorConfig&, double*)> read;
  // Plants the generator's example magnitude into `c` (see ConcealEffects).
  std::function<void(SensorConfig&)> plant;
  std::vector<std::string> excludes;  // candidates it makes redundant
  const char* needs = nullptr;        // a candidate only once this one is in the model
};

const std::vector<EffectDef>& Library() {
  static const std::vector<EffectDef> lib = [] {
    std::vector<EffectDef> L;
    L.push_back({"detector_offset",
                 "the detector is displaced from the pinhole axis (assembly tolerance)",
                 true,
                 {{"dx_mm", 0.01, -2, 2}, {"dy_mm", 0.01, -2, 2}},
                 [](const SensorConfig& n, const Data&, double* v) {
                   v[0] = n.optics.detector_offset.enabled ? n.optics.detector_offset.dx_mm : 0;
                   v[1] = n.optics.detector_offset.enabled ? n.optics.detector_offset.dy_mm : 0;
                 },
                 [](SensorConfig& c, const double* v) {
                   c.optics.detector_offset = {true, v[0], v[1]};
                 },
                 [](const SensorConfig& c, double* v) {
                   v[0] = c.optics.detector_offset.dx_mm;
                   v[1] = c.optics.detector_offset.dy_mm;
                 },
                 [](SensorConfig& c) {
                   c.optics.detector_offset = {true, 0.03, -0.02};
                 },
                 {}});
    L.push_back(
        {"detector_rotation",
         "the detector is clocked about the boresight relative to the sensor axes",
         true,
         {{"psi_deg", 0.5, -45, 45}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.optics.detector_rotation.enabled ? n.optics.detector_rotation.psi_deg : 0;
         },
         [](SensorConfig& c, const double* v) {
           c.optics.detector_rotation = {true, v[0]};
         },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.detector_rotation.psi_deg; },
         [](SensorConfig& c) {
           c.optics.detector_rotation = {true, 2.0};
         },
         {}});
    L.push_back(
        {"height",
         "the pinhole sits at another height above the detector than designed",
         true,
         {{"height_mm", 0.05, 0.05, 50}},
         [](const SensorConfig& n, const Data&, double* v) { v[0] = n.optics.pinhole.height_mm; },
         [](SensorConfig& c, const double* v) { c.optics.pinhole.height_mm = v[0]; },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.pinhole.height_mm; },
         [](SensorConfig& c) { c.optics.pinhole.height_mm *= 1.04; },
         {}});
    L.push_back({"gap_width",
                 "the gap between the elements is wider or narrower than designed",
                 false,
                 {{"gap_mm", 0.005, 0, 1}},
                 [](const SensorConfig& n, const Data&, double* v) { v[0] = n.layout.gap_mm; },
                 [](SensorConfig& c, const double* v) { c.layout.gap_mm = v[0]; },
                 [](const SensorConfig& c, double* v) { v[0] = c.layout.gap_mm; },
                 [](SensorConfig& c) { c.layout.gap_mm += 0.03; },
                 {}});
    L.push_back(
        {"pinhole_diameter",
         "the pinhole is larger or smaller than designed",
         false,
         {{"diameter_mm", 0.01, 0.01, 20}},
         [](const SensorConfig& n, const Data&, double* v) { v[0] = n.optics.pinhole.diameter_mm; },
         [](SensorConfig& c, const double* v) { c.optics.pinhole.diameter_mm = v[0]; },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.pinhole.diameter_mm; },
         [](SensorConfig& c) { c.optics.pinhole.diameter_mm *= 1.06; },
         {}});
    L.push_back(
        {"refraction",
         "a window (index n fixed at the nominal value) bends the rays onto the detector",
         true,
         {{"window_thickness_mm", 0.05, 0, 50}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.optics.refraction.enabled ? n.optics.refraction.window_thickness_mm : 0;
         },
         [](SensorConfig& c, const double* v) {
           c.optics.refraction.enabled = true;
           c.optics.refraction.window_thickness_mm = std::min(v[0], c.optics.pinhole.height_mm);
         },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.refraction.window_thickness_mm; },
         [](SensorConfig& c) {
           c.optics.refraction = {true, 0.8, 1.5};
         },
         {}});
    L.push_back(
        {"mask_thickness",
         "the mask has a thickness: the hole is a short cylinder and vignettes off axis",
         false,
         {{"thickness_mm", 0.01, 0, 5}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.optics.mask_thickness.enabled ? n.optics.mask_thickness.thickness_mm : 0.0;
         },
         [](SensorConfig& c, const double* v) {
           c.optics.mask_thickness = {true, v[0]};
         },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.mask_thickness.thickness_mm; },
         [](SensorConfig& c) {
           c.optics.mask_thickness = {true, 0.08};
         },
         {}});
    L.push_back(
        {"solar_disc",
         "the sun is a disc (limb darkening fixed), not a point: the spot edge is blurred",
         false,
         {{"angular_radius_deg", 0.05, 0.01, 5}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.optics.solar_disc.angular_radius_deg;
         },
         [](SensorConfig& c, const double* v) {
           c.optics.solar_disc.enabled = true;
           c.optics.solar_disc.angular_radius_deg = v[0];
         },
         [](const SensorConfig& c, double* v) { v[0] = c.optics.solar_disc.angular_radius_deg; },
         [](SensorConfig& c) {
           c.optics.solar_disc.enabled = true;
           c.optics.solar_disc.angular_radius_deg = 1.0;
         },
         {}});
    L.push_back({"gain_mismatch",
                 "the four channels have different gains (responsivity, transimpedance); mean 1",
                 false,
                 {{"gain_A", 0.005, 0.2, 2}, {"gain_B", 0.005, 0.2, 2}, {"gain_C", 0.005, 0.2, 2}},
                 [](const SensorConfig& n, const Data&, double* v) {
                   const Channels& g = n.electronics.gain_mismatch.gains;
                   const double mean = (g[0] + g[1] + g[2] + g[3]) / 4;
                   for (int i = 0; i < 3; ++i)
                     v[i] = n.electronics.gain_mismatch.enabled ? g[i] / mean : 1.0;
                 },
                 [](SensorConfig& c, const double* v) {
                   c.electronics.gain_mismatch = {true, {v[0], v[1], v[2], 4 - v[0] - v[1] - v[2]}};
                 },
                 [](const SensorConfig& c, double* v) {
                   const Channels& g = c.electronics.gain_mismatch.gains;
                   const double mean = (g[0] + g[1] + g[2] + g[3]) / 4;
                   for (int i = 0; i < 3; ++i) v[i] = g[i] / mean;
                 },
                 [](SensorConfig& c) {
                   c.electronics.gain_mismatch = {true, {1.03, 0.98, 1.01, 0.98}};
                 },
                 {}});
    L.push_back({"dark_offset",
                 "each channel carries its own constant offset (dark current)",
                 false,
                 {{"offset_A_V", 0.001, -1, 1},
                  {"offset_B_V", 0.001, -1, 1},
                  {"offset_C_V", 0.001, -1, 1},
                  {"offset_D_V", 0.001, -1, 1}},
                 [](const SensorConfig& n, const Data&, double* v) {
                   for (int i = 0; i < 4; ++i)
                     v[i] = n.electronics.dark_offset.enabled
                                ? n.electronics.dark_offset.offsets_V[i]
                                : 0.0;
                 },
                 [](SensorConfig& c, const double* v) {
                   c.electronics.dark_offset = {true, {v[0], v[1], v[2], v[3]}};
                 },
                 [](const SensorConfig& c, double* v) {
                   for (int i = 0; i < 4; ++i) v[i] = c.electronics.dark_offset.offsets_V[i];
                 },
                 [](SensorConfig& c) {
                   c.electronics.dark_offset = {true, {0.006, 0.003, 0.008, 0.004}};
                 },
                 {"stray_light"}});
    L.push_back(
        {"stray_light",
         "a diffuse pedestal common to all four channels (albedo, internal reflections)",
         false,
         {{"pedestal_V", 0.001, -1, 1}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.irradiance.stray_light.enabled ? n.irradiance.stray_light.pedestal_V : 0.0;
         },
         [](SensorConfig& c, const double* v) {
           c.irradiance.stray_light = {true, v[0]};
         },
         [](const SensorConfig& c, double* v) { v[0] = c.irradiance.stray_light.pedestal_V; },
         [](SensorConfig& c) {
           c.irradiance.stray_light = {true, 0.01};
         },
         {"dark_offset"}});
    L.push_back({"saturation",
                 "an element saturates at its reverse-bias limit U_sat (paper sec. 4, eq. 18)",
                 false,
                 {{"U_sat_V", 0.005, 1e-3, 100}},
                 [](const SensorConfig& n, const Data& d, double* v) {
                   v[0] = n.electronics.saturation.enabled ? n.electronics.saturation.U_sat_V
                                                           : d.y_max;
                 },
                 [](SensorConfig& c, const double* v) {
                   c.electronics.saturation.enabled = true;
                   c.electronics.saturation.U_sat_V = v[0];
                 },
                 [](const SensorConfig& c, double* v) { v[0] = c.electronics.saturation.U_sat_V; },
                 [](SensorConfig& c) {
                   c.electronics.saturation = {true, 0.85 * c.irradiance.G_V, 0.0};
                 },
                 {}});
    L.push_back(
        {"crosstalk",
         "a saturated element leaks k/2 of its excess into each neighbour (eq. 18)",
         false,
         {{"crosstalk_k", 0.02, 0, 0.99}},
         [](const SensorConfig& n, const Data&, double* v) {
           v[0] = n.electronics.saturation.crosstalk_k > 0 ? n.electronics.saturation.crosstalk_k
                                                           : 0.05;
         },
         [](SensorConfig& c, const double* v) { c.electronics.saturation.crosstalk_k = v[0]; },
         [](const SensorConfig& c, double* v) { v[0] = c.electronics.saturation.crosstalk_k; },
         [](SensorConfig& c) {
           c.electronics.saturation = {true, 0.85 * c.irradiance.G_V, 0.08};
         },
         {},
         "saturation"});
    L.push_back({"cosine",
                 "the aperture's projected area falls as cos(theta) off axis",
                 false,
                 {},
                 [](const SensorConfig&, const Data&, double*) {},
                 [](SensorConfig& c, const double*) { c.irradiance.cosine.enabled = true; },
                 [](const SensorConfig&, double*) {},
                 [](SensorConfig& c) { c.irradiance.cosine.enabled = true; },
                 {}});
    return L;
  }();
  return lib;
}

const EffectDef* FindEffect(const std::string& name) {
  for (const EffectDef& e : Library())
    if (name == e.name) return &e;
  return nullptr;
}

// Whether the nominal model already carries the effect (so the generator cannot hide it).
bool InNominal(const SensorConfig& n, const std::string& name) {
  if (name == "detector_offset") return n.optics.detector_offset.enabled;
  if (name == "detector_rotation") return n.optics.detector_rotation.enabled;
  if (name == "refraction") return n.optics.refraction.enabled;
  if (name == "mask_thickness") return n.optics.mask_thickness.enabled;
  if (name == "solar_disc") return n.optics.solar_disc.enabled;
  if (name == "gain_mismatch") return n.electronics.gain_mismatch.enabled;
  if (name == "dark_offset") return n.electronics.dark_offset.enabled;
  if (name == "stray_light") return n.irradiance.stray_light.enabled;
  if (name == "saturation") return n.electronics.saturation.enabled;
  if (name == "crosstalk")
    return n.electronics.saturation.enabled && n.electronics.saturation.crosstalk_k > 0;
  if (name == "cosine") return n.irradiance.cosine.enabled;
  return false;  // height, gap, diameter: always in the model, a value to refine
}

// ---------------------------------------------------------------------------------------------
// The model of the recorded values and the least-squares problem.

// Noise-free channels of one sample (direction s, signal scale a), electronics up to saturation.
Channels PredictOne(const SensorConfig& c, const Eigen::Vector3d& s, double a) {
  Channels U = IdealSignals(c, s);
  for (double& u : U) u *= a;
  const double ped = c.irradiance.stray_light.enabled ? c.irradiance.stray_light.pedestal_V : 0.0;
  Channels V = ApplyGainOffset(c.electronics, U, ped);
  ApplySaturation(c.electronics.saturation, V);
  return V;
}

struct Problem {
  const Data* d = nullptr;
  SensorConfig base;  // nominal without noise and ADC, G given
  std::vector<const EffectDef*> active;
  std::vector<double> v0, scale, lo, hi;  // natural units, G first
  std::vector<std::string> keys;
  // Truthless: per-sample nuisance (u, v, a), the state warm starts come from.
  mutable std::vector<Eigen::Vector3d> nuisance;

  int n() const { return static_cast<int>(v0.size()); }
  int NuisancePerSample() const { return d->truthless ? (d->intensity ? 3 : 2) : 0; }

  std::vector<double> Natural(const Eigen::VectorXd& x) const {
    std::vector<double> v(v0.size());
    for (size_t j = 0; j < v.size(); ++j) v[j] = std::clamp(v0[j] + scale[j] * x[j], lo[j], hi[j]);
    return v;
  }
  SensorConfig Build(const std::vector<double>& v) const {
    SensorConfig c = base;
    c.irradiance.G_V = v[0];
    size_t o = 1;
    for (const EffectDef* e : active) {
      e->apply(c, v.data() + o);
      o += e->params.size();
    }
    return c;
  }

  double Expect(double V) const { return d->adc ? ClipMean(V, d->sigma, d->fs) : V; }

  // Truthless: solves sample k's nuisance from `start`; writes its 4 weighted residuals.
  Eigen::Vector3d SolveSample(const SensorConfig& c, size_t k, Eigen::Vector3d q, double* r) const {
    const int np = NuisancePerSample();
    const Channels& y = d->y[k];
    const uint8_t* use = &d->use[4 * k];
    auto res = [&](const Eigen::Vector3d& qq, Eigen::Vector4d& e) {
      const Channels V = PredictOne(c, SunFromTan(qq[0], qq[1]), qq[2]);
      for (int i = 0; i < 4; ++i) e[i] = use[i] ? (y[i] - Expect(V[i])) / d->sigma : 0.0;
    };
    Eigen::Vector4d e, et;
    res(q, e);
    double cost = e.squaredNorm(), lambda = 1e-3;
    const double h[3] = {1e-7, 1e-7, 1e-7};
    for (int it = 0; it < 40; ++it) {
      Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
      for (int j = 0; j < np; ++j) {
        Eigen::Vector3d qp = q;
        qp[j] += h[j];
        res(qp, et);
        J.col(j) = (et - e) / h[j];
      }
      const Eigen::Matrix3d JtJ = J.transpose() * J;
      const Eigen::Vector3d g = J.transpose() * e;
      bool accepted = false;
      for (int tries = 0; tries < 12 && !accepted; ++tries) {
        Eigen::Matrix3d A = JtJ;
        for (int j = 0; j < 3; ++j) A(j, j) = j < np ? A(j, j) * (1 + lambda) + 1e-12 : 1.0;
        Eigen::Vector3d delta = -A.ldlt().solve(g);
        if (np < 3) delta[2] = 0;
        if (np < 2) delta[1] = 0;
        Eigen::Vector3d qn = q + delta;
        res(qn, et);
        const double cn = et.squaredNorm();
        if (cn <= cost) {
          const double step = delta.norm();
          q = qn;
          e = et;
          const bool done = cost - cn < 1e-14 * (1 + cost) || step < 1e-13;
          cost = cn;
          lambda = std::max(lambda * 0.2, 1e-9);
          accepted = true;
          if (done) it = 1000;
        } else {
          lambda *= 10;
        }
      }
      if (!accepted) break;
    }
    for (int i = 0; i < 4; ++i) r[i] = e[i];
    return q;
  }

  // Weighted residuals at scaled parameters x (length 4 * samples; unused entries 0).
  void Residuals(const Eigen::VectorXd& x, Eigen::VectorXd& r, bool store = false) const {
    const SensorConfig c = Build(Natural(x));
    const size_t N = d->y.size();
    r.resize(4 * N);
    if (d->truthless) {
#pragma omp parallel for schedule(dynamic, 64) num_threads(d->threads)
      for (long k = 0; k < static_cast<long>(N); ++k) {
        const Eigen::Vector3d q = SolveSample(c, k, nuisance[k], r.data() + 4 * k);
        if (store) nuisance[k] = q;
      }
      return;
    }
    constexpr size_t kChunk = 256;
    const long chunks = static_cast<long>((N + kChunk - 1) / kChunk);
#pragma omp parallel num_threads(d->threads)
    {
      std::vector<Sample> buf(kChunk);
#pragma omp for schedule(static)
      for (long ch = 0; ch < chunks; ++ch) {
        const size_t k0 = ch * kChunk, m = std::min(kChunk, N - k0);
        SimulateMany(c, d->sun.data() + k0, m, 0, 0, buf.data());
        for (size_t k = 0; k < m; ++k)
          for (int i = 0; i < 4; ++i) {
            const size_t e = 4 * (k0 + k) + i;
            r[e] = d->use[e] ? (d->y[k0 + k][i] - Expect(buf[k].volts[i])) / d->sigma : 0.0;
          }
      }
    }
  }
};

struct LmFunctor {
  typedef double Scalar;
  const Problem* p;
  int m_values;
  int values() const { return m_values; }
  int inputs() const { return p->n(); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    p->Residuals(x, f);
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& J) const {
    Eigen::VectorXd f0, f1;
    p->Residuals(x, f0, /*store=*/true);  // the accepted point: warm starts from here
    J.resize(f0.size(), x.size());
    for (int j = 0; j < x.size(); ++j) {
      Eigen::VectorXd xp = x;
      double h = 1e-6;
      if (p->v0[j] + p->scale[j] * (x[j] + h) > p->hi[j]) h = -h;
      xp[j] += h;
      p->Residuals(xp, f1);
      J.col(j) = (f1 - f0) / h;
    }
    return 0;
  }
};

struct FitOutcome {
  std::vector<double> v, sigma;
  FitQuality q;
  double chi2 = 0;
  std::vector<Eigen::Vector3d> nuisance;
  Eigen::MatrixXd cov;  // natural units
};

FitOutcome Fit(Problem& p) {
  const Data& d = *p.d;
  LmFunctor f{&p, static_cast<int>(4 * d.y.size())};
  Eigen::LevenbergMarquardt<LmFunctor> lm(f);
  lm.parameters.maxfev = 60;
  lm.parameters.ftol = 1e-9;
  lm.parameters.xtol = 1e-9;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.n());
  lm.minimize(x);
  FitOutcome out;
  Eigen::VectorXd r;
  p.Residuals(x, r, /*store=*/true);
  Eigen::MatrixXd J;
  f.df(x, J);
  out.v = p.Natural(x);
  out.chi2 = r.squaredNorm();
  const double nuis = double(p.NuisancePerSample()) * d.y.size();
  const double dof = std::max(1.0, double(d.M) - p.n() - nuis);
  out.q.n_params = p.n();
  out.q.chi2_dof = out.chi2 / dof;
  out.q.rms_V = d.sigma * std::sqrt(out.chi2 / double(d.M));
  out.q.bic = out.chi2 + p.n() * std::log(double(d.M));
  // Covariance from the SVD of J (scaled units), inflated when the fit is worse than the noise.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  Eigen::VectorXd inv(s.size());
  for (int i = 0; i < s.size(); ++i) inv[i] = s[i] > 1e-9 * s[0] ? 1 / (s[i] * s[i]) : 1e30;
  const Eigen::MatrixXd cs =
      svd.matrixV() * inv.asDiagonal() * svd.matrixV().transpose() * std::max(1.0, out.q.chi2_dof);
  const Eigen::VectorXd sc = Eigen::Map<const Eigen::VectorXd>(p.scale.data(), p.n());
  out.cov = sc.asDiagonal() * cs * sc.asDiagonal();
  for (int j = 0; j < p.n(); ++j) out.sigma.push_back(std::sqrt(out.cov(j, j)));
  out.nuisance = p.nuisance;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Noise estimate.

double Median(std::vector<double> a) {
  if (a.empty()) return NAN;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return a[a.size() / 2];
}

// Pooled variance of repeated sun vectors; 0 when fewer than 10 repeat.
double RepeatSigma(const Data& d, double dark_V, std::string& method) {
  std::map<std::array<double, 3>, std::vector<size_t>> groups;
  for (size_t k = 0; k < d.sun.size(); ++k)
    groups[{d.sun[k].x(), d.sun[k].y(), d.sun[k].z()}].push_back(k);
  double ss = 0;
  size_t dof = 0, repeated = 0;
  for (const auto& [key, idx] : groups) {
    if (idx.size() < 2) continue;
    ++repeated;
    for (int i = 0; i < 4; ++i) {
      double mean = 0;
      for (size_t k : idx) mean += d.y[k][i];
      mean /= idx.size();
      if (d.adc && mean < dark_V) continue;  // clipped at 0: a biased variance
      for (size_t k : idx) ss += (d.y[k][i] - mean) * (d.y[k][i] - mean);
      dof += idx.size() - 1;
    }
  }
  if (repeated < 10 || dof < 20) return 0;
  std::ostringstream m;
  m << "pooled variance of " << repeated << " repeated sun vectors (" << dof
    << " degrees of freedom)";
  method = m.str();
  return std::sqrt(ss / dof);
}

// Second differences of baseline residuals along the recording's order.
double SecondDifferenceSigma(const Data& d, const std::vector<Channels>& model, double dark_V,
                             std::string& method) {
  const size_t N = d.sun.size();
  std::vector<double> step(N, NAN);
  for (size_t k = 1; k < N; ++k) {
    const double c = std::clamp(d.sun[k].dot(d.sun[k - 1]), -1.0, 1.0);
    step[k] = std::acos(c);
  }
  std::vector<double> steps(step.begin() + std::min<size_t>(1, N), step.end());
  const double typical = Median(steps);
  std::vector<double> dd;
  for (size_t k = 1; k + 1 < N; ++k) {
    const double a = step[k], b = step[k + 1];
    if (!(a <= 2 * typical && b <= 2 * typical && a >= 0.5 * b && b >= 0.5 * a)) continue;
    for (int i = 0; i < 4; ++i) {
      bool ok = true;
      for (size_t j = k - 1; j <= k + 1; ++j) ok = ok && (!d.adc || d.y[j][i] > dark_V);
      if (!ok) continue;
      auto r = [&](size_t j) { return d.y[j][i] - model[j][i]; };
      dd.push_back(r(k - 1) - 2 * r(k) + r(k + 1));
    }
  }
  if (dd.size() < 20) return 0;
  // A MAD scale first, then the variance of the d within 4 of those scales (the truncated normal's
  // variance is (1 - 2 c phi(c) / (2 Phi(c) - 1)) of the full one, c = 4): as robust to the few
  // triples at kinks, but not biased by the ADC lattice the median of quantised data sits on.
  std::vector<double> a(dd.size());
  for (size_t i = 0; i < dd.size(); ++i) a[i] = std::abs(dd[i]);
  const double s_mad = 1.4826 * Median(a);
  constexpr double c = 4;
  double ss = 0;
  size_t kept = 0;
  for (double v : dd)
    if (std::abs(v) <= c * s_mad) {
      ss += v * v;
      ++kept;
    }
  if (kept < 20 || !(s_mad > 0)) return 0;
  const double truncation = 1 - 2 * c * phi(c) / (2 * Phi(c) - 1);
  std::ostringstream m;
  m << "second differences of the baseline residuals along the recording (" << dd.size()
    << " triples of neighbouring samples; variance within 4 MAD scales, " << dd.size() - kept
    << " outlying triples left out)";
  method = m.str();
  return std::sqrt(ss / kept / truncation / 6.0);
}

// ---------------------------------------------------------------------------------------------
// Locate.

std::string Fmt(double v, int prec = 3) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}
std::string Pct(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << (v >= 0 ? "+" : "") << 100 * v << " %";
  return s.str();
}

double AlphaX(const Eigen::Vector3d& s) { return std::atan2(s.x(), s.z()) * kRad; }
double AlphaY(const Eigen::Vector3d& s) { return std::atan2(s.y(), s.z()) * kRad; }

ResidualMap MakeMap(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                    const std::vector<Channels>& model, int n = 15) {
  ResidualMap m;
  m.nx = m.ny = n;
  m.ax0 = m.ay0 = 1e300;
  m.ax1 = m.ay1 = -1e300;
  for (const auto& s : dirs) {
    m.ax0 = std::min(m.ax0, AlphaX(s));
    m.ax1 = std::max(m.ax1, AlphaX(s));
    m.ay0 = std::min(m.ay0, AlphaY(s));
    m.ay1 = std::max(m.ay1, AlphaY(s));
  }
  if (m.ax1 <= m.ax0) m.ax1 = m.ax0 + 1;
  if (m.ay1 <= m.ay0) m.ay1 = m.ay0 + 1;
  std::vector<double> ss(n * n, 0);
  std::vector<size_t> cnt(n * n, 0);
  for (size_t k = 0; k < dirs.size(); ++k) {
    const int i = std::min(n - 1, int((AlphaX(dirs[k]) - m.ax0) / (m.ax1 - m.ax0) * n));
    const int j = std::min(n - 1, int((AlphaY(dirs[k]) - m.ay0) / (m.ay1 - m.ay0) * n));
    for (int c = 0; c < 4; ++c)
      if (d.use[4 * k + c]) {
        const double r = (d.y[k][c] - model[k][c]) / d.sigma;
        ss[j * n + i] += r * r;
        ++cnt[j * n + i];
      }
  }
  m.value.assign(n * n, NAN);
  for (int c = 0; c < n * n; ++c)
    if (cnt[c]) m.value[c] = std::sqrt(ss[c] / cnt[c]);
  return m;
}

std::vector<Region> Locate(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                           const std::vector<Channels>& model, double G, ResidualMap& map) {
  std::vector<Region> out;
  const size_t N = d.y.size();
  const char* ch = "ABCD";
  auto res = [&](size_t k, int i) { return d.y[k][i] - model[k][i]; };
  // Per channel.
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
      out.push_back({"channel",
                     std::string("channel ") + ch[i] + ": residual RMS " + Fmt(std::sqrt(chi), 3) +
                         " sigma (" + Fmt(1e3 * std::sqrt(ss / n), 3) + " mV) over " +
                         std::to_string(n) + " samples, mean " + Fmt(1e3 * sum / n, 3) + " mV",
                     z});
  }
  // Against signal level: quantile bins of the measured level among lit samples.
  for (int i = 0; i < 4; ++i) {
    std::vector<size_t> lit;
    for (size_t k = 0; k < N; ++k)
      if (d.use[4 * k + i] && d.y[k][i] > 0.05 * G) lit.push_back(k);
    if (lit.size() < 50) continue;
    std::sort(lit.begin(), lit.end(), [&](size_t a, size_t b) { return d.y[a][i] < d.y[b][i]; });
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
      t << "channel " << ch[i] << " at " << Fmt(d.y[lit[j0]][i], 3) << "-"
        << Fmt(d.y[lit[j1 - 1]][i], 3) << " V (" << size_t(n) << " samples): residual "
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
      out.push_back({"level", t.str(), std::abs(z)});
      b = e + 1;
    }
  }
  // Over attitude.
  map = MakeMap(d, dirs, model);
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
      out.push_back({"attitude",
                     "over attitude: residual RMS above 3 sigma in " + std::to_string(hot) +
                         " of " + std::to_string(occupied) + " occupied cells (" +
                         Fmt(100.0 * hot / occupied, 3) + " %); the largest, " + Fmt(worst, 3) +
                         " sigma, at alpha = (" + Fmt(cx, 3) + ", " + Fmt(cy, 3) + ") deg",
                     worst});
    }
  }
  // Over time.
  if (!d.t.empty()) {
    constexpr int kBins = 20;
    const auto [lo, hi] = std::minmax_element(d.t.begin(), d.t.end());
    const double t0 = *lo, t1 = std::max(*hi, *lo + 1e-9);
    std::vector<double> ss(kBins, 0);
    std::vector<size_t> cnt(kBins, 0);
    for (size_t k = 0; k < N; ++k) {
      const int b = std::min(kBins - 1, int((d.t[k] - t0) / (t1 - t0) * kBins));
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
      out.push_back({"time",
                     "t " + Fmt(t0 + b * w, 5) + "-" + Fmt(t0 + e * w, 5) + " s: residual RMS " +
                         Fmt(std::sqrt(s2 / c2), 3) + " sigma",
                     std::sqrt(s2 / c2)});
      b = e;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

std::vector<Channels> ModelValues(const Problem& p, const std::vector<double>& v) {
  Eigen::VectorXd x(p.n());
  for (int j = 0; j < p.n(); ++j) x[j] = (v[j] - p.v0[j]) / p.scale[j];
  Eigen::VectorXd r;
  p.Residuals(x, r);
  std::vector<Channels> m(p.d->y.size());
  for (size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < 4; ++i) m[k][i] = p.d->y[k][i] - r[4 * k + i] * p.d->sigma;
  return m;
}

Problem MakeProblem(const Data& d, const SensorConfig& base, double G,
                    const std::vector<const EffectDef*>& active,
                    const std::vector<double>& values_or_empty, const SensorConfig& nominal) {
  Problem p;
  p.d = &d;
  p.base = base;
  p.active = active;
  p.keys = {"G_V"};
  p.v0 = {G};
  p.scale = {0.01 * G};
  p.lo = {1e-6};
  p.hi = {1e6};
  for (const EffectDef* e : active) {
    std::vector<double> init(e->params.size());
    if (!init.empty()) e->init(nominal, d, init.data());
    for (size_t j = 0; j < e->params.size(); ++j) {
      p.keys.push_back(e->params[j].key);
      p.v0.push_back(init[j]);
      p.scale.push_back(e->params[j].scale);
      p.lo.push_back(e->params[j].lo);
      p.hi.push_back(e->params[j].hi);
    }
  }
  for (size_t j = 0; j < values_or_empty.size(); ++j) p.v0[j] = values_or_empty[j];
  return p;
}

std::vector<FittedParameter> Params(const Problem& p, const FitOutcome& f, size_t first,
                                    const EffectDef* e) {
  std::vector<FittedParameter> out;
  for (size_t j = 0; j < e->params.size(); ++j)
    out.push_back({p.keys[first + j], f.v[first + j], f.sigma[first + j]});
  if (std::string(e->name) == "gain_mismatch") {  // the dependent fourth gain
    double var = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) var += f.cov(first + a, first + b);
    out.push_back({"gain_D", 4 - out[0].value - out[1].value - out[2].value, std::sqrt(var)});
  }
  return out;
}

// Initial directions for truthless mode from the ratios of a round spot (gap ignored):
// x0 = f(c/r), f(t) = (2/pi)(t sqrt(1 - t^2) + asin t).
Eigen::Vector3d StartDirection(const Channels& y, const SensorConfig& c) {
  const double sum = y[0] + y[1] + y[2] + y[3];
  const double x0 = ((y[1] + y[2]) - (y[0] + y[3])) / sum,
               y0 = ((y[0] + y[1]) - (y[2] + y[3])) / sum;
  auto inv = [](double q) {
    q = std::clamp(q, -0.999, 0.999);
    double a = -1, b = 1;
    for (int i = 0; i < 60; ++i) {
      const double m = 0.5 * (a + b);
      const double f = (2 / kPi) * (m * std::sqrt(1 - m * m) + std::asin(m));
      (f < q ? a : b) = m;
    }
    return 0.5 * (a + b);
  };
  const double r = 0.5 * c.optics.pinhole.diameter_mm, h = c.optics.pinhole.height_mm;
  return Eigen::Vector3d(-r * inv(x0) / h, -r * inv(y0) / h, 1.0);
}

}  // namespace

const std::vector<std::string>& EffectLibrary() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const EffectDef& e : Library()) n.push_back(e.name);
    return n;
  }();
  return names;
}

Diagnosis Diagnose(const Scenario& nominal, const Recording& rec, const DiagnosisOptions& opt) {
  Diagnosis out;
  out.recording = rec.path;
  out.model = nominal.source;
  out.truthless = opt.truthless;
  const SensorConfig& nom = nominal.sensor;
  for (const std::string& name : opt.library)
    if (!FindEffect(name)) throw InputError("--effects: unknown effect '" + name + "'");
  if (rec.signals.size() != rec.sun.size())
    throw InputError(rec.path + ": the recording has no signals");
  const std::string skipped_note = rec.skipped.empty()
                                       ? std::string()
                                       : " (" + std::to_string(rec.skipped.size()) +
                                             " rows skipped; first: " + rec.skipped.front() + ")";
  if (rec.sun.empty()) throw InputError(rec.path + ": no usable rows" + skipped_note);

  Data d;
  d.truthless = opt.truthless;
  d.intensity = opt.fit_intensity;
  d.threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  d.adc = nom.electronics.adc.enabled;
  d.fs = nom.electronics.adc.full_scale_V;
  const double hole = nom.optics.HoleArea_mm2();
  const double G0 = nom.irradiance.EffectiveG_V(hole) * nom.irradiance.sun_distance_au *
                    nom.irradiance.sun_distance_au;  // G at 1 AU
  const double lsb = d.adc ? nom.electronics.adc.Lsb_V() : 0.0;
  out.samples_total = rec.sun.size() + rec.skipped.size();
  out.samples_skipped = rec.skipped.size();
  for (size_t i = 0; i < rec.skipped.size() && i < 20; ++i) out.skipped.push_back(rec.skipped[i]);

  // Dark and saturated-throughout recordings cannot be diagnosed.
  double ymax = -1e300;
  size_t lit_samples = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    ymax = std::max(ymax, m);
    lit_samples += m > 0.05 * G0;
  }
  if (lit_samples == 0)
    throw InputError(rec.path + ": recording is dark: no channel exceeds 5 % of G (" +
                     Fmt(0.05 * G0) + " V) in any row");
  {
    size_t at_top = 0;
    for (const Channels& y : rec.signals) {
      const double m = *std::max_element(y.begin(), y.end());
      at_top += m > 0.05 * G0 && m >= ymax - 0.002 * std::abs(ymax) - 2 * lsb;
    }
    if (at_top > 0.95 * lit_samples && lit_samples > 10)
      throw InputError(rec.path + ": recording is saturated throughout: " + std::to_string(at_top) +
                       " of " + std::to_string(lit_samples) +
                       " lit rows have a channel at the plateau " + Fmt(ymax, 4) + " V");
  }
  d.y_max = ymax;
  // Provisional (or, truthless, the) noise sigma before quantisation.
  double sigma0 = opt.noise_sigma_V > 0 ? opt.noise_sigma_V : 2e-3;
  if (opt.truthless && !(opt.noise_sigma_V > 0)) {
    if (!nom.electronics.noise.enabled || !(nom.electronics.noise.sigma_V > 0))
      throw InputError(
          "truthless mode needs the noise level: give --noise or switch on "
          "effects.noise in " +
          nominal.source);
    sigma0 = nom.electronics.noise.sigma_V;
  }
  // Truthless: a sample's direction needs two lit channels (three with a free intensity).
  const double lit_V = std::max(10 * sigma0, 0.01 * G0);
  for (size_t k = 0; k < rec.sun.size(); ++k) {
    const Channels& y = rec.signals[k];
    if (opt.truthless) {
      int lit = 0;
      for (double v : y) lit += v > lit_V;
      if (lit < (opt.fit_intensity ? 4 : 3)) continue;  // direction not determined
    }
    d.y.push_back(y);
    d.sun.push_back(opt.truthless ? SunFromTan(0, 0) : rec.sun[k]);
    if (!rec.t_s.empty()) d.t.push_back(rec.t_s[k]);
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  d.M = d.use.size();
  out.samples_used = d.y.size();
  const size_t min_samples = opt.truthless ? 20 : 10;
  if (d.y.size() < min_samples)
    throw InputError(rec.path + ": " + std::to_string(d.y.size()) + " usable samples" +
                     (opt.truthless ? " with enough lit channels" : "") +
                     "; the diagnosis needs at least " + std::to_string(min_samples) +
                     " (more than the parameters of any model)" + skipped_note);

  SensorConfig base = nom;
  base.electronics.noise.enabled = false;
  base.electronics.adc.enabled = false;
  base.irradiance.derive_G = false;
  base.irradiance.G_V = G0;

  // Noise: a provisional sigma for the baseline, then the estimate.
  d.sigma = std::sqrt(sigma0 * sigma0 + lsb * lsb / 12);
  std::vector<const EffectDef*> active;
  Problem p = MakeProblem(d, base, G0, active, {}, nom);
  if (opt.truthless) {
    p.nuisance.resize(d.y.size());
    for (size_t k = 0; k < d.y.size(); ++k) p.nuisance[k] = StartDirection(d.y[k], nom);
  }
  FitOutcome cur = Fit(p);
  if (opt.noise_sigma_V > 0) {
    out.noise_method = "given (--noise), quantisation lsb^2/12 added";
  } else if (opt.truthless) {
    out.noise_method =
        "the nominal model's noise switch, quantisation lsb^2/12 added (truthless mode: without "
        "sun vectors the noise cannot be told from model error sample by sample)";
  } else {
    const double dark = 0.05 * G0;
    double s = opt.truthless ? 0.0 : RepeatSigma(d, dark, out.noise_method);
    if (s <= 0) {
      s = SecondDifferenceSigma(d, ModelValues(p, cur.v), dark, out.noise_method);
    }
    if (!(s > 0))
      throw InputError(rec.path +
                       ": cannot estimate the noise (no repeated sun vectors and too "
                       "few neighbouring samples); give it with --noise");
    d.sigma = s;
    p.nuisance = cur.nuisance;
    cur = Fit(p);
  }
  auto directions = [&](const Problem& pr) {
    if (!opt.truthless) return d.sun;
    std::vector<Eigen::Vector3d> s(pr.nuisance.size());
    for (size_t k = 0; k < s.size(); ++k) s[k] = SunFromTan(pr.nuisance[k][0], pr.nuisance[k][1]);
    return s;
  };
  const bool by_differences = out.noise_method.rfind("second differences", 0) == 0;
  const Problem baseline_problem = p;
  const FitOutcome baseline_fit = cur;
  std::vector<std::string> lib = opt.library.empty() ? EffectLibrary() : opt.library;
  std::vector<std::string> excluded;
  // Two passes at most: when sigma came from second differences of the *baseline* residuals, a
  // large model error can leak into it; it is estimated again from the final model's residuals and,
  // if that differs by more than 3 %, the selection reruns with it (docs/diagnosis.md).
  for (int pass = 0; pass < 2; ++pass) {
    out.noise_sigma_V = d.sigma;
    out.baseline = cur.q;
    out.G_baseline = {"G_V", cur.v[0], cur.sigma[0]};
    out.regions = Locate(d, directions(p), ModelValues(p, cur.v), cur.v[0], out.map_before);

    // Name: greedy forward selection by BIC.
    for (int round = 0; round < opt.max_effects; ++round) {
      struct Trial {
        const EffectDef* e;
        FitOutcome f;
        Problem p;
      };
      std::vector<Trial> trials;
      std::vector<CandidateScore> scores;
      for (const std::string& name : lib) {
        const EffectDef* e = FindEffect(name);
        if (std::find(active.begin(), active.end(), e) != active.end()) continue;
        if (std::find(excluded.begin(), excluded.end(), name) != excluded.end()) continue;
        if (opt.truthless && e->moves_spot_only) continue;
        if (name == "cosine" && nom.irradiance.cosine.enabled) continue;
        if (e->needs) {
          const bool have = nom.electronics.saturation.enabled ||
                            std::any_of(active.begin(), active.end(), [&](const EffectDef* a) {
                              return std::string(a->name) == e->needs;
                            });
          if (!have) continue;
        }
        std::vector<const EffectDef*> act = active;
        act.push_back(e);
        Problem q = MakeProblem(d, base, cur.v[0], act, cur.v, nom);
        q.nuisance = p.nuisance;
        FitOutcome f = Fit(q);
        CandidateScore sc{name, cur.q.bic - f.q.bic, f.q, Params(q, f, cur.v.size(), e)};
        scores.push_back(sc);
        trials.push_back({e, std::move(f), std::move(q)});
      }
      if (trials.empty()) break;
      std::vector<size_t> order(trials.size());
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return scores[a].delta_bic > scores[b].delta_bic;
      });
      std::vector<CandidateScore> sorted;
      for (size_t i : order) sorted.push_back(scores[i]);
      out.rounds.push_back(sorted);
      Trial& best = trials[order[0]];
      if (!(sorted[0].delta_bic > opt.significance_bic)) break;
      AddedEffect a;
      a.name = best.e->name;
      a.params = Params(best.p, best.f, cur.v.size(), best.e);
      a.rms_after_V = best.f.q.rms_V;
      a.chi2_dof_after = best.f.q.chi2_dof;
      a.delta_bic = sorted[0].delta_bic;
      a.explanation = best.e->physics;
      for (size_t i = 1; i < sorted.size(); ++i)
        if (sorted[i].delta_bic > opt.significance_bic &&
            sorted[0].delta_bic - sorted[i].delta_bic < opt.ambiguity_bic)
          a.ambiguous_with.push_back(sorted[i].name);
      if (!a.ambiguous_with.empty()) {
        std::vector<std::string> group{a.name};
        group.insert(group.end(), a.ambiguous_with.begin(), a.ambiguous_with.end());
        out.ambiguous.push_back(group);
      }
      for (const std::string& x : best.e->excludes) excluded.push_back(x);
      active.push_back(best.e);
      cur = std::move(best.f);
      p = std::move(best.p);
      out.effects.push_back(a);
    }
    if (pass == 1 || !by_differences || out.effects.empty()) break;
    std::string method;
    const double s1 = SecondDifferenceSigma(d, ModelValues(p, cur.v), 0.05 * G0, method);
    if (!(s1 > 0) || std::abs(s1 / d.sigma - 1) <= 0.03) break;
    d.sigma = s1;
    const auto at = method.find("baseline residuals");
    if (at != std::string::npos) method.replace(at, 18, "fitted model's residuals");
    out.noise_method = method + ", re-estimated after the fit (the baseline's gave " +
                       Fmt(1e3 * out.noise_sigma_V) + " mV)";
    active.clear();
    excluded.clear();
    out.effects.clear();
    out.ambiguous.clear();
    out.rounds.clear();
    p = baseline_problem;
    p.nuisance = baseline_fit.nuisance;
    cur = Fit(p);
  }
  // Uncertainties of the final model (each effect's parameters after the last refit).
  {
    size_t o = 1;
    for (size_t i = 0; i < active.size(); ++i) {
      out.effects[i].params = Params(p, cur, o, active[i]);
      o += active[i]->params.size();
    }
  }
  out.final = cur.q;
  out.G_final = {"G_V", cur.v[0], cur.sigma[0]};
  out.regions_after = Locate(d, directions(p), ModelValues(p, cur.v), cur.v[0], out.map_after);

  // The fitted model as a scenario: the recording's sun vectors as its attitude set.
  out.fitted = nominal;
  out.fitted.name = nominal.name + "_fitted";
  out.fitted.sensor = p.Build(cur.v);
  out.fitted.sensor.electronics.noise = nom.electronics.noise;
  out.fitted.sensor.electronics.noise.enabled = true;
  out.fitted.sensor.electronics.noise.sigma_V =
      std::sqrt(std::max(0.0, d.sigma * d.sigma - lsb * lsb / 12));
  out.fitted.sensor.electronics.adc = nom.electronics.adc;
  out.fitted.sensor.irradiance.G_V = cur.v[0];
  if (!opt.truthless) {
    out.fitted.attitudes = AttitudeSpec{};
    out.fitted.attitudes.kind = "file";
    std::error_code ec;
    const auto abs = std::filesystem::absolute(rec.path, ec);
    out.fitted.attitudes.path = ec ? rec.path : abs.string();
  }

  // Angle accuracy: the poly algorithm calibrated on each model's noise-free signals at the
  // recording's own sun vectors, applied to the recording.
  if (opt.truthless) {
    out.accuracy.note = "no truth in truthless mode";
  } else {
    try {
      CalibrationSet rs{d.sun, d.y, rec.path};
      auto signals_of = [&](const SensorConfig& c) {
        Data noiseless = d;
        noiseless.adc = false;
        Problem pr = MakeProblem(noiseless, c, c.irradiance.G_V, {}, {}, c);
        return CalibrationSet{d.sun, ModelValues(pr, {c.irradiance.G_V}), "model"};
      };
      auto cal_for = [&](const CalibrationSet& set, const SensorConfig& c) {
        CalibrationOptions co;
        co.compensate = c.electronics.saturation.enabled;
        // Detection level as calibrate estimates it from data: the plateau less 5 sigma.
        if (co.compensate) co.saturation_level_V = c.electronics.saturation.U_sat_V - 5 * d.sigma;
        try {
          return Calibrate(set, Design::Of(c), co);
        } catch (const InputError& e) {
          if (!co.compensate) throw;
          out.accuracy.note = std::string("saturation compensation left out (") + e.what() + ")";
          co.compensate = false;
          return Calibrate(set, Design::Of(c), co);
        }
      };
      SensorConfig nb = base;
      nb.irradiance.G_V = out.G_baseline.value;
      const SensorConfig fb = p.Build(cur.v);
      const CalibrationSet nominal_set = signals_of(nb), fitted_set = signals_of(fb);
      const Calibration nominal_cal = cal_for(nominal_set, nb);
      out.accuracy.nominal_predicted = MeanAngleError_deg(nominal_cal, nominal_set);
      out.accuracy.recording_nominal = MeanAngleError_deg(nominal_cal, rs, &out.accuracy.n);
      out.accuracy.fitted_predicted = MeanAngleError_deg(nominal_cal, fitted_set);
      out.accuracy.recording_recalibrated = MeanAngleError_deg(cal_for(fitted_set, fb), rs);
      out.accuracy.computed = true;
    } catch (const InputError& e) {
      out.accuracy.note = std::string("not computed: ") + e.what();
    }
  }

  std::ostringstream v;
  if (out.effects.empty()) {
    v << "The nominal model fits the recording to the noise (chi2/dof " << Fmt(out.final.chi2_dof)
      << " with sigma " << Fmt(1e3 * d.sigma) << " mV); no candidate effect improves the BIC by "
      << "more than " << Fmt(opt.significance_bic) << ": nothing is reported.";
  } else {
    v << "The nominal model misses ";
    for (size_t i = 0; i < out.effects.size(); ++i)
      v << (i ? (i + 1 == out.effects.size() ? " and " : ", ") : "") << out.effects[i].name;
    v << ". With them the residual falls from " << Fmt(1e3 * out.baseline.rms_V) << " mV (chi2/dof "
      << Fmt(out.baseline.chi2_dof) << ") to " << Fmt(1e3 * out.final.rms_V) << " mV (chi2/dof "
      << Fmt(out.final.chi2_dof) << ").";
  }
  out.verdict = v.str();
  return out;
}

Scenario ConcealEffects(const Scenario& nominal, const std::vector<std::string>& effects) {
  Scenario t = nominal;
  t.name = nominal.name + "_concealed";
  for (const std::string& name : effects) {
    const EffectDef* e = FindEffect(name);
    if (!e) throw InputError("--effect: unknown effect '" + name + "'");
    if (InNominal(nominal.sensor, name))
      throw InputError("--effect " + name + ": already switched on in the nominal model " +
                       nominal.source + "; nothing to conceal");
    e->plant(t.sensor);
  }
  const std::string m = t.sensor.Validate();
  if (!m.empty()) throw InputError("concealed model invalid: " + m);
  return t;
}

std::vector<FittedParameter> PlantedParameters(const Scenario& truth, const std::string& effect) {
  const EffectDef* e = FindEffect(effect);
  if (!e) throw InputError("unknown effect '" + effect + "'");
  std::vector<double> v(e->params.size());
  if (!v.empty()) e->read(truth.sensor, v.data());
  std::vector<FittedParameter> out;
  for (size_t j = 0; j < v.size(); ++j) out.push_back({e->params[j].key, v[j], 0});
  if (effect == "gain_mismatch") out.push_back({"gain_D", 4 - v[0] - v[1] - v[2], 0});
  return out;
}

}  // namespace quadsun
