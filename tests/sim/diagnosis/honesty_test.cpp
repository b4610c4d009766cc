// Honest verdicts: on recordings whose cause the library does not hold (planted here by test-only
// models), the report says explained: false and names no effect as found; a library effect whose
// best fit is implausible is listed as rejected, with the value it would need; an effect that
// removes too little of the mismatch is not named.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <random>

#include "models/optics.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/pipeline/sweep.h"
#include "tests/sim/diagnosis/concealed.h"

namespace quadsun {
namespace {

using namespace testing_diagnosis;

const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

Scenario Grid() {
  return LoadScenario(kScen + "grid.toml",
                      {"attitudes.alpha_x_deg.n=25", "attitudes.alpha_y_deg.n=25"});
}

// The chi^2/dof of configuration c (noise and ADC off) on recording r, noise sigma_V, at r's sun
// vectors and time stamps (when it has them).
double Chi2Dof(SensorConfig c, const Recording& r, double sigma_V) {
  c.electronics.noise.enabled = c.electronics.adc.enabled = false;
  AttitudeSet set;
  for (size_t k = 0; k < r.sun.size(); ++k) {
    set.sun.push_back(r.sun[k]);
    if (r.t_s.size() == r.sun.size()) set.t_s.push_back(r.t_s[k]);
  }
  const SweepResults m = RunSweep(c, set, 1, 2, false);
  double ss = 0;
  for (size_t k = 0; k < r.signals.size(); ++k)
    for (int i = 0; i < 4; ++i)
      ss += std::pow((r.signals[k][i] - m.signals_V[4 * k + i]) / sigma_V, 2);
  return ss / (4.0 * r.signals.size());
}

void ExpectUnexplained(const Diagnosis& d) {
  EXPECT_FALSE(d.explained) << d.verdict;
  EXPECT_TRUE(d.effects.empty()) << "named as found: " << d.effects[0].name << "; " << d.verdict;
  EXPECT_EQ(d.verdict.rfind("Nothing in the library explains the recording", 0), 0u) << d.verdict;
  EXPECT_FALSE(d.pattern.empty());
}

// Outside the library 1: a converter nonlinearity, v = V + 0.06 V^2 / 1 V.
TEST(Honesty, ConverterNonlinearityIsNotExplained) {
  const Scenario nominal = Grid();
  Recording r = Record(nominal);
  for (Channels& s : r.signals)
    for (double& v : s) v += 0.06 * v * v;
  Diagnosis d = Diagnose(nominal, r, {});
  std::printf("nonlinearity: %s\n", d.verdict.c_str());
  ExpectUnexplained(d);
  EXPECT_NE(d.pattern.find("signal level"), std::string::npos) << d.pattern;
  // The signature's figure is drawn: a transfer curve over the level (a 1-D signature).
  const std::string dir = (std::filesystem::temp_directory_path() / "quadsun_honesty_nl").string();
  std::filesystem::remove_all(dir);
  const ReportFigures figures = WriteDiagnosisReport(dir, d);
  bool drawn = false;
  for (const auto& [name, why] : figures) drawn |= name == "signature.png" && why.empty();
  EXPECT_TRUE(drawn) << figures.back().second;
  EXPECT_TRUE(std::filesystem::exists(dir + "/signature.png"));
  std::filesystem::remove_all(dir);
}

// The library without its wiring rows (inverted_output, channel_swap): what the diagnosis said of
// wiring faults before they were candidates, which must stay an honest "not explained".
DiagnosisOptions WithoutWiring() {
  DiagnosisOptions o;
  for (const std::string& e : EffectLibrary())
    if (e != "inverted_output" && e != "channel_swap") o.library.push_back(e);
  return o;
}

// Outside the library 2: channels B and D swapped in the harness, the swap not a candidate.
TEST(Honesty, SwappedChannelsAreNotExplainedWithoutTheWiringRows) {
  const Scenario nominal = Grid();
  Recording r = Record(nominal);
  for (Channels& s : r.signals) std::swap(s[1], s[3]);
  const Diagnosis d = Diagnose(nominal, r, WithoutWiring());
  std::printf("swap: %s\n", d.verdict.c_str());
  ExpectUnexplained(d);
}

// Outside the library 3: an inverting front end on a 2.5 V reference, not a candidate.
TEST(Honesty, InvertedOutputsAreNotExplainedWithoutTheWiringRows) {
  const Scenario nominal = Grid();
  Recording r = Record(nominal);
  for (Channels& s : r.signals)
    for (double& v : s) v = std::max(0.0, 2.5 - v);
  const Diagnosis d = Diagnose(nominal, r, WithoutWiring());
  std::printf("inverted: %s\n", d.verdict.c_str());
  ExpectUnexplained(d);
}

// Outside the whole library: channel C dead, stuck at 0.3 V. The misfit is gross, so the wiring
// alternatives are tried first; no order of the channels explains a dead one, and it is said.
TEST(Honesty, DeadChannelIsNotExplainedByAnyWiring) {
  const Scenario nominal = Grid();
  Recording r = Record(nominal);
  for (Channels& s : r.signals) s[2] = 0.3;
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("dead channel: %s\n", d.verdict.c_str());
  ExpectUnexplained(d);
  for (const AddedEffect& e : d.partial)
    EXPECT_TRUE(e.name != "channel_swap" && e.name != "inverted_output") << d.verdict;
  // Channel C alone, though the baseline G was fitted against it (the signature refits a common
  // gain with its function: without, "each channel its own, a function of the level").
  EXPECT_NE(d.pattern.find("channel C's recorded level does not follow the light"),
            std::string::npos)
      << d.pattern;
}

// The verdict's tiers: a library effect that removes most of the mismatch (an inverted front end)
// is found although a remainder outside the library is left (a glint of 15 mV toward one
// direction, added to the recorded values); the recording is not explained, and what is left is
// described as a function of the direction.
TEST(Honesty, DecisiveLibraryEffectIsFoundAndTheRemainderDescribed) {
  const Scenario nominal = Grid();
  Recording r = Record(ConcealEffects(nominal, {"inverted_output"}));
  for (size_t k = 0; k < r.signals.size(); ++k) {
    const Eigen::Vector3d& s = r.sun[k];
    const double du = s.x() / s.z() - 0.05, dv = s.y() / s.z() + 0.04;
    for (double& v : r.signals[k]) v += 0.015 * std::exp(-(du * du + dv * dv) / (2 * 0.03 * 0.03));
  }
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("inverted + glint: %s\n", d.verdict.c_str());
  EXPECT_FALSE(d.explained) << d.verdict;
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output");
  EXPECT_EQ(d.verdict.rfind("The nominal model misses inverted_output: found", 0), 0u) << d.verdict;
  EXPECT_NE(d.verdict.find("The remainder is not explained by the library"), std::string::npos);
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  EXPECT_EQ(d.signatures[0].variable, "direction") << d.signatures[0].text;
  EXPECT_EQ(d.signatures[0].channels, "ABCD") << d.signatures[0].text;
}

// Materiality against what the description leaves (issue 35, item 3). The paper's in-orbit case
// (saturation at 1.2 V, 8 % crosstalk; scenarios/diagnosis/orbit.toml, 930 samples) with a glint
// added to the recorded values: 15 mV on every channel within ~1.5 deg of one direction of the
// pass. The glint dominates what saturation leaves, so crosstalk removes under a tenth of the
// mismatch and the selection sets it aside while effects that bend to the glint are named; beside
// the description of what each model leaves, crosstalk earns its place and they do not. Without
// crosstalk planted, the same glint adds nothing to saturation.
void AddGlint(Recording& r, double amp_V, double at_x_deg, double at_y_deg, double width_deg) {
  const double ux = std::tan(at_x_deg * std::numbers::pi / 180),
               uy = std::tan(at_y_deg * std::numbers::pi / 180),
               w = std::tan(width_deg * std::numbers::pi / 180);
  for (size_t k = 0; k < r.signals.size(); ++k) {
    const Eigen::Vector3d& s = r.sun[k];
    const double du = s.x() / s.z() - ux, dv = s.y() / s.z() - uy;
    for (double& v : r.signals[k]) v += amp_V * std::exp(-(du * du + dv * dv) / (2 * w * w));
  }
}

// The orbit case with `planted` concealed (saturation at 1.2 V) and the glint above, diagnosed;
// `truth` receives the true model.
Diagnosis OrbitBesideAGlint(const char* planted, Scenario& truth) {
  const Scenario nominal = LoadScenario(kScen + "orbit.toml");
  truth = ConcealEffects(nominal, {planted});
  truth.sensor.electronics.saturation.U_sat_V = 1.2;
  Recording r = Record(truth);
  AddGlint(r, 0.015, -4, -6, 1.5);
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("%s beside a glint: %s\n", planted, d.verdict.c_str());
  EXPECT_FALSE(d.explained) << d.verdict;
  return d;
}

TEST(Honesty, CrosstalkBesideADominantGlintIsFoundAndTheGlintDescribed) {
  Scenario truth;
  const Diagnosis d = OrbitBesideAGlint("crosstalk", truth);
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  EXPECT_EQ(d.effects[1].name, "crosstalk");
  EXPECT_GT(d.effects[1].described_gain, 10) << d.verdict;
  EXPECT_LT(d.effects[1].mismatch_removed, 0.1) << d.verdict;  // immaterial to the selection
  ExpectRecovered(d.effects[0], truth);
  ExpectRecovered(d.effects[1], truth);
  EXPECT_TRUE(d.partial.empty()) << d.verdict;
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  EXPECT_EQ(d.signatures[0].variable, "direction") << d.signatures[0].text;
  EXPECT_EQ(d.signatures[0].channels, "ABCD") << d.signatures[0].text;
  EXPECT_TRUE(d.signatures[0].common) << d.signatures[0].text;
}

TEST(Honesty, AGlintBesideSaturationAloneAddsNoLibraryEffect) {
  Scenario truth;
  const Diagnosis d = OrbitBesideAGlint("saturation", truth);
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  ExpectRecovered(d.effects[0], truth);
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  EXPECT_EQ(d.signatures[0].variable, "direction") << d.signatures[0].text;
}

// The library and a description fitted together must not trade along a direction they share. The
// paper's ground path (scenarios/horyu4_saturated.toml: 5 deg about X, -20..20 deg about Y) with
// saturation at 1.35 V and a 10 mV glint within 3 deg of (8, -5.3) deg: a common additive function
// of the direction and the dark offsets the selection named beside saturation share their constant
// part, and fitted jointly they wandered along it (offsets -0.36 V, U_sat 0.99 V, the library
// alone 363 mV off). Such a joint fit is not kept (kPolicy.joint_sigma_ratio).
TEST(Honesty, AJointFitDoesNotTradeAnEffectForTheDescription) {
  // (its crosstalk 0, as the truth's: the file's 10 % would be a second difference to find)
  Scenario nominal = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_saturated.toml",
                                  {"effects.saturation.enabled=false"});
  nominal.sensor.electronics.saturation.crosstalk_k = 0;
  Scenario truth = ConcealEffects(nominal, {"saturation"});
  truth.sensor.electronics.saturation.U_sat_V = 1.35;
  Recording r = Record(truth);
  AddGlint(r, 0.010, 8, -5.3, 3);
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("saturation and a glint on the ground path: %s\n", d.verdict.c_str());
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  ExpectRecovered(d.effects[0], truth);
  EXPECT_LT(d.final.rms_V, d.baseline.rms_V) << d.verdict;
  for (const AddedEffect& e : d.partial)
    for (const FittedParameter& p : e.params)
      if (p.key.find("dark_offset") != std::string::npos) {
        EXPECT_LT(std::abs(p.value), 0.02) << p.key << "; " << d.verdict;
      }
}

// What is not explained is still modelled: fitted.toml carries the signatures as its empirical
// effect, and the forward model run from that file (read back, noise and ADC off) at the
// recording's sun vectors fits the recording to the noise, where the same model without them does
// not; the angle-accuracy table gains the empirical model's rows. Two recordings: a dead channel
// (nothing found, the signature on the nominal model) and an inverted front end with a glint
// (inverted_output found, the signature on what it leaves).
TEST(Honesty, FittedScenarioWithTheSignaturesReproducesTheRecording) {
  const Scenario nominal = Grid();
  Recording dead = Record(nominal);
  for (Channels& s : dead.signals) s[2] = 0.3;
  Recording glint = Record(ConcealEffects(nominal, {"inverted_output"}));
  for (size_t k = 0; k < glint.signals.size(); ++k) {
    const Eigen::Vector3d& s = glint.sun[k];
    const double du = s.x() / s.z() - 0.05, dv = s.y() / s.z() + 0.04;
    for (double& v : glint.signals[k])
      v += 0.015 * std::exp(-(du * du + dv * dv) / (2 * 0.03 * 0.03));
  }
  for (const Recording* r : {&dead, &glint}) {
    Diagnosis d = Diagnose(nominal, *r, {});
    ASSERT_FALSE(d.signatures.empty()) << d.verdict;
    const std::string dir =
        (std::filesystem::temp_directory_path() / "quadsun_honesty_fitted").string();
    std::filesystem::remove_all(dir);
    WriteDiagnosisReport(dir, d);
    // (its attitude set is the recording's file, which this test keeps in memory)
    SensorConfig with = LoadScenario(dir + "/fitted.toml", {"attitudes.kind=grid"}).sensor;
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(with.electronics.empirical.enabled);
    SensorConfig without = with;
    without.electronics.empirical.enabled = false;
    const double a = Chi2Dof(with, *r, d.noise_sigma_V), b = Chi2Dof(without, *r, d.noise_sigma_V);
    std::printf(
        "%s: chi2/dof %.3g without the signatures, %.3g with (held out %.3g); angle "
        "error recalibrated on the fitted model %.4f deg, on the empirical one %.4f deg\n",
        d.effects.empty() ? "dead channel" : "inverted + glint", b, a,
        d.signatures.back().chi2_dof_held_out_after, d.accuracy.recording_recalibrated,
        d.accuracy.recording_empirical);
    EXPECT_GT(b, 2);  // the glint: 15 mV over a small part of the field
    EXPECT_LT(a, 1.5) << d.signatures[0].text;
    EXPECT_TRUE(std::isfinite(d.accuracy.recording_empirical)) << d.accuracy.note;
    EXPECT_FALSE(d.map_signature.value.empty());
  }
}

// Outside the whole library, on a recording that visits each direction seven times: every channel's
// gain drifts by 3 % over the recording (not with the temperature). The repeats then differ by
// the drift, so the noise comes from the neighbouring samples instead (before: the repeats gave
// 6.2 mV for 2 mV, everything "fitted to the noise", and gain_temperature with angular_response
// were named as found).
TEST(Honesty, GainDriftInTimeIsNotExplainedAndDoesNotInflateTheNoise) {
  const Scenario nominal = LoadScenario(kScen + "thermal_orbit.toml");
  Recording r = Record(nominal);
  for (size_t k = 0; k < r.signals.size(); ++k)
    for (double& v : r.signals[k]) v *= 1 + 0.03 * r.t_s[k] / 21600;
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("gain drift: %s\n", d.verdict.c_str());
  ExpectUnexplained(d);
  const double expect = std::sqrt(4e-6 + std::pow(3.3 / 4095, 2) / 12);
  EXPECT_NEAR(d.noise_sigma_V, expect, 0.1 * expect) << d.noise_method;
}

// A library effect at an implausible magnitude: a pinhole 40 % wider than designed is not a
// tolerance; the best fit is reported as rejected with the value it needs.
TEST(Honesty, ImplausibleFitIsRejectedWithTheValueItNeeds) {
  const Scenario nominal = Grid();
  Scenario truth = nominal;
  truth.sensor.optics.pinhole.diameter_mm = 1.4;
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  std::printf("wide pinhole, whole library: %s\n", d.verdict.c_str());
  for (const AddedEffect& e : d.effects) EXPECT_NE(e.name, "pinhole_diameter") << d.verdict;
  // The diameter alone: the mechanism, without other effects to trade against.
  DiagnosisOptions only;
  only.library = {"pinhole_diameter"};
  const Diagnosis o = Diagnose(nominal, Record(truth), only);
  EXPECT_FALSE(o.explained) << o.verdict;
  bool named = !o.effects.empty(), rejected = false;
  for (const RejectedCandidate& c : o.rejected)
    if (c.name == "pinhole_diameter") {
      rejected = true;
      EXPECT_NE(c.reason.find("needs sensor.pinhole_diameter_mm = 1.4"), std::string::npos)
          << c.reason;
      EXPECT_NE(c.reason.find("plausible 0.85 to 1.15"), std::string::npos) << c.reason;
    }
  EXPECT_FALSE(named) << o.verdict;
  EXPECT_TRUE(rejected) << o.verdict;
}

// The same library effect within its tolerance is found and the recording explained.
TEST(Honesty, PlausibleFitIsFoundAndExplained) {
  const Scenario nominal = Grid();
  Scenario truth = nominal;
  truth.sensor.optics.pinhole.diameter_mm = 1.08;
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  EXPECT_TRUE(d.explained) << d.verdict;
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "pinhole_diameter");
  EXPECT_GT(d.effects[0].mismatch_removed, 0.95);
}

// A window of index 1.8 over a wide field: after refraction (thickness at the nominal index) the
// index is fitted too. To third order in tan(theta) (w, n) and (w, h) move the spot alike, so over
// the fine field the index and a height change explain the data equally well (delta BIC 718.4 vs
// 718.2 at 0.3 mV): the report must name them as ambiguous rather than pick one silently.
TEST(Honesty, RefractionIndexIsTriedAndItsAmbiguityWithHeightIsSaid) {
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", {"attitudes.alpha_x_deg.min=-15", "attitudes.alpha_x_deg.max=15",
                            "attitudes.alpha_y_deg.min=-15", "attitudes.alpha_y_deg.max=15",
                            "attitudes.alpha_x_deg.n=31", "attitudes.alpha_y_deg.n=31"});
  const Scenario truth = ConcealEffects(nominal, {"refraction_index"});
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  std::printf("refraction index: %s\n", d.verdict.c_str());
  EXPECT_TRUE(d.explained) << d.verdict;
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "refraction");
  ASSERT_EQ(d.ambiguous.size(), 1u) << d.verdict;
  const auto& g = d.ambiguous[0];
  EXPECT_NE(std::find(g.begin(), g.end(), "refraction_index"), g.end()) << d.verdict;
  EXPECT_NE(std::find(g.begin(), g.end(), "height"), g.end()) << d.verdict;
  EXPECT_NE(d.verdict.find("cannot tell"), std::string::npos) << d.verdict;
}

// A recording shaped like the real turntable one (a PSD sun sensor): 29 beta lines from -18 to
// 18 deg, alpha -20..20 deg in 1 deg steps, 10 samples a step (11 890 samples); the detector's
// position response linear where the quadrant's is not (an ideal pin-cushion PSD's corner currents,
// written here: I = S/4 (1 + sx xi + sy eta + sx sy xi eta), xi = 2x/L, the elements' places as
// the quadrant's), read through an inverting front end on a 2 V reference, 3 mV noise; the nominal
// model a quadrant sensor of the same size. Lines of the recording: `line` per sample.
// The turntable's sun on line b (beta from -18 to 18 deg over 29 lines) at step a (alpha = a deg).
Eigen::Vector3d TurntableSun(int b, int a) {
  const double d = M_PI / 180, beta = (-18 + 36.0 * b / 28) * d, alpha = a * d;
  return {std::sin(alpha) * std::cos(beta), std::sin(beta), std::cos(alpha) * std::cos(beta)};
}

struct Twin {
  Scenario nominal;
  Recording rec;
  std::vector<int> line;
};
Twin TurntableTwin() {
  Twin tw;
  tw.nominal = LoadScenario(
      kScen + "grid.toml",
      {"sensor.height_mm=1.5", "effects.noise.sigma_V=0.003", "effects.adc.enabled=false"});
  SensorConfig c = tw.nominal.sensor;
  c.electronics.noise.enabled = false;
  c.irradiance.derive_G = false;
  const double L = 3.2, ref = 2.0;  // [mm] (S5990-01: 4.5 for 4 mm), [V]
  std::mt19937_64 rng(33);
  std::normal_distribution<double> noise(0, 0.003);
  tw.rec.path = "turntable twin (test)";
  for (int b = 0; b < 29; ++b)
    for (int a = -20; a <= 20; ++a)
      for (int r = 0; r < 10; ++r) {
        const Eigen::Vector3d sun = TurntableSun(b, a);
        const Channels q = NoiselessSignals(c, sun);
        const double S = q[0] + q[1] + q[2] + q[3];
        const Eigen::Vector2d x = SpotCentre_D(c.optics, sun);
        const double xi = 2 * x.x() / L, eta = 2 * x.y() / L;
        const int sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};  // A -x+y, B +x+y, C +x-y, D
        Channels v;
        for (int i = 0; i < 4; ++i)
          v[i] =
              ref - S / 4 * (1 + sx[i] * xi + sy[i] * eta + sx[i] * sy[i] * xi * eta) + noise(rng);
        tw.rec.sun.push_back(sun);
        tw.rec.signals.push_back(v);
        tw.rec.t_s.push_back(0.1 * double(tw.rec.sun.size()));
        tw.line.push_back(b);
      }
  tw.rec.has_sun = true;
  return tw;
}

// The lines of the twin whose index has the parity `odd`.
Recording Lines(const Twin& tw, bool odd) {
  Recording r = tw.rec;
  r.sun.clear(), r.signals.clear(), r.t_s.clear();
  for (size_t k = 0; k < tw.rec.sun.size(); ++k)
    if ((tw.line[k] % 2 == 1) == odd) {
      r.sun.push_back(tw.rec.sun[k]);
      r.signals.push_back(tw.rec.signals[k]);
      r.t_s.push_back(tw.rec.t_s[k]);
    }
  return r;
}

// The decisive physics is kept whatever a description of the nominal residual scores: the inversion
// is found with its reference and the detector family with it (the wiring step's combination: a
// pin-cushion PSD, not the nominal quadrant), what the library's PSD does not reproduce described
// (this twin's total is the quadrant elements' sum, without the light the gaps would lose: a PSD
// collects it), and the fitted scenario, trained on the even lines, predicts the odd lines at the
// noise, better than the nominal model and than the same model without its signatures.
TEST(Honesty, TurntableTwinKeepsTheInversionAndDescribesTheRemainder) {
  const Twin tw = TurntableTwin();
  const Recording train = Lines(tw, false), test = Lines(tw, true);
  Diagnosis d = Diagnose(tw.nominal, train, {});
  std::printf("turntable twin: %s\n", d.verdict.c_str());
  EXPECT_EQ(d.classification, "found") << d.verdict;
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output") << d.verdict;
  ASSERT_GE(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[1].name, "detector_family") << d.verdict;
  EXPECT_EQ(d.effects[1].setting, "sensor.detector = \"psd_pincushion\"") << d.verdict;
  EXPECT_EQ(d.verdict.rfind("The recording follows a pin-cushion PSD", 0), 0u) << d.verdict;
  // The reference is not asserted: the remainder's description (a free function of the direction
  // per channel) absorbs any constant per channel, so the reference is identified only through the
  // library model, whose G trades against it when the remainder lies in the difference signals
  // (docs/diagnosis.md, "Limits"). It is printed.
  for (const FittedParameter& p : d.effects[0].params)
    std::printf("%s %.5f +- %.5f (truth 2 V)\n", p.key.c_str(), p.value, p.sigma);
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  EXPECT_FALSE(d.signatures_replace_partial);
  EXPECT_EQ(d.signatures[0].validation, "whole lines or passes");
  EXPECT_EQ(d.signatures[0].blocks, 15u);  // the even lines
  // The library may fit the light the twin's gaps lose (a function of the direction common to all
  // channels) as an angular response; the signatures then describe a smaller remainder, so their
  // share of it is not the measure: the held-out lines' chi^2/dof below is.
  // fitted.toml on the held-out lines, against the nominal model (G as the baseline fitted it).
  const std::string dir = (std::filesystem::temp_directory_path() / "quadsun_twin").string();
  std::filesystem::remove_all(dir);
  WriteDiagnosisReport(dir, d);
  SensorConfig with = LoadScenario(dir + "/fitted.toml", {"attitudes.kind=grid"}).sensor;
  std::filesystem::remove_all(dir);
  SensorConfig without = with;
  without.electronics.empirical.enabled = false;
  SensorConfig nominal = tw.nominal.sensor;
  nominal.irradiance.derive_G = false;
  nominal.irradiance.G_V = d.G_baseline.value;
  const double a = Chi2Dof(with, test, 0.003), b = Chi2Dof(without, test, 0.003),
               n = Chi2Dof(nominal, test, 0.003);
  std::printf("held-out lines: chi2/dof nominal %.4g, fitted without signatures %.4g, with %.4g\n",
              n, b, a);
  EXPECT_LT(a, b) << d.signatures[0].text;
  EXPECT_LT(b, n);
  EXPECT_LT(a, 1.1) << d.signatures[0].text;  // at the noise (spread 0.009 on 23 780 entries)
}

// Issue 34's recording shaped like the real one, made from the forward model: the PSD of
// scenarios/psd_foresail1.toml (pin-cushion, 4 mm, L = 4.5 mm) with vignetting (the light falling
// by 40 % at 27 deg off axis: T = 1 + c (tan^2 alpha_x + tan^2 alpha_y), c = -0.4 / tan^2 27 deg),
// an inverting front end on a 2 V reference, 29 beta lines x 41 alpha steps x 10 samples at 10 Hz,
// the total light drifting with time (a lamp's: 1 + 0.13 sin(2 pi t / 500 s), lines differing by up
// to 30 %), 3 mV noise. `nominal_overrides` set the nominal model.
Twin PsdTurntableTwin(const std::vector<std::string>& nominal_overrides) {
  const std::string scen = QUADSUN_SOURCE_DIR "/scenarios/psd_foresail1.toml";
  const double c = -0.4 / std::pow(std::tan(27 * M_PI / 180), 2), ref = 2.0;
  SensorConfig truth =
      LoadScenario(scen, {"effects.noise.enabled=false", "effects.adc.enabled=false",
                          "effects.angular_response.enabled=true",
                          "effects.angular_response.coefficients=[0, 0, " + std::to_string(c) +
                              ", 0, " + std::to_string(c) + "]"})
          .sensor;
  std::vector<std::string> o = {"effects.noise.sigma_V=0.003", "effects.adc.enabled=false"};
  o.insert(o.end(), nominal_overrides.begin(), nominal_overrides.end());
  Twin tw;
  tw.nominal = LoadScenario(scen, o);
  std::mt19937_64 rng(34);
  std::normal_distribution<double> noise(0, 0.003);
  tw.rec.path = "PSD turntable twin (test)";
  for (int b = 0; b < 29; ++b)
    for (int a = -20; a <= 20; ++a)
      for (int r = 0; r < 10; ++r) {
        const Eigen::Vector3d sun = TurntableSun(b, a);
        const double t = 0.1 * double(tw.rec.sun.size());
        const double lamp = 1 + 0.13 * std::sin(2 * M_PI * t / 500);
        const Channels q = NoiselessSignals(truth, sun);
        Channels v;
        for (int i = 0; i < 4; ++i) v[i] = ref - lamp * q[i] + noise(rng);
        tw.rec.sun.push_back(sun);
        tw.rec.signals.push_back(v);
        tw.rec.t_s.push_back(t);
        tw.line.push_back(b);
      }
  tw.rec.has_sun = true;
  return tw;
}

// With the PSD nominal, trained on the even lines: the inversion is found with its reference, the
// vignetting fitted with its truth (c20 = c02 = -1.540, the library and the description fitted
// together: fitted first, the vignetting across the lines took half of the lamp's drift along the
// raster), the lamp's drift described as a function of time common to all channels and
// multiplicative (on the light, which the inverting front end subtracts from its reference), and
// the fitted scenario predicts the odd lines at the noise.
TEST(Honesty, PsdTurntableTwinFindsInversionAndVignettingAndDescribesTheLamp) {
  const Twin tw = PsdTurntableTwin({});
  const Recording train = Lines(tw, false), test = Lines(tw, true);
  const Diagnosis d = Diagnose(tw.nominal, train, {});
  std::printf("PSD turntable twin: %s\n", d.verdict.c_str());
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output") << d.verdict;
  ASSERT_EQ(d.effects[0].params.size(), 1u);
  EXPECT_NEAR(d.effects[0].params[0].value, 2.0, 5 * d.effects[0].params[0].sigma) << d.verdict;
  // The vignetting, found or partial (the verdict's tier), with its truth.
  std::vector<AddedEffect> all = d.effects;
  all.insert(all.end(), d.partial.begin(), d.partial.end());
  const auto vig = std::find_if(all.begin(), all.end(),
                                [](const AddedEffect& e) { return e.name == "angular_response2"; });
  ASSERT_NE(vig, all.end()) << d.verdict;
  const double c = -0.4 / std::pow(std::tan(27 * M_PI / 180), 2);
  for (const FittedParameter& p : vig->params) {
    std::printf("%s %.5f +- %.5f\n", p.key.c_str(), p.value, p.sigma);
    const double truth = p.key.find("[3]") != std::string::npos ? 0.0 : c;  // [3]: c11
    EXPECT_NEAR(p.value, truth, 0.01 * std::abs(c)) << p.key;
  }
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  const SignatureFound& f = d.signatures[0];
  std::printf("signature: %s\n", f.text.c_str());
  EXPECT_EQ(f.variable, "time") << f.text;
  EXPECT_EQ(f.form, "multiplicative") << f.text;
  EXPECT_TRUE(f.common) << f.text;
  EXPECT_EQ(f.channels, "ABCD") << f.text;
  EXPECT_GE(f.held_out_removed, 0.9) << f.text;
  // fitted.toml on the odd lines (never seen): at the noise (the spread of chi^2/dof on 23 780
  // entries is 0.009; the margin is the lamp function's interpolation between the trained lines).
  const std::string dir = (std::filesystem::temp_directory_path() / "quadsun_psd_twin").string();
  std::filesystem::remove_all(dir);
  WriteDiagnosisReport(dir, d);
  const SensorConfig with = LoadScenario(dir + "/fitted.toml", {"attitudes.kind=grid"}).sensor;
  std::filesystem::remove_all(dir);
  SensorConfig without = with;
  without.electronics.empirical.enabled = false;
  const double a = Chi2Dof(with, test, 0.003), b = Chi2Dof(without, test, 0.003);
  std::printf("odd lines: chi2/dof fitted without the signature %.4g, with it %.4g\n", b, a);
  EXPECT_LT(a, 1.1);
  EXPECT_LT(a, b / 50);
}

// The same recording under a quadrant nominal of the PSD's outline: the detector family is named.
TEST(Honesty, PsdTurntableTwinUnderAQuadrantNominalNamesTheFamily) {
  const Twin tw = PsdTurntableTwin(
      {"sensor.detector=\"quadrant\"", "sensor.element_size_mm=1.985", "sensor.gap_mm=0.03"});
  const Diagnosis d = Diagnose(tw.nominal, Lines(tw, false), {});
  std::printf("PSD turntable twin, quadrant nominal: %s\n", d.verdict.c_str());
  ASSERT_GE(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output") << d.verdict;
  EXPECT_EQ(d.effects[1].name, "detector_family") << d.verdict;
  EXPECT_EQ(d.effects[1].setting, "sensor.detector = \"psd_pincushion\"") << d.verdict;
}

// A channel stuck at 0.9 V on a spinning-satellite recording (6000 samples): the signature names
// channel C alone (the simplest trial within the noise's spread of the best: C's own function with
// the common gain, not each channel's with the baseline's G error in the other three), its size C's.
TEST(Honesty, StuckChannelOnASpinIsDescribedOnItsChannel) {
  const Scenario nominal = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_spin.toml");
  Recording r = Record(nominal);
  for (Channels& s : r.signals) s[2] = 0.9;
  const Diagnosis d = Diagnose(nominal, r, {});
  std::printf("stuck channel on a spin: %s\n", d.verdict.c_str());
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  const SignatureFound& f = d.signatures[0];
  std::printf("channels %s, sizes A %.4g B %.4g C %.4g D %.4g V\n", f.channels.c_str(),
              f.channel_size_V[0], f.channel_size_V[1], f.channel_size_V[2], f.channel_size_V[3]);
  EXPECT_EQ(f.channels, "C") << f.text;
  for (int i : {0, 1, 3}) EXPECT_EQ(f.channel_size_V[i], 0.0) << f.text;
  EXPECT_GT(f.channel_size_V[2], 100 * d.noise_sigma_V) << f.text;
}

// Causes outside the library on a 25 x 25 grid with time stamps: the held-out figures are on the
// report's scale — the first signature starts from the final model's chi^2/dof, a held-out model
// cannot beat the noise beyond its spread, the shares lie in [0, 1], and the interleaved score is
// reported beside.
TEST(Honesty, HeldOutFiguresAreOnTheReportsScale) {
  const Scenario nominal = Grid();
  const Recording clean = Record(nominal);
  const size_t N = clean.signals.size();
  std::vector<std::pair<std::string, Recording>> cases;
  auto add = [&](const std::string& name, const std::function<void(Recording&)>& f) {
    Recording r = clean;
    r.t_s.clear();
    for (size_t k = 0; k < N; ++k) r.t_s.push_back(double(k));
    f(r);
    cases.push_back({name, r});
  };
  add("converter nonlinearity", [](Recording& r) {
    for (Channels& s : r.signals)
      for (double& v : s) v += 0.06 * v * v;
  });
  add("linear crosstalk B into C", [](Recording& r) {
    for (Channels& s : r.signals) s[2] += 0.08 * s[1];
  });
  add("gain drift of channel B", [N](Recording& r) {
    for (size_t k = 0; k < N; ++k) r.signals[k][1] *= 1 + 0.05 * double(k) / double(N);
  });
  add("multiplexed converter skew", [&clean, N](Recording& r) {  // channel i read i/4 sample late
    for (size_t k = 0; k + 1 < N; ++k)
      for (int i = 1; i < 4; ++i)
        r.signals[k][i] += 0.25 * i * (clean.signals[k + 1][i] - clean.signals[k][i]);
  });
  for (const auto& [name, r] : cases) {
    const Diagnosis d = Diagnose(nominal, r, {});
    std::printf("%s: %s\n", name.c_str(), d.pattern.c_str());
    for (size_t j = 0; j < d.signatures.size(); ++j) {
      const SignatureFound& f = d.signatures[j];
      std::printf(
          "  %s on %s: held out on %zu %s, chi2/dof %.4g -> %.4g, removed %.4g; "
          "interleaved -> %.4g, removed %.4g\n",
          f.variable.c_str(), f.channels.c_str(), f.blocks, f.validation.c_str(),
          f.chi2_dof_held_out_before, f.chi2_dof_held_out_after, f.held_out_removed,
          f.chi2_dof_held_out_after_interleaved, f.held_out_removed_interleaved);
      if (j == 0 && !d.signatures_replace_partial) {
        EXPECT_NEAR(f.chi2_dof_held_out_before, d.final.chi2_dof, 1e-9 * d.final.chi2_dof) << name;
      }
      const double spread = 5 * std::sqrt(2 / d.final.dof);
      EXPECT_GE(f.chi2_dof_held_out_after, 1 - spread) << name;
      EXPECT_GE(f.chi2_dof_held_out_after_interleaved, 1 - spread) << name;
      EXPECT_LT(f.chi2_dof_held_out_after, f.chi2_dof_held_out_before) << name;
      for (double share : {f.held_out_removed, f.held_out_removed_interleaved}) {
        EXPECT_GE(share, 0.0) << name;
        EXPECT_LE(share, 1.0) << name;
      }
      EXPECT_GE(f.held_out_removed, 0.1) << name;  // reported only when material
    }
  }
}

}  // namespace
}  // namespace quadsun

namespace quadsun {
namespace {

// One-channel faults outside the library on a spinning-satellite recording without attitude
// (t, A-D; scenarios/horyu4_spin.toml, 3000 samples): the directions the nominal solves absorb
// part of each and spread the rest over the four channels; with the signatures inside the
// truthless model (the directions re-solved with them) each is described on its own channel. The
// faults, applied to the recorded signals: a speck on element B (a quarter of its light lost
// around one direction of the passes), channel C dead at 0.9 V. (A channel compressed as
// 1.2 tanh(V / 1.2 V) is not here: along the passes' one line the directions absorb it down to
// chi^2/dof 1.28 and the library's angular response and gain mismatch take the rest; on a raster
// it is described on its channel, tests/sim/diagnosis/signature/signature_test.cpp.)
struct OneChannelFault {
  const char* name;
  int channel;
  std::function<void(Recording&)> apply;
};

void ExpectDescribedOnItsChannel(const OneChannelFault& f) {
  // Half the scenario's 600 s (3000 samples, seven passes): the suite's time; the 6000-sample
  // recording's figures are in the closing note of issue 35.
  const Scenario nominal =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_spin.toml", {"attitudes.duration_s=300"});
  Recording r = Record(nominal);
  f.apply(r);
  for (Eigen::Vector3d& s : r.sun) s = Eigen::Vector3d(0, 0, 1);
  DiagnosisOptions opt;
  opt.truthless = true;
  const auto start = std::chrono::steady_clock::now();
  const Diagnosis d = Diagnose(nominal, r, opt);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s without attitude (%.1f s; %s): %s\n", f.name, seconds,
              DiagnosisCostSummary(d, 4).c_str(), d.verdict.c_str());
  ASSERT_FALSE(d.signatures.empty()) << d.verdict;
  const SignatureFound& g = d.signatures[0];
  EXPECT_EQ(g.channels, std::string(1, char('A' + f.channel))) << g.text;
  EXPECT_GT(g.held_out_removed, 0.8) << g.text;
}

TEST(Honesty, TruthlessSpeckOnOneElementIsDescribedOnItsChannel) {
  ExpectDescribedOnItsChannel(
      {"a speck on element B", 1, [](Recording& r) {
         // Centred where B is brightest among the samples with all four elements lit.
         size_t c = 0;
         double best = -1;
         for (size_t k = 0; k < r.signals.size(); ++k) {
           const Channels& s = r.signals[k];
           if (*std::min_element(s.begin(), s.end()) < 0.2) continue;
           const double share = s[1] / (s[0] + s[1] + s[2] + s[3]);
           if (share > best) best = share, c = k;
         }
         const Eigen::Vector2d at(r.sun[c].x() / r.sun[c].z(), r.sun[c].y() / r.sun[c].z());
         for (size_t k = 0; k < r.signals.size(); ++k) {
           const Eigen::Vector2d q(r.sun[k].x() / r.sun[k].z(), r.sun[k].y() / r.sun[k].z());
           r.signals[k][1] *= 1 - 0.25 * std::exp(-(q - at).squaredNorm() / (2 * 0.015 * 0.015));
         }
       }});
}

TEST(Honesty, TruthlessDeadChannelIsDescribedOnItsChannel) {
  ExpectDescribedOnItsChannel({"channel C dead", 2, [](Recording& r) {
                                 for (Channels& s : r.signals) s[2] = 0.9;
                               }});
}

}  // namespace
}  // namespace quadsun
