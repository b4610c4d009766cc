// Signatures (sim/diagnosis/signature/signature.h) on recordings whose cause is outside the library, made by
// generators written here (not by the forward model's switches): each must come back with its
// variable, channels and form, remove most of the held-out excess, and leave the noise; noise
// alone must give none.
#include "sim/diagnosis/signature/signature.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <random>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/signature/resolve.h"
#include "sim/pipeline/sweep.h"
#include "tests/sim/diagnosis/concealed.h"
#include "tests/sim/diagnosis/noiseless.h"

namespace quadsun::diagnosis {
namespace {

constexpr double kSigma = 0.002;

// A 60 x 60 raster over +-5 deg, one sample a second, the detector's temperature swinging
// 20 +- 10 deg C over 3000 s; the model HORYU-IV's noise-free signals; the recording the model
// changed by `cause` (y from m, the sample's tan, t, T), plus white noise.
using Cause = std::function<Channels(const Channels& m, size_t k, const Eigen::Vector2d& tan,
                                     double t, double T)>;
SignatureData Make(const Cause& cause, unsigned seed = 1) {
  const SensorConfig c = testing_diagnosis::NoiselessBase(2.0);
  SignatureData d;
  d.sigma = kSigma;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i) {
      const size_t k = d.y.size();
      const double ax = (-5 + 10.0 * i / 59) * M_PI / 180, ay = (-5 + 10.0 * j / 59) * M_PI / 180;
      const Eigen::Vector2d tan(std::tan(ax), std::tan(ay));
      const double t = double(k), T = 20 + 10 * std::sin(2 * M_PI * t / 3000);
      const Channels m = NoiselessSignals(c, Eigen::Vector3d(tan[0], tan[1], 1).normalized());
      Channels y = cause(m, k, tan, t, T);
      for (double& v : y) v += noise(rng);
      d.y.push_back(y);
      d.model.push_back(m);
      d.tan.push_back(tan);
      d.t.push_back(t);
      d.T.push_back(T);
      for (int q = 0; q < 4; ++q) d.use.push_back(1);
    }
  return d;
}

// chi^2 per entry of what is left after the signatures.
double LeftChi2(const SignatureData& d, const std::vector<Signature>& sigs) {
  std::vector<Channels> r(d.y.size());
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i) r[k][i] = d.y[k][i] - d.model[k][i];
  for (const Signature& s : sigs) {
    const std::vector<Channels> v = SignatureValues(s, d);
    for (size_t k = 0; k < r.size(); ++k)
      for (int i = 0; i < 4; ++i) r[k][i] -= v[k][i];
  }
  double ss = 0;
  for (const Channels& c : r)
    for (double v : c) ss += v * v;
  return ss / (kSigma * kSigma) / (4.0 * r.size());
}

void ExpectFound(const std::vector<Signature>& sigs, SignatureVariable v,
                 const std::vector<int>& channels, const SignatureData& d) {
  ASSERT_FALSE(sigs.empty());
  const Signature& s = sigs[0];
  EXPECT_EQ(s.variable, v) << s.text;
  EXPECT_EQ(s.channels, channels) << s.text;
  EXPECT_GT(s.held_out_removed, 0.8) << s.text;
  EXPECT_LT(s.chi2_dof_held_out_after, s.chi2_dof_held_out_before) << s.text;
  EXPECT_LT(LeftChi2(d, sigs), 1.1) << s.text;
  // Its size is of what it models: not above the residual on its channels (a common gain that
  // every channel's function could take part of would leave the split, and the size, arbitrary).
  double ss = 0, n = 0;
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i : s.channels) ss += std::pow(d.y[k][i] - d.model[k][i], 2), ++n;
  EXPECT_LE(s.size_V, 1.05 * std::sqrt(ss / n)) << s.text;
  // Each channel its own function: no common gain (any channel's function could take it). A
  // common additive function anchors one (its value is the same on every channel at a sample, the
  // light is not): fitted, and near 0 on these recordings, whose G is right.
  if (s.channels.size() > 1 && !s.common) {
    EXPECT_EQ(s.scale, 0.0) << s.text;
  }
  if (s.common) {
    EXPECT_LT(std::abs(s.scale), 1e-3) << s.text;
  }
  std::printf("%s\n", s.text.c_str());
}

TEST(Signature, NoiseAloneGivesNone) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const SignatureData d =
        Make([](const Channels& m, size_t, auto&, double, double) { return m; }, seed);
    const std::vector<Signature> s = FindSignatures(d);
    EXPECT_TRUE(s.empty()) << s.front().text;
  }
}

// A channel that no longer follows the light: C reads 0.9 V whatever it receives.
TEST(Signature, DeadChannelIsItsOwnLevel) {
  const SignatureData d = Make([](Channels m, size_t, auto&, double, double) {
    m[2] = 0.9;
    return m;
  });
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kLevel, {2}, d);
  EXPECT_NE(s[0].text.find("does not follow the light"), std::string::npos) << s[0].text;
}

// A glint: extra light on every channel from one direction.
TEST(Signature, GlintIsAFunctionOfTheDirection) {
  const SignatureData d = Make([](Channels m, size_t, const Eigen::Vector2d& tan, double, double) {
    const double du = tan[0] - 0.03, dv = tan[1] + 0.02;
    for (double& v : m) v += 0.02 * std::exp(-(du * du + dv * dv) / (2 * 0.02 * 0.02));
    return m;
  });
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kDirection, {0, 1, 2, 3}, d);
  EXPECT_EQ(s[0].form, SignatureForm::kAdditive);
}

// A gain that drifts with time, the same on every channel.
TEST(Signature, GainDriftIsMultiplicativeInTime) {
  const SignatureData d = Make([](Channels m, size_t, auto&, double t, double) {
    for (double& v : m) v *= 1 + 0.03 * std::sin(2 * M_PI * t / 2000);
    return m;
  });
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kTime, {0, 1, 2, 3}, d);
  EXPECT_EQ(s[0].form, SignatureForm::kMultiplicative);
  EXPECT_TRUE(s[0].common);
}

// Electrical crosstalk of B into C, whatever the level (the library's needs saturation).
TEST(Signature, LinearCrosstalkIsAnotherChannelsSignal) {
  const SignatureData d = Make([](Channels m, size_t, auto&, double, double) {
    m[2] += 0.08 * m[1];
    return m;
  });
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kOtherChannel, {2}, d);
  EXPECT_EQ(s[0].source, 1);
}

// Offsets that grow with the square of the temperature, each channel its own.
TEST(Signature, QuadraticThermalOffsetsAreAFunctionOfTemperature) {
  const SignatureData d = Make([](Channels m, size_t, auto&, double, double T) {
    for (int i = 0; i < 4; ++i) m[i] += 1e-4 * (i + 1) * (T - 20) * (T - 20);
    return m;
  });
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kTemperature, {0, 1, 2, 3}, d);
  EXPECT_FALSE(s[0].common);
}

// Truthless: the same raster (over +-4 deg, where three or four elements are lit) recorded without
// its sun vectors: the fit's data (sim/diagnosis/fit/problem.h) of the recording, its directions
// solved under the nominal model by the fit's own solver from the ratios' start, and the
// signatures' data there. The fault pulls every direction, and what is left of a one-channel fault
// reads on all four channels.
struct Truthless {
  Data d;                              // the fit's data (truthless)
  SignatureData s;                     // the signatures' data at the nominal's directions
  std::vector<Channels> fault;         // the cause's change of the true signals
  std::vector<Eigen::Vector2d> truth;  // tan alpha of the true directions
};

Truthless MakeTruthless(const Cause& cause, unsigned seed) {
  Truthless r;
  Data& d = r.d;
  d.truthless = true;
  d.sigma = kSigma;
  d.threads = 2;
  const SensorConfig nominal = testing_diagnosis::NoiselessBase(2.0);
  d.tan_bound = FineFieldTan(nominal);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i) {
      const size_t k = d.y.size();
      const double ax = (-4 + 8.0 * i / 59) * M_PI / 180, ay = (-4 + 8.0 * j / 59) * M_PI / 180;
      const Eigen::Vector2d truth(std::tan(ax), std::tan(ay));
      const double t = double(k), T = 20 + 10 * std::sin(2 * M_PI * t / 3000);
      const Channels m =
          NoiselessSignals(nominal, Eigen::Vector3d(truth[0], truth[1], 1).normalized());
      Channels y = cause(m, k, truth, t, T);
      Channels f;
      for (int q = 0; q < 4; ++q) f[q] = y[q] - m[q];
      r.fault.push_back(f);
      for (double& v : y) v += noise(rng);
      for (int q = 0; q < 4; ++q) d.use.push_back(y[q] > 0.05 * 2.0 ? 1 : 0), d.M += d.use.back();
      d.y.push_back(y);
      d.t.push_back(t);
      Conditions c;
      c.t_s = t, c.T_C = T;
      d.at.push_back(c);
      r.truth.push_back(truth);
    }
  Nuisance start(d.y.size());
  for (size_t k = 0; k < d.y.size(); ++k) start[k] = StartDirection(d.y[k], nominal);
  const Nuisance q = SolveNuisance(d, nominal, start);
  SignatureData& s = r.s;
  s.y = d.y, s.use = d.use, s.t = d.t, s.sigma = d.sigma, s.threads = d.threads;
  for (const Conditions& c : d.at) s.T.push_back(c.T_C);
  s.dof = double(d.M) - 2.0 * d.y.size();
  s.model = ExpectedValuesAt(d, nominal, q);
  for (const Eigen::Vector3d& x : q) s.tan.push_back({x[0], x[1]});
  s.direction_jacobian = DirectionJacobians(d, nominal, q);
  return r;
}

// The test's own solver of every sample's direction under `with` (Levenberg-Marquardt on its used
// entries within the field, from the truth), for an independent check: the chi^2 of `with` there.
double SolveUnder(const SensorConfig& with, const Truthless& r) {
  const Data& d = r.d;
  const double bound = d.tan_bound;
  double chi2 = 0;
  for (size_t k = 0; k < d.y.size(); ++k) {
    auto cost = [&](const Eigen::Vector2d& x, Eigen::Vector4d& e) {
      const Channels mx =
          NoiselessSignals(with, Eigen::Vector3d(x[0], x[1], 1).normalized(), 1, d.at[k]);
      for (int a = 0; a < 4; ++a) e[a] = d.use[4 * k + a] ? d.y[k][a] - mx[a] : 0.0;
      return e.squaredNorm();
    };
    Eigen::Vector2d q = r.truth[k];
    Eigen::Vector4d e;
    double c = cost(q, e), lambda = 1e-3;
    for (int it = 0; it < 100 && lambda < 1e12; ++it) {
      constexpr double h = 1e-7;
      Eigen::Matrix<double, 4, 2> E;
      for (int a = 0; a < 2; ++a) {
        Eigen::Vector2d qa = q;
        qa[a] += h;
        Eigen::Vector4d ea;
        cost(qa, ea);
        E.col(a) = (e - ea) / h;
      }
      Eigen::Matrix2d H = E.transpose() * E;
      H.diagonal() *= 1 + lambda;
      H.diagonal().array() += 1e-12;
      const Eigen::Vector2d qn =
          (q + H.ldlt().solve(E.transpose() * e)).cwiseMax(-bound).cwiseMin(bound);
      Eigen::Vector4d en;
      const double cn = cost(qn, en);
      if (cn < c) {
        const bool done = (qn - q).norm() < 1e-13 || c - cn < 1e-14 * c;
        q = qn, e = en, c = cn, lambda *= 0.1;
        if (done) break;
      } else {
        lambda *= 10;
      }
    }
    chi2 += c / (kSigma * kSigma);
  }
  return chi2;
}

// The search with the directions re-solved (the diagnosis' Resolve, MakeResolve).
std::vector<Signature> FindResolved(const Truthless& r, SignatureData* found_on = nullptr) {
  SignatureData at;
  std::vector<Signature> s =
      FindSignatures(r.s, MakeResolve(r.d, testing_diagnosis::NoiselessBase(2.0), r.s), at);
  if (found_on) *found_on = std::move(at);
  return s;
}

// chi^2 per degree of freedom of what the signatures leave, the directions solved with them in the
// model by the test's own solver.
double JointChi2Dof(const Truthless& r, const std::vector<Signature>& sigs) {
  SensorConfig with = testing_diagnosis::NoiselessBase(2.0);
  with.electronics.empirical = EmpiricalEffect(sigs);
  return SolveUnder(with, r) / r.s.dof;
}

// A one-channel fault without attitude must be named on its channel, with its variable, the size
// of the fault itself (not of what the directions leave of it), and leave the noise.
void ExpectOnItsChannel(const Cause& cause, SignatureVariable v, int channel) {
  const Truthless r = MakeTruthless(cause, 1);
  const std::vector<Signature> s = FindResolved(r);
  ASSERT_FALSE(s.empty());
  std::printf("truthless: %s (held out %.3g -> %.3g)\n", s[0].text.c_str(),
              s[0].chi2_dof_held_out_before, s[0].chi2_dof_held_out_after);
  EXPECT_EQ(s[0].variable, v) << s[0].text;
  EXPECT_EQ(s[0].channels, std::vector<int>{channel}) << s[0].text;
  EXPECT_GT(s[0].held_out_removed, 0.8) << s[0].text;
  EXPECT_LT(JointChi2Dof(r, s), 1.1) << s[0].text;
  double ss = 0, n = 0;
  for (size_t k = 0; k < r.fault.size(); ++k)
    if (r.d.use[4 * k + channel]) ss += std::pow(r.fault[k][channel], 2), ++n;
  const double size = std::sqrt(ss / n);
  EXPECT_NEAR(s[0].channel_size_V[channel], size, 0.2 * size) << s[0].text;
  // The directions held where the nominal put them (no projection, no re-solve): what the
  // projection and the re-solve are for.
  SignatureData fixed = r.s;
  fixed.direction_jacobian.clear();
  const std::vector<Signature> held = FindSignatures(fixed);
  ASSERT_FALSE(held.empty());
  std::printf("directions held: %s\n", held[0].text.c_str());
  EXPECT_NE(held[0].channels, std::vector<int>{channel})
      << "the fault is not one the directions spread: " << held[0].text;
}

TEST(Signature, TruthlessNoiseAloneGivesNone) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Truthless r =
        MakeTruthless([](const Channels& m, size_t, auto&, double, double) { return m; }, seed);
    const std::vector<Signature> s = FindResolved(r);
    EXPECT_TRUE(s.empty()) << s.front().text;
  }
}

// A speck on element B: up to a quarter of its light lost where the spot covers it, around one
// direction (the spot's place on the element is the direction's image).
TEST(Signature, TruthlessObscurationOnOneElementIsOnItsChannel) {
  ExpectOnItsChannel(
      [](Channels m, size_t, const Eigen::Vector2d& tan, double, double) {
        const double du = tan[0] + 0.03, dv = tan[1] + 0.03;
        m[1] *= 1 - 0.25 * std::exp(-(du * du + dv * dv) / (2 * 0.015 * 0.015));
        return m;
      },
      SignatureVariable::kDirection, 1);
}

// Channel A's amplifier compresses: 1.2 tanh(V / 1.2 V).
TEST(Signature, TruthlessCompressedChannelIsItsOwnLevel) {
  ExpectOnItsChannel(
      [](Channels m, size_t, auto&, double, double) {
        m[0] = 1.2 * std::tanh(m[0] / 1.2);
        return m;
      },
      SignatureVariable::kLevel, 0);
}

// The truthless search (its direction solves and refinement included) does not depend on the
// thread count: one thread and two give the same signatures, coefficient for coefficient.
TEST(Signature, TruthlessSearchIsIdenticalForOneAndTwoThreads) {
  Truthless r = MakeTruthless(
      [](Channels m, size_t, auto&, double, double) {
        m[0] = 1.2 * std::tanh(m[0] / 1.2);
        return m;
      },
      2);
  const std::vector<Signature> two = FindResolved(r);
  r.d.threads = r.s.threads = 1;
  const std::vector<Signature> one = FindResolved(r);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_FALSE(one.empty());
  for (size_t n = 0; n < one.size(); ++n) {
    EXPECT_EQ(one[n].text, two[n].text);
    ASSERT_EQ(one[n].coef.size(), two[n].coef.size());
    for (size_t f = 0; f < one[n].coef.size(); ++f) EXPECT_EQ(one[n].coef[f], two[n].coef[f]);
    EXPECT_EQ(one[n].scale, two[n].scale);
  }
}

// Channel C dead at 0.9 V.
TEST(Signature, TruthlessDeadChannelIsItsOwnLevel) {
  ExpectOnItsChannel(
      [](Channels m, size_t, auto&, double, double) {
        m[2] = 0.9;
        return m;
      },
      SignatureVariable::kLevel, 2);
}

// The signatures as the forward model's empirical effect (models/empirical.h, what diagnose writes
// into fitted.toml) reproduce the diagnosis' own model plus signature values, sample by sample,
// for every variable: the sweep over the same sun vectors, times and temperatures (its rates from
// the same central differences), the base model's noise-free signals being the data's model.
void ExpectTheForwardModelReproduces(const SignatureData& d, const std::vector<Signature>& sigs) {
  ASSERT_FALSE(sigs.empty());
  SensorConfig c = testing_diagnosis::NoiselessBase(2.0);
  c.electronics.empirical = EmpiricalEffect(sigs);
  ASSERT_EQ(c.Validate(), "");
  AttitudeSet set;
  for (size_t k = 0; k < d.y.size(); ++k) {
    set.sun.push_back(Eigen::Vector3d(d.tan[k][0], d.tan[k][1], 1).normalized());
    set.t_s.push_back(d.t[k]);
    if (!d.T.empty()) set.temp_C.push_back(d.T[k]);
  }
  const SweepResults r = RunSweep(c, set, 1, 2, false);
  std::vector<Channels> want = d.model;
  for (const Signature& g : sigs) {
    const std::vector<Channels> v = SignatureValues(g, d);
    for (size_t k = 0; k < want.size(); ++k)
      for (int i = 0; i < 4; ++i) want[k][i] += v[k][i];
  }
  double worst = 0, size = 0;
  for (size_t k = 0; k < want.size(); ++k)
    for (int i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(r.signals_V[4 * k + i] - want[k][i]));
      size = std::max(size, std::abs(want[k][i] - d.model[k][i]));
    }
  EXPECT_LT(worst, 1e-12) << sigs[0].text;
  EXPECT_GT(size, kSigma)
      << "the signature must exceed the noise for the comparison to mean anything";
}

TEST(Signature, EmpiricalEffectReproducesEveryVariableInTheForwardModel) {
  const std::vector<Cause> causes = {
      [](Channels m, size_t, auto&, double, double) {  // level
        m[2] = 0.9;
        return m;
      },
      [](Channels m, size_t, const Eigen::Vector2d& tan, double, double) {  // direction
        const double du = tan[0] - 0.03, dv = tan[1] + 0.02;
        for (double& v : m) v += 0.02 * std::exp(-(du * du + dv * dv) / (2 * 0.02 * 0.02));
        return m;
      },
      [](Channels m, size_t, auto&, double t, double) {  // time, multiplicative
        for (double& v : m) v *= 1 + 0.03 * std::sin(2 * M_PI * t / 2000);
        return m;
      },
      [](Channels m, size_t, auto&, double, double) {  // other channel
        m[2] += 0.08 * m[1];
        return m;
      },
      [](Channels m, size_t, auto&, double, double T) {  // temperature, each channel
        for (int i = 0; i < 4; ++i) m[i] += 1e-4 * (i + 1) * (T - 20) * (T - 20);
        return m;
      },
      [](Channels m, size_t, auto&, double t, double) {  // two: a drift and a dead channel
        for (double& v : m) v *= 1 + 0.03 * std::sin(2 * M_PI * t / 2000);
        m[0] = 0.6;
        return m;
      }};
  for (size_t n = 0; n < causes.size(); ++n) {
    SCOPED_TRACE(n);
    const SignatureData d = Make(causes[n]);
    ExpectTheForwardModelReproduces(d, FindSignatures(d));
  }
}

// A front end that lags: each channel records the light of 0.4 s before, y(t) = m(t - tau), on a
// spinning sensor (the sun sweeping across the field at 1.2 deg/s, sampled at 5 Hz) -- to first
// order m - tau dm/dt, a function of the signal's rate of change.
TEST(Signature, LaggingFrontEndIsAFunctionOfTheRate) {
  const SensorConfig c = testing_diagnosis::NoiselessBase(2.0);
  auto sun_at = [](double t) {
    const double w = 1.2 * M_PI / 180, a = 4.5 * M_PI / 180;
    return Eigen::Vector3d(std::tan(a * std::sin(w * t)), std::tan(0.6 * a * std::cos(0.7 * w * t)),
                           1)
        .normalized();
  };
  SignatureData d;
  d.sigma = kSigma;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, kSigma);
  for (int k = 0; k < 4000; ++k) {
    const double t = 0.2 * k;
    const Eigen::Vector3d s = sun_at(t);
    const Channels m = NoiselessSignals(c, s);
    Channels y = NoiselessSignals(c, sun_at(t - 0.4));
    for (double& v : y) v += noise(rng);
    d.y.push_back(y);
    d.model.push_back(m);
    d.tan.push_back({s.x() / s.z(), s.y() / s.z()});
    d.t.push_back(t);
    for (int q = 0; q < 4; ++q) d.use.push_back(1);
  }
  const std::vector<Signature> s = FindSignatures(d);
  ExpectFound(s, SignatureVariable::kRate, {0, 1, 2, 3}, d);
  EXPECT_EQ(s[0].form, SignatureForm::kAdditive);
  ExpectTheForwardModelReproduces(d, s);
}

// No false signatures: where the library explains a recording, what its fitted model leaves holds
// none either -- the cross-validation decides, not only the verdict (which seeks signatures only
// when a recording is not explained). The fitted model's expected recorded values as the
// diagnosis computes them (the ADC's clip expectation on the noise-free chain).
TEST(Signature, NoneWhereTheLibraryExplainsTheRecording) {
  const Scenario nominal =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/diagnosis/grid.toml",
                   {"attitudes.alpha_x_deg.n=41", "attitudes.alpha_y_deg.n=41"});
  for (const char* effect : {"detector_offset", "gain_mismatch", "dark_offset", "saturation"}) {
    const Recording rec = testing_diagnosis::Record(ConcealEffects(nominal, {effect}));
    const Diagnosis diag = Diagnose(nominal, rec, {});
    ASSERT_TRUE(diag.explained) << effect << ": " << diag.verdict;
    SensorConfig fitted = diag.fitted.sensor;
    fitted.electronics.noise.enabled = false;
    fitted.electronics.adc.enabled = false;
    const double fs = nominal.sensor.electronics.adc.full_scale_V;
    SignatureData d;
    d.sigma = diag.noise_sigma_V;
    for (size_t k = 0; k < rec.sun.size(); ++k) {
      Channels m = NoiselessSignals(fitted, rec.sun[k]);
      for (double& v : m) v = ClipMean(v, d.sigma, fs);
      d.model.push_back(m);
      d.y.push_back(rec.signals[k]);
      const Eigen::Vector3d& s = rec.sun[k];
      d.tan.push_back({s.x() / s.z(), s.y() / s.z()});
      for (int q = 0; q < 4; ++q) d.use.push_back(1);
    }
    const std::vector<Signature> s = FindSignatures(d);
    EXPECT_TRUE(s.empty()) << effect << ": " << s.front().text;
  }
}

}  // namespace
}  // namespace quadsun::diagnosis
