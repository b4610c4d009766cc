// The structure-of-arrays block kernels (geometry/simd.h) against the scalar stages they replace,
// bit for bit, on every SIMD width the machine offers: RunElectronicsBlock against RunElectronics
// and SimulateBlock against the scalar composition of its stages (the batch areas, the ideal
// signals, CounterNormals, RunElectronics, the status rules). Configurations and inputs are
// generated from seeds: every electronics switch on or off at random with random parameters,
// signals across the saturation level and the ADC's range, NaN, -0 and invalid directions.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "geometry/disc_area_batch.h"
#include "models/random.h"
#include "models/sensor_model.h"
#include "tests/test_utils/tolerances.h"

namespace quadsun {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::vector<SimdLevel> Levels() {
  std::vector<SimdLevel> l;
  for (SimdLevel s : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (s <= SupportedSimd()) l.push_back(s);
  return l;
}

// Restores the machine's level after a test that forces one.
struct SimdGuard {
  ~SimdGuard() { SetSimd(SupportedSimd()); }
};

ElectronicsParams RandomElectronics(std::mt19937_64& g) {
  ElectronicsParams p;
  auto on = [&] { return g() % 2 == 0; };
  p.gain_mismatch.enabled = on();
  p.dark_offset.enabled = on();
  for (int i = 0; i < 4; ++i) {
    p.gain_mismatch.gains[i] = test::Uniform(g, 0.8, 1.2) * (g() % 11 == 0 ? -1 : 1);
    p.dark_offset.offsets_V[i] = test::Uniform(g, -0.05, 0.05);
    p.dark_temperature.offsets_V[i] = test::Uniform(g, -0.01, 0.01);
  }
  p.gain_temperature.enabled = on();
  p.gain_temperature.tc_per_K = test::Uniform(g, -0.01, 0.01);
  p.dark_temperature.enabled = on();
  p.dark_temperature.doubling_K = test::Uniform(g, 5, 12);
  p.saturation.enabled = on();
  p.saturation.U_sat_V = test::Uniform(g, 0.5, 2.0);
  p.saturation.crosstalk_k = g() % 3 == 0 ? 0.0 : test::Uniform(g, 0, 0.3);
  p.inverted_output.enabled = on();
  p.inverted_output.reference_V = test::Uniform(g, 2, 4);
  p.channel_swap.enabled = on();
  std::array<int, 4> perm{0, 1, 2, 3};
  std::shuffle(perm.begin(), perm.end(), g);
  p.channel_swap.mapping = ChannelMappingText(perm);
  p.noise.enabled = on();
  p.noise.sigma_V = test::Uniform(g, 0, 0.01);
  p.noise.shot_V = g() % 2 ? 0.0 : test::Uniform(g, 0, 0.01);
  p.adc.enabled = on();
  p.adc.bits = std::array<int, 4>{8, 10, 12, 16}[g() % 4];
  p.adc.full_scale_V = test::Uniform(g, 1, 4);
  return p;
}

double RandomSignal(std::mt19937_64& g) {
  switch (g() % 16) {
    case 0:
      return 0.0;
    case 1:
      return -0.0;
    case 2:
      return NAN;
    case 3:
      return 1.7;
    default:
      return test::Uniform(g, -0.2, 2.6);
  }
}

TEST(ElectronicsBlock, EqualsTheScalarChainBitForBitOnEveryWidth) {
  SimdGuard guard;
  auto g = test::SeededRng(2412);
  size_t compared = 0, saturated = 0, clipped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const ElectronicsParams p = RandomElectronics(g);
    ASSERT_EQ(p.Validate(), "") << trial;
    const size_t n = 1 + g() % kBlockPoints;
    double U[4][kBlockPoints], ped[kBlockPoints], T_C[kBlockPoints], normals[4 * kBlockPoints];
    SampleInputs in[kBlockPoints];
    for (size_t k = 0; k < n; ++k) {
      for (int i = 0; i < 4; ++i) U[i][k] = RandomSignal(g);
      ped[k] = g() % 2 ? 0.0 : test::Uniform(g, 0, 0.05);
      in[k].at.T_C = T_C[k] = test::Uniform(g, -20, 60);
    }
    CounterNormals(trial, 0, n, normals);
    const bool with_normals = g() % 4 != 0;
    for (SimdLevel level : Levels()) {
      SetSimd(level);
      ElectronicsBlock b;
      RunElectronicsBlock(p, n, U, ped, T_C, in, with_normals ? normals : nullptr, b);
      for (size_t k = 0; k < n; ++k) {
        const ElectronicsOutput e = RunElectronics(p, {U[0][k], U[1][k], U[2][k], U[3][k]}, ped[k],
                                                   with_normals ? normals + 4 * k : nullptr, in[k]);
        for (int i = 0; i < 4; ++i) {
          ASSERT_TRUE(SameBits(b.volts[i][k], e.volts[i]))
              << SimdName(level) << " trial " << trial << " sample " << k << " channel " << i
              << ": " << b.volts[i][k] << " vs " << e.volts[i];
          ASSERT_EQ(b.counts[i][k], e.counts[i]) << SimdName(level) << " trial " << trial;
        }
        ASSERT_EQ(bool(b.saturated[k]), e.saturated) << SimdName(level) << " trial " << trial;
        ASSERT_EQ(bool(b.adc_clipped[k]), e.adc_clipped) << SimdName(level) << " trial " << trial;
        ++compared;
        saturated += e.saturated;
        clipped += e.adc_clipped;
      }
    }
  }
  // Not vacuous: the generated inputs reach the saturation and the ADC's limits.
  EXPECT_GT(saturated, compared / 20);
  EXPECT_GT(clipped, compared / 20);
}

// A sensor with random electronics and, by trial, optics the batch kernel serves (a round pinhole
// moved by offset and rotation) or not (mask thickness: the per-point path).
SensorConfig RandomSensor(std::mt19937_64& g, int trial) {
  SensorConfig c;
  c.electronics = RandomElectronics(g);
  c.optics.detector_offset.enabled = trial % 2 == 0;
  c.optics.detector_offset.dx_mm = test::Uniform(g, -0.1, 0.1);
  c.optics.detector_rotation.enabled = trial % 3 == 0;
  c.optics.detector_rotation.psi_deg = test::Uniform(g, -5, 5);
  c.optics.mask_thickness.enabled = trial % 5 == 0;
  c.irradiance.cosine.enabled = trial % 4 != 0;
  c.irradiance.stray_light.enabled = trial % 3 == 1;
  c.irradiance.stray_light.pedestal_V = 0.02;
  c.irradiance.stray_light.cos_V = {0.01};
  return c;
}

TEST(SimulateBlock, EqualsItsStagesRunOneSampleAtATime) {
  SimdGuard guard;
  auto g = test::SeededRng(77);
  size_t invalid = 0, per_point = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const SensorConfig cfg = RandomSensor(g, trial);
    ASSERT_EQ(cfg.Validate(), "") << trial;
    const size_t n = 1 + g() % kBlockPoints;
    const uint64_t seed = 5 + trial, index0 = g() % 1000;
    std::vector<Eigen::Vector3d> sun(n);
    std::vector<Conditions> at(n);
    for (size_t k = 0; k < n; ++k) {
      const double ax = test::Uniform(g, -20, 20) * M_PI / 180,
                   ay = test::Uniform(g, -20, 20) * M_PI / 180;
      sun[k] = Eigen::Vector3d(std::tan(ax), std::tan(ay), 1).normalized();
      if (k % 17 == 3) sun[k] = Eigen::Vector3d(0, 0, 1);                  // on axis
      if (k % 23 == 5) sun[k] = Eigen::Vector3d(0.1, 0, -1).normalized();  // behind
      if (k % 29 == 7) sun[k] = Eigen::Vector3d(NAN, 0, 1);
      at[k] = {test::Uniform(g, 0, 6000), test::Uniform(g, -10, 50), {}};
    }
    double normals[4 * kBlockPoints];
    CounterNormals(seed, index0, n, normals);
    // The areas the batch kernel gives for the same centres, valid directions only.
    const bool plain = !cfg.optics.mask_thickness.enabled;
    for (SimdLevel level : Levels()) {
      SetSimd(level);
      SampleBlock b;
      SimulateBlock(cfg, sun.data(), n, seed, index0, at.data(), b);
      for (size_t k = 0; k < n; ++k) {
        const bool valid = sun[k].allFinite() && sun[k].z() > 0;
        if (!valid) {
          EXPECT_EQ(b.status[k], kStatusInvalidSun);
          EXPECT_TRUE(std::isnan(b.electronics.volts[0][k]));
          ++invalid;
          continue;
        }
        // Stage by stage: the spot, the areas, the ideal signals, the electronics.
        const Eigen::Vector2d c = SpotCentre_D(cfg.optics, sun[k]);
        ASSERT_TRUE(SameBits(b.spot_mm[0][k], c.x()) && SameBits(b.spot_mm[1][k], c.y()));
        SpotPieces pieces;
        Channels U = IdealSignals(cfg, sun[k], &pieces);
        if (plain) {  // the batch kernel on this centre, the factor as the fast path applies it
          double a[kNumPieces];
          DiscPiecesBatch(1, &c.x(), &c.y(), 0.5 * cfg.optics.pinhole.diameter_mm, cfg.layout, a);
          std::copy(a, a + kNumPieces, pieces.area_mm2.begin());
          for (int i = 0; i < 4; ++i) {
            ASSERT_NEAR(U[i], b.ideal_V[i][k], 1e-13);  // the scalar kernel, to ~1e-15
            U[i] = b.ideal_V[i][k];
          }
        } else {
          ++per_point;
        }
        for (int i = 0; i < kNumPieces; ++i)
          ASSERT_TRUE(SameBits(b.areas_mm2[k * kNumPieces + i], pieces.area_mm2[i]))
              << "trial " << trial << " sample " << k << " piece " << i;
        for (int i = 0; i < 4; ++i) ASSERT_TRUE(SameBits(b.ideal_V[i][k], U[i]));
        const SampleInputs in{at[k], sun[k].x() / sun[k].z(), sun[k].y() / sun[k].z()};
        const ElectronicsOutput e =
            RunElectronics(cfg.electronics, U, Pedestal_V(cfg.irradiance, at[k].t_s),
                           cfg.electronics.noise.enabled ? normals + 4 * k : nullptr, in);
        int lit = 0;
        double spot = 0;
        for (double a : pieces.area_mm2) spot += a;
        for (int i = 0; i < 4; ++i) {
          ASSERT_TRUE(SameBits(b.electronics.volts[i][k], e.volts[i]))
              << SimdName(level) << " trial " << trial << " sample " << k;
          ASSERT_EQ(b.electronics.counts[i][k], e.counts[i]);
          lit += pieces.area_mm2[i] > kLitAreaFraction * spot;
        }
        uint32_t status = 0;
        if (lit == 0) status |= kStatusSpotOff;
        if (lit < 3) status |= kStatusCoarse;
        if (e.saturated) status |= kStatusSaturated;
        if (e.adc_clipped) status |= kStatusAdcClipped;
        EXPECT_EQ(b.status[k], status) << "trial " << trial << " sample " << k;
        EXPECT_EQ(b.lit[k], lit);
      }
    }
  }
  EXPECT_GT(invalid, 0u);
  EXPECT_GT(per_point, 0u);
}

// NoiselessSignalsMany (the truthless direction solves' path) runs stages 1-2c through the
// electronics block: each sample's values are ApplyNoiseless's on the same ideal signals, bit for
// bit, on every width (with the empirical stage too, which the block runs sample by sample).
TEST(NoiselessSignalsMany, EqualsApplyNoiselessOnTheBlocksIdealSignals) {
  SimdGuard guard;
  auto g = test::SeededRng(4242);
  size_t compared = 0, saturated = 0;
  for (int trial = 0; trial < 40; ++trial) {
    SensorConfig cfg = RandomSensor(g, trial);
    cfg.optics.mask_thickness.enabled = false;  // the batch path (the other is NoiselessSignals)
    if (trial % 4 == 3) {
      cfg.electronics.empirical.enabled = true;
      cfg.electronics.empirical.scale = 0.01;
    }
    ASSERT_EQ(cfg.Validate(), "") << trial;
    const size_t n = 1 + g() % (2 * kBlockPoints);
    std::vector<Eigen::Vector3d> sun(n);
    std::vector<Conditions> at(n);
    std::vector<double> scale(n, 1.0);
    for (size_t k = 0; k < n; ++k) {
      sun[k] = Eigen::Vector3d(std::tan(test::Uniform(g, -0.15, 0.15)),
                               std::tan(test::Uniform(g, -0.15, 0.15)), 1)
                   .normalized();
      at[k] = {test::Uniform(g, 0, 6000), test::Uniform(g, -10, 50), {}};
    }
    for (SimdLevel level : Levels()) {
      SetSimd(level);
      std::vector<Channels> V(n);
      NoiselessSignalsMany(cfg, sun.data(), scale.data(), at.data(), n, V.data());
      for (size_t b0 = 0; b0 < n; b0 += kBlockPoints) {
        const size_t bn = std::min(kBlockPoints, n - b0);
        SampleBlock b;
        SimulateBlock(cfg, sun.data() + b0, bn, 1, 0, at.data() + b0, b);
        for (size_t k = 0; k < bn; ++k) {
          const Channels U{b.ideal_V[0][k], b.ideal_V[1][k], b.ideal_V[2][k], b.ideal_V[3][k]};
          const Eigen::Vector3d& s = sun[b0 + k];
          Channels want;
          saturated +=
              ApplyNoiseless(cfg.electronics, U, Pedestal_V(cfg.irradiance, at[b0 + k].t_s), want,
                             {at[b0 + k], s.x() / s.z(), s.y() / s.z()});
          for (int i = 0; i < 4; ++i)
            ASSERT_TRUE(SameBits(V[b0 + k][i], want[i]))
                << SimdName(level) << " trial " << trial << " sample " << b0 + k;
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(saturated, compared / 50);
}

}  // namespace
}  // namespace quadsun
