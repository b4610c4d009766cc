#include "models/sensor_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"

namespace quadsun {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

SensorConfig Ideal() {
  SensorConfig c;
  c.irradiance.cosine.enabled = false;
  return c;
}

TEST(SensorModel, AllEffectsOffIsThePapersIdealModel) {
  const SensorConfig c = Ideal();
  const Eigen::Vector3d s = Eigen::Vector3d(0.03, -0.05, 1).normalized();
  const Sample smp = Simulate(c, s, 1, 0);
  const double h = c.optics.pinhole.height_mm;
  const SpotPieces p = DiscPieces(-h * s.x() / s.z(), -h * s.y() / s.z(), 0.5, c.layout);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(smp.volts[i], c.irradiance.G_V * p.Element(i) / DiscArea(0.5), 1e-15);
  EXPECT_EQ(smp.status, kStatusOk);
  EXPECT_EQ(smp.lit_elements, 4);
}

TEST(SensorModel, CosineFactorAndSunDistance) {
  SensorConfig c;
  c.irradiance.sun_distance_au = 0.983;
  const double th = 17.4 * kDeg;
  // Spot fully on element B (centre near (0.7, 0.7) mm): sun towards -x,-y.
  const Eigen::Vector3d s(-std::sin(th) / std::sqrt(2.0), -std::sin(th) / std::sqrt(2.0),
                          std::cos(th));
  const Sample smp = Simulate(c, s, 1, 0);
  EXPECT_NEAR(smp.volts[1], 2.0 * std::cos(th) / (0.983 * 0.983), 1e-14);
}

TEST(SensorModel, DerivedGFromSolarConstant) {
  IrradianceParams p;
  p.derive_G = true;
  const double A = std::numbers::pi * 0.25;  // mm^2
  EXPECT_NEAR(p.EffectiveG_V(A), 1361 * A * 1e-6 * 0.5 * 1e4, 1e-12);
}

TEST(SensorModel, StrayLightIsCommonPedestal) {
  SensorConfig c = Ideal();
  SensorConfig d = c;
  d.irradiance.stray_light = {true, 0.03};
  const Eigen::Vector3d s = Eigen::Vector3d(0.01, 0.02, 1).normalized();
  const Sample a = Simulate(c, s, 1, 0), b = Simulate(d, s, 1, 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(b.volts[i] - a.volts[i], 0.03, 1e-15);
}

TEST(SensorModel, StrayLightFollowsItsOrbitLaw) {
  SensorConfig c = Ideal();
  SensorConfig d = c;
  d.irradiance.stray_light.enabled = true;
  d.irradiance.stray_light.pedestal_V = 0.02;
  d.irradiance.stray_light.period_s = 6000;
  d.irradiance.stray_light.cos_V = {0.01, 0.0};
  d.irradiance.stray_light.sin_V = {0.0, -0.004};
  const Eigen::Vector3d s = Eigen::Vector3d(0.01, 0.02, 1).normalized();
  for (double t : {0.0, 1000.0, 4321.0}) {
    const Conditions at{t, 25};
    const Sample a = Simulate(c, s, 1, 0, at), b = Simulate(d, s, 1, 0, at);
    const double w = 2 * std::numbers::pi * t / 6000;
    const double p = 0.02 + 0.01 * std::cos(w) - 0.004 * std::sin(2 * w);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(b.volts[i] - a.volts[i], p, 1e-15) << t;
  }
}

TEST(SensorModel, AngularResponseScalesEveryChannelOnBothPaths) {
  SensorConfig c = Ideal(), d = Ideal();
  d.irradiance.angular_response.enabled = true;
  d.irradiance.angular_response.coefficients = {0.5, -0.3, 0.0, 2.0};  // c10, c01, c20, c11
  for (bool disc : {false, true}) {  // the batch kernel and the per-point path
    c.optics.solar_disc.enabled = d.optics.solar_disc.enabled = disc;
    const Eigen::Vector3d s = Eigen::Vector3d(0.04, -0.03, 1).normalized();
    const double u = s.x() / s.z(), w = s.y() / s.z();
    const double T = 1 + 0.5 * u - 0.3 * w + 2.0 * u * w;
    const Sample a = Simulate(c, s, 1, 0), b = Simulate(d, s, 1, 0);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(b.volts[i], T * a.volts[i], 1e-15) << disc;
    const Channels n = NoiselessSignals(d, s);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(n[i], b.volts[i], 1e-15);
  }
}

// The batch used by the truthless direction solves: each direction as NoiselessSignals gives it
// (the vectorised kernel's ~1e-15 relative agreement), whatever the batch size, under per-sample
// conditions and scales, for a plain disc and for a shape the batch kernel does not serve.
TEST(SensorModel, NoiselessSignalsManyEqualsOneByOne) {
  for (bool lens : {false, true}) {
    SensorConfig c;
    c.optics.mask_thickness = {lens, 0.08};
    c.electronics.dark_temperature = {true, {0.01, 0.0, 0.02, 0.0}, 25, 8};
    c.irradiance.stray_light.enabled = true;
    c.irradiance.stray_light.cos_V = {0.01};
    std::vector<Eigen::Vector3d> sun;
    std::vector<double> scale;
    std::vector<Conditions> at;
    for (int k = 0; k < 70; ++k) {
      sun.push_back(Eigen::Vector3d(0.002 * k - 0.07, 0.05 - 0.0013 * k, 1).normalized());
      scale.push_back(0.9 + 0.003 * k);
      at.push_back({10.0 * k, 10.0 + 0.4 * k});
    }
    std::vector<Channels> many(sun.size());
    NoiselessSignalsMany(c, sun.data(), scale.data(), at.data(), sun.size(), many.data());
    for (size_t k = 0; k < sun.size(); ++k) {
      const Channels one = NoiselessSignals(c, sun[k], scale[k], at[k]);
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(many[k][i], one[i], 1e-14) << k << " " << lens;
    }
    Channels last;  // alone, the last direction gives the same as in the batch
    NoiselessSignalsMany(c, &sun.back(), &scale.back(), &at.back(), 1, &last);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(last[i], many.back()[i]);
  }
}

TEST(SensorModel, StatusFlags) {
  const SensorConfig c;
  EXPECT_EQ(Simulate(c, Eigen::Vector3d(0, 0, -1), 1, 0).status, kStatusInvalidSun);
  EXPECT_EQ(Simulate(c, Eigen::Vector3d(0, 0, 2), 1, 0).status, kStatusInvalidSun);
  const Eigen::Vector3d far = Eigen::Vector3d(std::tan(40 * kDeg), 0, 1).normalized();
  EXPECT_TRUE(Simulate(c, far, 1, 0).status & kStatusSpotOff);
  const Eigen::Vector3d one =
      Eigen::Vector3d(std::tan(10 * kDeg), std::tan(10 * kDeg), 1).normalized();
  const Sample s1 = Simulate(c, one, 1, 0);
  EXPECT_EQ(s1.lit_elements, 1);
  EXPECT_TRUE(s1.status & kStatusCoarse);
  SensorConfig sat;
  sat.electronics.saturation = {true, 1.0, 0.1};
  EXPECT_TRUE(Simulate(sat, one, 1, 0).status & kStatusSaturated);
}

// A spot wholly in the upper half (centre y >= r + g/2 + 0.01 mm: A and B only, C and D exactly
// 0 in exact arithmetic) lights at most two elements, wherever it falls along x: the closed form's
// rounding residue on C and D (~1e-16 of the spot, the default grid had 216 such points of 6561)
// is not counted as lit, nor flags the point as in the fine mode.
TEST(SensorModel, LitIgnoresTheRoundingResidueOnElementsTheSpotMisses) {
  const SensorConfig c;
  const double h = c.optics.pinhole.height_mm, r = 0.5 * c.optics.pinhole.diameter_mm;
  const double y = r + 0.5 * c.layout.gap_mm + 0.01;
  int residues = 0;
  for (int j = 0; j <= 2000; ++j) {
    const double x = -0.6 + 1.2 * j / 2000;
    const Sample smp = Simulate(c, Eigen::Vector3d(-x / h, -y / h, 1).normalized(), 1, j);
    ASSERT_LE(smp.lit_elements, 2) << "x " << x;
    EXPECT_TRUE(smp.status & kStatusCoarse) << "x " << x;
    residues += smp.pieces.Element(2) > 0 || smp.pieces.Element(3) > 0;
  }
  RecordProperty("residues", residues);  // how many an "area > 0" rule would have counted
}

// The truthless diagnosis fits with NoiselessSignals: it must be the chain simulate runs (bit for bit
// on the per-point path, here the solar disc; to the kernels' agreement beside the vectorised round
// pinhole), saturation and crosstalk included; and the scale multiplies the ideal signals before
// the electronics.
TEST(SensorModel, NoiselessSignalsAreSimulateWithoutNoiseAndAdc) {
  for (bool disc : {false, true}) {
    SensorConfig c = Ideal();
    c.optics.solar_disc.enabled = disc;
    c.electronics.gain_mismatch = {true, {1.05, 0.97, 1.0, 1.02}};
    c.electronics.dark_offset = {true, {0.01, 0.0, 0.02, 0.005}};
    c.irradiance.stray_light = {true, 0.03};
    c.electronics.saturation = {true, 1.2, 0.1};
    for (int k = 0; k < 50; ++k) {
      const double ax = -0.1 + 0.004 * k, ay = 0.05 - 0.003 * k;
      const Eigen::Vector3d s = Eigen::Vector3d(ax, ay, 1).normalized();
      const Sample ref = Simulate(c, s, 7, k);
      const Channels v = NoiselessSignals(c, s);
      for (int i = 0; i < 4; ++i) {
        if (disc)  // the per-point path Simulate takes too: the same arithmetic
          EXPECT_EQ(v[i], ref.volts[i]) << "k " << k;
        else  // the vectorised area kernel beside the scalar closed form
          EXPECT_NEAR(v[i], ref.volts[i], 1e-14) << "k " << k;
      }
      // Scale 0.5: the ideal signals halved, then the same electronics.
      SensorConfig half = c;
      half.irradiance.G_V *= 0.5;
      const Channels h = NoiselessSignals(c, s, 0.5), hr = Simulate(half, s, 7, k).volts;
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(h[i], hr[i], 1e-15) << "disc " << disc;
    }
  }
}

TEST(SensorConfigValidate, ChecksEveryStage) {
  SensorConfig c;
  c.layout.gap_mm = -0.1;
  EXPECT_NE(c.Validate().find("sensor.gap_mm"), std::string::npos);
  c = SensorConfig{};
  c.irradiance.G_V = 0;
  EXPECT_NE(c.Validate().find("irradiance.G_V"), std::string::npos);
  EXPECT_EQ(SensorConfig{}.Validate(), "");
}

}  // namespace
}  // namespace quadsun
