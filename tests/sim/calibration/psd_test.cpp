// A PSD through the commands' library calls (docs/psd.md): calibrate and process round trips for
// each type (the lateral types' own ratio formula: the quadrant's on their outputs would not map
// to the spot), the calibration file's family and its refusal of another family, the scenario
// file round trip, and the test vectors.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/io/errors.h"
#include "sim/pipeline/scenario.h"
#include "sim/studies/testvectors.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";

// The Foresail-1-like sensor noise-free over +-40 deg (the spot wholly on the 4 mm area up to
// atan((2 - 0.15) / 1.5) = 51 deg along an axis).
Scenario Foresail(const std::string& family) {
  return LoadScenario(kScenarios + "psd_foresail1.toml",
                      {"sensor.detector=\"" + family + "\"", "effects.noise.enabled=false",
                       "effects.adc.enabled=false", "attitudes.alpha_x_deg={min=-40,max=40,n=41}",
                       "attitudes.alpha_y_deg={min=-40,max=40,n=41}"});
}

TEST(PsdCalibration, EachTypeCalibratesAndProcessesToItsPositionFormula) {
  for (const char* family : {"psd_duolateral", "psd_tetralateral", "psd_pincushion"}) {
    const Scenario sc = Foresail(family);
    CalibrationOptions o;
    const Calibration cal =
        Calibrate(SimulateCalibrationSet(sc, sc.seed + 1, 2), Design::Of(sc.sensor), o);
    EXPECT_STREQ(DetectorFamilyName(cal.family), family);
    const ErrorMap m = ComputeErrorMap(sc, cal, 30.0, 0.1, 2);
    // Noise-free and wholly inside, the centroid is the spot's centre and the ratio linear in it:
    // the odd polynomial holds it exactly (the rounding only).
    EXPECT_LT(m.radius_stats.max, 1e-9) << family;
    EXPECT_EQ(m.radius_stats.failed, 0u) << family;
    std::printf("%s: mean %.2e deg, max %.2e deg within 30 deg (noise-free)\n", family,
                m.radius_stats.mean, m.radius_stats.max);
  }
}

TEST(PsdCalibration, TheCalibrationFileRecordsTheFamilyAndRefusesAnother) {
  const Scenario sc = Foresail("psd_duolateral");
  const Calibration cal =
      Calibrate(SimulateCalibrationSet(sc, 1, 2), Design::Of(sc.sensor), CalibrationOptions{});
  const std::string text = CalibrationToToml(cal);
  EXPECT_NE(text.find("detector = 'psd_duolateral'"), std::string::npos) << text;
  const Calibration back = ParseCalibration(text, "cal.toml");
  EXPECT_EQ(back.family, DetectorFamily::kPsdDuoLateral);
  try {
    CheckDesign(back, Design::Of(LoadScenario(kScenarios + "horyu4.toml").sensor), "cal.toml");
    ADD_FAILURE() << "a PSD calibration was accepted for a quadrant";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another detector: psd_duolateral vs scenario quadrant"),
              std::string::npos)
        << e.what();
  }
  // A quadrant's calibration file has no detector key (as before the PSD family).
  const Scenario q = LoadScenario(kScenarios + "horyu4.toml",
                                  {"attitudes.alpha_x_deg.n=21", "attitudes.alpha_y_deg.n=21"});
  EXPECT_EQ(CalibrationToToml(Calibrate(SimulateCalibrationSet(q, 1, 2), Design::Of(q.sensor),
                                        CalibrationOptions{}))
                .find("detector"),
            std::string::npos);
}

TEST(PsdCalibration, TheQuadrantCorrectionsAreRefused) {
  const Scenario sc = Foresail("psd_pincushion");
  CalibrationOptions o;
  o.algorithm = Algorithm::kPolyGap;
  try {
    Calibrate(SimulateCalibrationSet(sc, 1, 2), Design::Of(sc.sensor), o);
    ADD_FAILURE() << "poly_gap was accepted on a PSD";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not apply to a psd_pincushion detector"),
              std::string::npos);
  }
}

TEST(PsdScenario, WritesItsFamilyAndLoadsBackTheSame) {
  const Scenario sc = LoadScenario(kScenarios + "psd_foresail1.toml");
  EXPECT_EQ(sc.sensor.detector.family, DetectorFamily::kPsdPinCushion);
  EXPECT_DOUBLE_EQ(sc.sensor.detector.psd.resistance_length_mm, 4.5);
  const std::string text = ScenarioToToml(sc);
  EXPECT_NE(text.find("detector = 'psd_pincushion'"), std::string::npos);
  EXPECT_EQ(ScenarioToToml(ParseScenario(text, "back.toml")), text);
  EXPECT_EQ(ScenarioToToml(LoadScenario(kScenarios + "horyu4.toml")).find("psd"),
            std::string::npos);
  try {
    LoadScenario(kScenarios + "psd_foresail1.toml", {"sensor.detector=\"psd_spiral\""});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--set sensor.detector=\"psd_spiral\": ", 0), 0u)
        << e.what();
    EXPECT_EQ(e.where().key, "sensor.detector");
  }
  try {
    LoadScenario(kScenarios + "psd_foresail1.toml", {"sensor.psd.resistance_length_mm=0.5"});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "--set sensor.psd.resistance_length_mm=0.5: must be within 0.25-4 x"),
              std::string::npos)
        << e.what();
  }
}

TEST(PsdTestVectors, EdgeCasesStraddleTheActiveAreaAndOutOfFieldIsDark) {
  const Scenario sc = LoadScenario(kScenarios + "psd_foresail1.toml");
  const Calibration cal =
      Calibrate(SimulateCalibrationSet(sc, sc.seed + 1, 2), Design::Of(sc.sensor), {});
  size_t edge = 0, edge_valid = 0, out = 0;
  for (const TestVector& v : MakeTestVectors(sc, cal)) {
    if (v.kind == "edge") edge += 1, edge_valid += v.estimate.valid;
    if (v.kind == "out_of_fov") {
      ++out;
      EXPECT_FALSE(v.estimate.valid);  // the spot wholly off the area: dark
    }
  }
  EXPECT_EQ(edge, 16u);
  EXPECT_EQ(edge_valid, 16u);  // on both sides of the edge the clipped spot still gives a centroid
  EXPECT_EQ(out, 8u);
}

}  // namespace
}  // namespace quadsun
