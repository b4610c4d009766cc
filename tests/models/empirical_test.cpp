// The empirical effect (models/empirical.h): its validator names the broken key, and its values
// follow from the B-spline by hand. A uniform cubic B-spline whose coefficients are linear in
// their index, c_m = a + b m, is the straight line a + b (s + 1), s = (x - lo) / (hi - lo) (nb - 3)
// (the basis sums to 1 and its first moment is t + 1 on each segment); constant coefficients give
// the constant.
#include "models/empirical.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "models/sensor_model.h"

namespace quadsun {
namespace {

EmpiricalParams LinearLevelTerm(const char* form) {
  EmpiricalParams p;
  p.enabled = true;
  p.first.variable = "level";
  p.first.form = form;
  p.first.channels = "C";
  p.first.range = {0.0, 2.0};                    // nb = 5: two segments, s = x
  p.first.values = {0, 0.01, 0.02, 0.03, 0.04};  // f(x) = 0.01 (x + 1)
  return p;
}

TEST(Empirical, LevelTermAddsTheSplineByHand) {
  const EmpiricalParams p = LinearLevelTerm("additive");
  ASSERT_EQ(ValidateEmpirical(p), "");
  Channels V{0.3, 0.4, 0.5, 0.6};
  ApplyEmpirical(p, SampleInputs{}, V);
  EXPECT_NEAR(V[2], 0.5 + 0.01 * 1.5, 1e-15);
  EXPECT_EQ(V[0], 0.3);
  EXPECT_EQ(V[1], 0.4);
  EXPECT_EQ(V[3], 0.6);
  Channels W{0.3, 0.4, 3.0, 0.6};  // beyond the range: clamped to x = 2
  ApplyEmpirical(p, SampleInputs{}, W);
  EXPECT_NEAR(W[2], 3.0 + 0.03, 1e-15);
}

TEST(Empirical, TheCommonGainScalesEveryChannelBeforeTheTerms) {
  EmpiricalParams p = LinearLevelTerm("additive");
  p.scale = 0.1;
  Channels V{0.3, 0.4, 0.5, 0.6};
  ApplyEmpirical(p, SampleInputs{}, V);
  EXPECT_NEAR(V[0], 0.33, 1e-15);
  EXPECT_NEAR(V[2], 0.55 + 0.015, 1e-15);  // the term's x: the signal before the stage
}

TEST(Empirical, MultiplicativeTermScalesTheSignal) {
  const EmpiricalParams p = LinearLevelTerm("multiplicative");
  Channels V{0.3, 0.4, 0.5, 0.6};
  ApplyEmpirical(p, SampleInputs{}, V);
  EXPECT_NEAR(V[2], 0.5 * (1 + 0.015), 1e-15);
}

// Behind an inverting front end (V = reference - light) a multiplicative term and the common gain
// scale the light's part, V - reference, not V.
TEST(Empirical, MultiplicativeTermScalesTheLightBehindAnInvertedOutput) {
  EmpiricalParams p = LinearLevelTerm("multiplicative");
  p.scale = 0.1;
  const double ref = 2.0;
  Channels V{1.7, 1.6, 1.5, 1.4};
  ApplyEmpirical(p, SampleInputs{}, V, ref);
  EXPECT_NEAR(V[0], 1.7 + 0.1 * (1.7 - ref), 1e-15);
  // x of a level term is the signal itself (1.5 V: f = 0.025); the factor multiplies 1.5 - 2.
  EXPECT_NEAR(V[2], 1.5 + (0.1 + 0.025) * (1.5 - ref), 1e-15);
}

// Two terms both read the signals before the stage and add.
TEST(Empirical, TwoTermsAddOnTheSignalsBeforeTheStage) {
  EmpiricalParams p = LinearLevelTerm("additive");
  p.second.variable = "other_channel";
  p.second.form = "additive";
  p.second.channels = "AD";
  p.second.source = "C";
  p.second.range = {0.0, 1.0};                       // nb = 4, s = x
  p.second.values = {1, 1, 1, 1, 0, 0.1, 0.2, 0.3};  // A: f = 1; D: f = 0.1 (x + 1)
  ASSERT_EQ(ValidateEmpirical(p), "");
  Channels V{0.3, 0.4, 0.5, 0.6};
  ApplyEmpirical(p, SampleInputs{}, V);
  EXPECT_NEAR(V[0], 1.3, 1e-15);
  EXPECT_NEAR(V[3], 0.6 + 0.1 * 1.5, 1e-15);  // x = C before the first term: 0.5
  EXPECT_NEAR(V[2], 0.515, 1e-15);
}

// Time, temperature, rate and direction come from the sample's inputs; direction through the whole
// forward model from the sun vector's (s_x / s_z, s_y / s_z).
TEST(Empirical, InputsOfTheSample) {
  EmpiricalParams p;
  p.enabled = true;
  p.first.channels = "ABCD";
  p.first.common = true;
  p.first.range = {0.0, 10.0};                // nb = 4: s = x / 10
  p.first.values = {0, 0.001, 0.002, 0.003};  // f = 0.001 (s + 1)
  SampleInputs in;
  in.at.t_s = 5;
  in.at.T_C = 2.5;
  in.at.rate_V_s = {0, 0, 7.5, 0};
  const std::pair<const char*, double> cases[] = {
      {"time", 0.0015}, {"temperature", 0.00125}, {"rate", 0.00175}};
  for (const auto& [var, f] : cases) {
    p.first.variable = var;
    ASSERT_EQ(ValidateEmpirical(p), "") << var;
    Channels V{0, 0, 0, 0};
    ApplyEmpirical(p, in, V);
    EXPECT_NEAR(V[std::string(var) == "rate" ? 2 : 1], f, 1e-15) << var;
  }
  SensorConfig c;
  SensorConfig e = c;
  e.electronics.empirical.enabled = true;
  EmpiricalTerm& t = e.electronics.empirical.first;
  t.variable = "direction";
  t.channels = "B";
  t.range = {-0.1, 0.1, -0.1, 0.1};  // nb = 4 per axis: s_u = (u + 0.1) / 0.2
  t.values.assign(16, 0.0);
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) t.values[a * 4 + b] = 0.01 * a;  // f = 0.01 (s_u + 1)
  ASSERT_EQ(e.Validate(), "");
  const Eigen::Vector3d sun = Eigen::Vector3d(0.05, -0.03, 1).normalized();
  const Channels V0 = NoiselessSignals(c, sun), V1 = NoiselessSignals(e, sun);
  EXPECT_NEAR(V1[1] - V0[1], 0.01 * ((0.05 + 0.1) / 0.2 + 1), 1e-14);
  EXPECT_EQ(V1[0], V0[0]);
  const Sample s = Simulate(e, sun, 1, 0);  // the vectorised path: the same
  EXPECT_NEAR(s.volts[1], V1[1], 1e-14);
}

TEST(Empirical, ValidatorNamesTheBrokenKey) {
  struct Case {
    std::function<void(EmpiricalParams&)> set;
    const char* key;
  };
  const Case cases[] = {
      {[](EmpiricalParams& p) { p.first.variable = "humidity"; }, "effects.empirical.variable "},
      {[](EmpiricalParams& p) { p.first.variable.clear(); }, "effects.empirical.variable "},
      {[](EmpiricalParams& p) { p.first.form = "both"; }, "effects.empirical.form "},
      {[](EmpiricalParams& p) { p.first.channels = "CC"; }, "effects.empirical.channels "},
      {[](EmpiricalParams& p) { p.first.channels = "E"; }, "effects.empirical.channels "},
      {[](EmpiricalParams& p) { p.first.channels = ""; }, "effects.empirical.channels "},
      {[](EmpiricalParams& p) { p.first.source = "B"; }, "effects.empirical.source "},
      {[](EmpiricalParams& p) {
         p.first.variable = "other_channel";
         p.first.source = "C";
       },
       "effects.empirical.source "},
      {[](EmpiricalParams& p) {
         p.first.range = {0, 1, 2, 3};
       },
       "effects.empirical.range "},
      {[](EmpiricalParams& p) {
         p.first.range = {1, 0};
       },
       "effects.empirical.range "},
      {[](EmpiricalParams& p) {
         p.first.values = {0, 0, 0};
       },
       "effects.empirical.values "},
      {[](EmpiricalParams& p) { p.first.values = {0, 0, 0, 0, 0, 0, 0, NAN}; },
       "effects.empirical.values "},
      {[](EmpiricalParams& p) {
         p.first.variable = "direction";
         p.first.range = {0, 1, 0, 1};
         p.first.values.assign(20, 0.0);  // not a square
       },
       "effects.empirical.values "},
      {[](EmpiricalParams& p) {
         p.second = p.first;
         p.second.form = "";
       },
       "effects.empirical.form_2 "},
      {[](EmpiricalParams& p) { p.second.range = {NAN}; }, "effects.empirical.range_2 "},
      {[](EmpiricalParams& p) { p.scale = -1; }, "effects.empirical.scale "},
  };
  for (const Case& c : cases) {
    EmpiricalParams p = LinearLevelTerm("additive");
    c.set(p);
    const std::string m = ValidateEmpirical(p);
    EXPECT_EQ(m.rfind(c.key, 0), 0u) << "expected " << c.key << "..., got '" << m << "'";
  }
  EmpiricalParams off = LinearLevelTerm("additive");
  off.enabled = false;
  off.first.form = "both";
  EXPECT_EQ(ValidateEmpirical(off), "") << "a switch that is off is not checked";
}

}  // namespace
}  // namespace quadsun
