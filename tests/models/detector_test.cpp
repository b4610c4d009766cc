// The PSD detector family (models/detector.h) through the forward model: each type's outputs
// against its position formula, written here from the datasheets' formulas (not from the code's),
// the clipped spot, the distortion series, the validators, and the ratio formulas of processing.
#include "models/detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "models/processing/ratios.h"
#include "models/sensor_model.h"

namespace quadsun {
namespace {

SensorConfig Psd(DetectorFamily f, double L = 4.5) {
  SensorConfig c;
  c.detector.family = f;
  c.detector.psd.active_size_mm = 4.0;
  c.detector.psd.resistance_length_mm = L;
  c.optics.pinhole.diameter_mm = 0.3;
  c.optics.pinhole.height_mm = 1.5;
  c.irradiance.cosine.enabled = true;
  return c;
}

Eigen::Vector3d Sun(double ax_deg, double ay_deg) {
  const double k = std::numbers::pi / 180;
  return Eigen::Vector3d(std::tan(ax_deg * k), std::tan(ay_deg * k), 1).normalized();
}

// The spot centre the pinhole projects (models/optics.h): c = -h (sx / sz, sy / sz).
Eigen::Vector2d Centre(const SensorConfig& c, const Eigen::Vector3d& s) {
  return -c.optics.pinhole.height_mm * Eigen::Vector2d(s.x() / s.z(), s.y() / s.z());
}

TEST(Psd, DuoAndTetraLateralOutputsAreThePositionFormula) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ang(-45, 45);
  for (DetectorFamily f : {DetectorFamily::kPsdDuoLateral, DetectorFamily::kPsdTetraLateral}) {
    const SensorConfig c = Psd(f);
    ASSERT_EQ(c.Validate(), "");
    int inside = 0;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d s = Sun(ang(rng), ang(rng));
      const Eigen::Vector2d p = Centre(c, s);
      if (std::abs(p.x()) + 0.15 > 2 || std::abs(p.y()) + 0.15 > 2) continue;  // whole spot inside
      ++inside;
      const Channels U = IdealSignals(c, s);  // A, B, C, D = X1, X2, Y1, Y2
      // (I_X2 - I_X1) / (I_X1 + I_X2) = 2x / L, likewise y.
      EXPECT_NEAR((U[1] - U[0]) / (U[0] + U[1]), 2 * p.x() / 4.5, 1e-12);
      EXPECT_NEAR((U[3] - U[2]) / (U[2] + U[3]), 2 * p.y() / 4.5, 1e-12);
      // Duo-lateral: each layer collects the whole photocurrent; tetra-lateral: they share it.
      const double whole = IdealSignals(Psd(DetectorFamily::kPsdPinCushion), s)[0] +
                           IdealSignals(Psd(DetectorFamily::kPsdPinCushion), s)[1] +
                           IdealSignals(Psd(DetectorFamily::kPsdPinCushion), s)[2] +
                           IdealSignals(Psd(DetectorFamily::kPsdPinCushion), s)[3];
      const double layers = f == DetectorFamily::kPsdDuoLateral ? 1.0 : 0.5;
      EXPECT_NEAR(U[0] + U[1], layers * whole, 1e-12 * whole);
      EXPECT_NEAR(U[2] + U[3], layers * whole, 1e-12 * whole);
    }
    EXPECT_GT(inside, 200);
  }
}

TEST(Psd, PinCushionOutputsAreItsPositionFormulaAndTheQuadrantRatios) {
  const SensorConfig c = Psd(DetectorFamily::kPsdPinCushion);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ang(-50, 50);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d s = Sun(ang(rng), ang(rng));
    const Eigen::Vector2d p = Centre(c, s);
    if (std::abs(p.x()) + 0.15 > 2 || std::abs(p.y()) + 0.15 > 2) continue;
    const Channels U = IdealSignals(c, s);
    // Hamamatsu's pin-cushion formula with I1 = X1, I2 = X2, I3 = Y1, I4 = Y2 in the quadrant's
    // places: I1 = D (-x-y), I2 = B (+x+y), I3 = C (+x-y), I4 = A (-x+y):
    //   x = [(I2 + I3) - (I1 + I4)] / sum * L/2,   y = [(I2 + I4) - (I1 + I3)] / sum * L/2.
    const double I1 = U[3], I2 = U[1], I3 = U[2], I4 = U[0], sum = I1 + I2 + I3 + I4;
    EXPECT_NEAR(((I2 + I3) - (I1 + I4)) / sum * 4.5 / 2, p.x(), 1e-12 * 4.5);
    EXPECT_NEAR(((I2 + I4) - (I1 + I3)) / sum * 4.5 / 2, p.y(), 1e-12 * 4.5);
    const Ratios r = ComputeRatios(U);  // the quadrant's eq. 1-2
    EXPECT_NEAR(r.x0 * 4.5 / 2, p.x(), 1e-12 * 4.5);
    EXPECT_NEAR(r.y0 * 4.5 / 2, p.y(), 1e-12 * 4.5);
  }
}

TEST(Psd, AClippedSpotGivesTheCentroidOfItsLitPartAndLessLight) {
  const SensorConfig c = Psd(DetectorFamily::kPsdDuoLateral);
  const double h = c.optics.pinhole.height_mm, r = 0.15;
  // The spot centre 0.1 mm beyond the right edge: the lit part is a circular segment of height
  // r - 0.1 = 0.05 mm, its centroid at 2 - (distance from the chord), by the segment's formula.
  const double x_c = 2.1, t = std::atan(x_c / h) * 180 / std::numbers::pi;
  const Channels U = IdealSignals(c, Sun(-t, 0));
  const double d = x_c - 2;  // centre to chord
  const double theta = 2 * std::acos(d / r);
  const double seg_area = 0.5 * r * r * (theta - std::sin(theta));
  const double seg_cx =
      x_c - 4 * r * std::pow(std::sin(theta / 2), 3) / (3 * (theta - std::sin(theta)));
  EXPECT_NEAR((U[1] - U[0]) / (U[0] + U[1]), 2 * seg_cx / 4.5, 1e-12);
  // The light: the segment's share of the spot, times g = G / (pi r^2) cos(theta).
  const Channels centred = IdealSignals(c, Eigen::Vector3d::UnitZ());
  const double full = centred[0] + centred[1];
  const double cos_t = Sun(-t, 0).z();
  EXPECT_NEAR((U[0] + U[1]) / full, seg_area / (std::numbers::pi * r * r) * cos_t, 1e-12);
}

TEST(Psd, DistortionIsTheFourFoldSeries) {
  SensorConfig c = Psd(DetectorFamily::kPsdDuoLateral);
  c.detector.psd.distortion_a = 0.05;
  c.detector.psd.distortion_b = -0.02;
  const Eigen::Vector3d s = Sun(-30, 20);
  const Eigen::Vector2d p = Centre(c, s);
  const std::complex<double> z(2 * p.x() / 4.5, 2 * p.y() / 4.5);
  const std::complex<double> F = z + 0.05 * std::pow(std::conj(z), 3) - 0.02 * std::pow(z, 5);
  const Channels U = IdealSignals(c, s);
  EXPECT_NEAR((U[1] - U[0]) / (U[0] + U[1]), F.real(), 1e-12);
  EXPECT_NEAR((U[3] - U[2]) / (U[2] + U[3]), F.imag(), 1e-12);
}

TEST(Psd, LateralRatiosAreTheirFormula) {
  const Ratios r = ComputeRatios({0.2, 0.6, 0.3, 0.5}, RatioFormula::kLateral);
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.x0, 0.4 / 0.8);
  EXPECT_DOUBLE_EQ(r.y0, 0.2 / 0.8);
}

TEST(Psd, ValidatorsNameTheBrokenConstraint) {
  SensorConfig c = Psd(DetectorFamily::kPsdPinCushion, 0.9);
  EXPECT_EQ(c.Validate().rfind("sensor.psd.resistance_length_mm must be within 0.25-4 x "
                               "sensor.psd.active_size_mm",
                               0),
            0u)
      << c.Validate();
  c = Psd(DetectorFamily::kPsdPinCushion);
  c.detector.psd.active_size_mm = -1;
  EXPECT_EQ(c.Validate().rfind("sensor.psd.active_size_mm must be in (0, 100]", 0), 0u);
  c = Psd(DetectorFamily::kPsdPinCushion);
  c.optics.mask_thickness.enabled = true;
  c.optics.mask_thickness.thickness_mm = 0.1;
  EXPECT_EQ(c.Validate().rfind("sensor.detector = \"psd_pincushion\" needs a round pinhole", 0), 0u)
      << c.Validate();
}

TEST(Psd, SimulateManyEqualsSimulateOnAPsd) {
  SensorConfig c = Psd(DetectorFamily::kPsdPinCushion);
  c.electronics.noise.enabled = true;
  std::vector<Eigen::Vector3d> sun;
  for (int i = 0; i < 100; ++i) sun.push_back(Sun(-60 + 1.2 * i, 40 - 0.9 * i));
  std::vector<Sample> many(sun.size());
  SimulateMany(c, sun.data(), sun.size(), 7, 0, many.data());
  for (size_t k = 0; k < sun.size(); ++k) {
    const Sample one = Simulate(c, sun[k], 7, k);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(one.volts[i], many[k].volts[i]) << k;
    // Noise-free, the block path equals IdealSignals.
    const Channels U = IdealSignals(c, sun[k]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(U[i], many[k].ideal_V[i]) << k;
  }
}

}  // namespace
}  // namespace quadsun
