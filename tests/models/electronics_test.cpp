#include "models/electronics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "models/random.h"

namespace quadsun {
namespace {

TEST(Electronics, GainOffsetPedestal) {
  ElectronicsParams p;
  p.gain_mismatch = {true, {1.1, -1.0, 0.9, 1.0}};
  p.dark_offset = {true, {0.01, 3.3, 0.0, -0.02}};
  const Channels V = ApplyGainOffset(p, {1.0, 0.5, 0.2, 0.0}, 0.05);
  EXPECT_DOUBLE_EQ(V[0], 1.1 * 1.0 + 0.01 + 0.05);
  EXPECT_DOUBLE_EQ(V[1], -0.5 + 3.3 + 0.05);  // inverting front end on a reference voltage
  EXPECT_DOUBLE_EQ(V[2], 0.9 * 0.2 + 0.05);
  EXPECT_DOUBLE_EQ(V[3], -0.02 + 0.05);
}

TEST(Electronics, TemperatureLawsOfGainAndDarkOffset) {
  ElectronicsParams p;
  p.gain_mismatch = {true, {1.1, 1.0, 0.9, 1.0}};
  p.gain_temperature = {true, -0.003, 20.0};
  p.dark_offset = {true, {0.01, 0.0, 0.0, 0.0}};
  p.dark_temperature = {true, {0.002, 0.004, 0.0, 0.001}, 25.0, 8.0};
  const Channels U{1.0, 0.5, 0.2, 0.0};
  const double T = 41.0;  // 21 K above the gain's reference, 16 K (two doublings) above the dark's
  const Channels V = ApplyGainOffset(p, U, 0.05, T);
  const double g = 1 - 0.003 * 21;
  EXPECT_NEAR(V[0], 1.1 * g * 1.0 + 0.01 + 0.002 * 4 + 0.05, 1e-15);
  EXPECT_NEAR(V[1], g * 0.5 + 0.004 * 4 + 0.05, 1e-15);
  EXPECT_NEAR(V[2], 0.9 * g * 0.2 + 0.05, 1e-15);
  EXPECT_NEAR(V[3], 0.001 * 4 + 0.05, 1e-15);
  // At the reference temperatures both laws vanish.
  p.gain_temperature.T_ref_C = 25;
  const Channels W = ApplyGainOffset(p, U, 0.0, 25.0);
  EXPECT_NEAR(W[0], 1.1 + 0.01 + 0.002, 1e-15);
}

TEST(Electronics, InvertedOutputAfterSaturationThenTheSwap) {
  ElectronicsParams p;
  p.saturation = {true, 1.0, 0.0};
  p.inverted_output = {true, 2.5};
  p.channel_swap = {true, "A=A,B=D,C=C,D=B"};
  Channels V;
  ApplyNoiseless(p, {1.4, 0.3, 0.2, 0.1}, 0.0, V);
  // Saturated A is clipped before the inversion: 2.5 - 1.0; B and D exchanged.
  EXPECT_DOUBLE_EQ(V[0], 1.5);
  EXPECT_DOUBLE_EQ(V[1], 2.5 - 0.1);
  EXPECT_DOUBLE_EQ(V[2], 2.5 - 0.2);
  EXPECT_DOUBLE_EQ(V[3], 2.5 - 0.3);
}

TEST(Electronics, ChannelMappingIsAPermutation) {
  std::array<int, 4> m;
  EXPECT_EQ(ParseChannelMapping("A=A,B=D,C=C,D=B", m), "");
  EXPECT_EQ(m, (std::array<int, 4>{0, 3, 2, 1}));
  EXPECT_EQ(ParseChannelMapping(" D=A, C=B, B=C, A=D ", m), "");  // any order, blanks ignored
  EXPECT_EQ(m, (std::array<int, 4>{3, 2, 1, 0}));
  EXPECT_EQ(ChannelMappingText(m), "A=D,B=C,C=B,D=A");
  for (const char* bad : {"A=A,B=A,C=C,D=D", "A=A,A=B,C=C,D=D", "A=A,B=B,C=C", "A=E,B=B,C=C,D=D",
                          "A-A,B=B,C=C,D=D", ""})
    EXPECT_NE(ParseChannelMapping(bad, m), "") << bad;
  ElectronicsParams p;
  p.channel_swap = {true, "A=B,B=B,C=C,D=D"};
  EXPECT_NE(p.Validate().find("effects.channel_swap.mapping"), std::string::npos);
  p.channel_swap.enabled = false;
  p.inverted_output = {true, 0.0};
  EXPECT_NE(p.Validate().find("effects.inverted_output.reference_V"), std::string::npos);
  p.inverted_output.enabled = false;
  p.dark_temperature = {true, {0, 0, 0, 0}, 25, 0};
  EXPECT_NE(p.Validate().find("effects.dark_temperature.doubling_K"), std::string::npos);
  p.dark_temperature.enabled = false;
  p.gain_temperature = {true, 0.1, 25};
  EXPECT_NE(p.Validate().find("effects.gain_temperature.tc_per_K"), std::string::npos);
}

TEST(Saturation, Eq18LeaksHalfKIntoEachNeighbourNoneToDiagonal) {
  SaturationParams p{true, 1.7, 0.12};
  Channels V{0.3, 2.1, 0.4, 0.05};  // B saturates, excess 0.4
  ASSERT_TRUE(ApplySaturation(p, V));
  EXPECT_DOUBLE_EQ(V[1], 1.7);
  EXPECT_NEAR(V[0], 0.3 + 0.06 * 0.4, 1e-15);  // A: neighbour of B
  EXPECT_NEAR(V[2], 0.4 + 0.06 * 0.4, 1e-15);  // C: neighbour of B
  EXPECT_DOUBLE_EQ(V[3], 0.05);                // D: diagonal, nothing
}

TEST(Saturation, RingNeighboursDAndAB) {
  SaturationParams p{true, 1.0, 0.2};
  Channels V{0, 0, 0, 1.5};  // D saturates: leaks to C and A
  ApplySaturation(p, V);
  EXPECT_NEAR(V[0], 0.05, 1e-15);
  EXPECT_NEAR(V[2], 0.05, 1e-15);
  EXPECT_EQ(V[1], 0.0);
}

TEST(Saturation, CompensationEq23To26RecoversUnsaturatedSignals) {
  // Paper eq. (23)-(26): with U_max = A+B+C+D of the unsaturated signals, the compensation inverts
  // eq. (18) exactly when one channel saturates.
  const double k = 0.1;
  SaturationParams p{true, 1.6, k};
  const Channels U{0.2, 1.9, 0.3, 0.0};
  Channels V = U;
  ApplySaturation(p, V);
  const double u_max = U[0] + U[1] + U[2] + U[3];
  const double u_abcd = V[0] + V[1] + V[2] + V[3];
  const double b_satur = (u_max - u_abcd) / (1 - k);                      // eq. (23)
  EXPECT_NEAR(V[0] - k * (u_max - u_abcd) / (2 * (1 - k)), U[0], 1e-15);  // eq. (24)
  EXPECT_NEAR(V[2] - k * (u_max - u_abcd) / (2 * (1 - k)), U[2], 1e-15);  // eq. (25)
  EXPECT_NEAR(V[1] + b_satur, U[1], 1e-15);                               // eq. (26)
}

TEST(Saturation, OffSwitchAndBelowLimitChangeNothing) {
  Channels V{2.0, 2.5, 0.1, 0.0};
  EXPECT_FALSE(ApplySaturation(SaturationParams{false, 1.0, 0.1}, V));
  EXPECT_EQ(V[1], 2.5);
  Channels W{0.5, 0.9, 0.1, 0.0};
  EXPECT_FALSE(ApplySaturation(SaturationParams{true, 1.0, 0.1}, W));
  EXPECT_EQ(W[1], 0.9);
}

TEST(Noise, WhiteGaussianWithStatedSigmaIndependentPerSampleAndChannel) {
  NoiseParams p{true, 0.002, 0.0};
  const int n = 200000;
  std::vector<Channels> x(n);
  for (int k = 0; k < n; ++k) {
    x[k] = {1, 1, 1, 1};
    ApplyNoise(p, 42, k, x[k]);
  }
  for (int c = 0; c < 4; ++c) {
    double m = 0, v = 0, lag = 0, cross = 0, m4 = 0;
    for (int k = 0; k < n; ++k) m += x[k][c] - 1;
    m /= n;
    for (int k = 0; k < n; ++k) {
      const double e = x[k][c] - 1 - m;
      v += e * e;
      m4 += e * e * e * e;
      if (k > 0) lag += e * (x[k - 1][c] - 1 - m);
      cross += e * (x[k][(c + 1) % 4] - 1);
    }
    v /= n;
    const double sd = std::sqrt(v);
    // Standard errors: mean sigma/sqrt(n) = 4.5e-6; sd sigma/sqrt(2n) ~ 3.2e-6 -> 5-sigma bounds.
    EXPECT_NEAR(m, 0.0, 5 * 0.002 / std::sqrt(n));
    EXPECT_NEAR(sd, 0.002, 5 * 0.002 / std::sqrt(2.0 * n));
    EXPECT_NEAR(lag / (n * v), 0.0, 5 / std::sqrt(n));    // white, not a random walk
    EXPECT_NEAR(cross / (n * v), 0.0, 5 / std::sqrt(n));  // channels independent
    EXPECT_NEAR(m4 / (n * v * v), 3.0, 0.05);             // Gaussian kurtosis
  }
}

TEST(Noise, ShotTermAddsVarianceProportionalToSignal) {
  NoiseParams p{true, 0.0, 1e-5};
  const int n = 100000;
  double v = 0;
  for (int k = 0; k < n; ++k) {
    Channels x{2, 2, 2, 2};
    ApplyNoise(p, 1, k, x);
    v += (x[0] - 2) * (x[0] - 2);
  }
  EXPECT_NEAR(v / n, 2e-5, 2e-5 * 5 * std::sqrt(2.0 / n));
}

TEST(Noise, DependsOnlyOnSeedAndIndex) {
  EXPECT_EQ(CounterNormal(7, 123, 2), CounterNormal(7, 123, 2));
  EXPECT_NE(CounterNormal(7, 123, 2), CounterNormal(7, 124, 2));
  EXPECT_NE(CounterNormal(7, 123, 2), CounterNormal(8, 123, 2));
}

TEST(Adc, QuantisesToNearestAndClips) {
  AdcParams p{true, 12, 3.3};
  const double lsb = 3.3 / 4095;
  ElectronicsOutput o;
  o.volts = {1.0, -0.1, 3.5, 2.4 * lsb};
  ApplyAdc(p, o);
  EXPECT_EQ(o.counts[0], static_cast<int>(std::nearbyint(1.0 / lsb)));
  EXPECT_DOUBLE_EQ(o.volts[0], o.counts[0] * lsb);
  EXPECT_EQ(o.counts[1], 0);
  EXPECT_EQ(o.counts[2], 4095);
  EXPECT_EQ(o.counts[3], 2);
  EXPECT_TRUE(o.adc_clipped);
}

TEST(ElectronicsValidate, NamesTheBrokenConstraint) {
  ElectronicsParams p;
  p.saturation = {true, 1.7, 1.0};
  EXPECT_NE(p.Validate().find("effects.saturation.crosstalk_k"), std::string::npos);
  p = ElectronicsParams{};
  p.adc = {true, 0, 3.3};
  EXPECT_NE(p.Validate().find("effects.adc.bits"), std::string::npos);
  p = ElectronicsParams{};
  p.gain_mismatch = {true, {1, 0, 1, 1}};
  EXPECT_NE(p.Validate().find("effects.gain_mismatch.gains[1]"), std::string::npos);
  EXPECT_EQ(ElectronicsParams{}.Validate(), "");
}

}  // namespace
}  // namespace quadsun
