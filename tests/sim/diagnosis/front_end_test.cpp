// The front-end, wiring, temperature and orbit effects (issue 13) beyond the library's one-effect
// cases in diagnosis_test.cpp: wiring faults on a line scan and in truthless telemetry, wiring
// combined with a continuous effect, a temperature-driven dark current with saturation, and the
// honest refusals (a temperature effect without a temperature column, the polarity given on
// reading, a harness order a free direction cannot tell, nothing on a clean thermal recording).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "sim/diagnosis/diagnosis.h"
#include "sim/pipeline/sweep.h"
#include "tests/sim/diagnosis/concealed.h"

namespace quadsun {
namespace {

using namespace testing_diagnosis;

const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

void ExpectAtNoise(const Diagnosis& d) {
  EXPECT_TRUE(d.explained) << d.verdict;
  ExpectNoiseLevel(d);
}

std::string NotTried(const Diagnosis& d, const std::string& name) {
  for (const auto& [n, why] : d.not_tried)
    if (n == name) return why;
  return "";
}

const std::vector<std::string> kLine = {"attitudes.alpha_x_deg.n=401",
                                        "attitudes.alpha_y_deg.min=1",
                                        "attitudes.alpha_y_deg.max=1", "attitudes.alpha_y_deg.n=1"};

TEST(FrontEnd, InvertedOutputOnALineScan) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml", kLine);
  const Scenario truth = ConcealEffects(nominal, {"inverted_output"});
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output");
  ExpectRecovered(d.effects[0], truth);
  ExpectAtNoise(d);
}

TEST(FrontEnd, EverySwapOfTwoChannelsOnALineScanIsNamedWithItsMapping) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml", kLine);
  for (const char* mapping : {"A=B,B=A,C=C,D=D", "A=C,B=B,C=A,D=D", "A=A,B=B,C=D,D=C"}) {
    Scenario truth = nominal;
    truth.sensor.electronics.channel_swap = {true, mapping};
    const Diagnosis d = Diagnose(nominal, Record(truth), {});
    ASSERT_EQ(d.effects.size(), 1u) << mapping << ": " << d.verdict;
    EXPECT_EQ(d.effects[0].name, "channel_swap");
    EXPECT_EQ(d.effects[0].setting,
              std::string("effects.channel_swap.mapping = \"") + mapping + "\"");
    EXPECT_EQ(d.fitted.sensor.electronics.channel_swap.mapping, mapping);
    ExpectAtNoise(d);
  }
}

TEST(FrontEnd, SwapWithADetectorOffset) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  const Scenario truth = ConcealEffects(nominal, {"channel_swap", "detector_offset"});
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "channel_swap") << d.verdict;
  EXPECT_EQ(d.effects[1].name, "detector_offset") << d.verdict;
  ExpectRecovered(d.effects[1], truth);
  ExpectAtNoise(d);
}

// A gross misfit no wiring explains (a detector offset of 0.1, -0.08 mm): the wiring step runs,
// its best alternative is judged on the subsample the alternatives were compared on, against the
// current model fitted there, and rejected without a fit on every sample; the offset is named.
TEST(FrontEnd, AWiringThatCannotExplainAGrossMisfitIsRejectedOnItsSubsample) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Scenario truth = ConcealEffects(nominal, {"detector_offset"});
  truth.sensor.optics.detector_offset.dx_mm = 0.1;
  truth.sensor.optics.detector_offset.dy_mm = -0.08;
  const Recording rec = Record(truth);
  const Diagnosis d = Diagnose(nominal, rec, {});
  ASSERT_FALSE(d.rounds.empty());
  ASSERT_EQ(d.rounds[0].size(), 1u);  // the wiring step's one row
  const CandidateScore& w = d.rounds[0][0];
  EXPECT_GT(w.screened_on, 0u) << w.name;
  EXPECT_LT(w.screened_on, rec.sun.size() / 2) << w.name;
  const auto r = std::find_if(d.rejected.begin(), d.rejected.end(),
                              [&](const RejectedCandidate& c) { return c.name == w.name; });
  ASSERT_NE(r, d.rejected.end()) << w.name;
  EXPECT_NE(r->reason.find("samples the alternatives were compared on"), std::string::npos)
      << r->reason;
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "detector_offset") << d.verdict;
  ExpectRecovered(d.effects[0], truth);
}

TEST(FrontEnd, InvertedOutputWithSwapAreFoundTogether) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Scenario truth = ConcealEffects(nominal, {"inverted_output"});
  truth.sensor.electronics.channel_swap = {true, "A=D,B=B,C=C,D=A"};
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output");
  EXPECT_EQ(d.effects[1].name, "channel_swap");
  EXPECT_EQ(d.fitted.sensor.electronics.channel_swap.mapping, "A=D,B=B,C=C,D=A");
  ExpectRecovered(d.effects[0], truth);
  ExpectAtNoise(d);
}

TEST(FrontEnd, DarkTemperatureWithSaturation) {
  const Scenario nominal = LoadScenario(kScen + "thermal_orbit.toml");
  Scenario truth = ConcealEffects(nominal, {"dark_temperature", "saturation"});
  // Within +-7 deg no element sees more than ~1.4 V: saturation at 1.1 V clips ~10 % of samples.
  truth.sensor.electronics.saturation.U_sat_V = 1.1;
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  std::set<std::string> names;
  for (const AddedEffect& e : d.effects) {
    names.insert(e.name);
    ExpectRecovered(e, truth);
  }
  EXPECT_EQ(names, (std::set<std::string>{"dark_temperature", "saturation"})) << d.verdict;
  ExpectAtNoise(d);
}

TEST(FrontEnd, NothingOnACleanThermalRecording) {
  const Scenario nominal = LoadScenario(kScen + "thermal_orbit.toml");
  const Diagnosis d = Diagnose(nominal, Record(nominal), {});
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
  EXPECT_TRUE(d.explained) << d.verdict;
}

TEST(FrontEnd, TemperatureEffectsNeedATemperatureColumnAndTheReportSaysSo) {
  const Scenario nominal = LoadScenario(kScen + "thermal_orbit.toml");
  const Scenario truth = ConcealEffects(nominal, {"gain_temperature"});
  Recording rec = Record(truth);
  rec.aux.erase("temp_C");
  const Diagnosis d = Diagnose(nominal, rec, {});
  EXPECT_NE(NotTried(d, "gain_temperature").find("no temp_C column"), std::string::npos);
  EXPECT_NE(NotTried(d, "dark_temperature").find("no temp_C column"), std::string::npos);
  for (const AddedEffect& e : d.effects) EXPECT_NE(e.name, "gain_temperature");
  EXPECT_NE(DiagnosisMarkdown(d).find("gain_temperature: a temperature effect"), std::string::npos);
  EXPECT_NE(DiagnosisJson(d).find("\"not_tried\""), std::string::npos);
}

TEST(FrontEnd, OrbitStrayLightNeedsAPeriodOfTimeStamps) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");  // a grid: no time
  const Diagnosis d = Diagnose(nominal, Record(ConcealEffects(nominal, {"stray_light"})), {});
  EXPECT_NE(NotTried(d, "stray_light_orbit").find("less than one period"), std::string::npos);
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "stray_light");
}

TEST(FrontEnd, PolarityGivenOnReadingIsNotACandidate) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Recording rec = Record(ConcealEffects(nominal, {"inverted_output"}));
  for (Channels& y : rec.signals)
    for (double& v : y) v = 2.5 - v;  // what --invert --reference-V 2.5 does on reading
  DiagnosisOptions opt;
  opt.inverted_given = true;
  const Diagnosis d = Diagnose(nominal, rec, opt);
  EXPECT_FALSE(NotTried(d, "inverted_output").empty());
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
  EXPECT_TRUE(d.explained) << d.verdict;
}

// Without attitude a swap is known only up to a rotation or reflection of the square (a rotated or
// mirrored sun path lights the elements as the symmetry relabels them): B with D (a mirror) cannot
// be found at all, A with B is found as one of its 8 equivalents, and the report says so.
TEST(FrontEnd, TruthlessFindsASwapUpToTheSquaresSymmetries) {
  const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=400"});
  Scenario truth = nominal;
  truth.sensor.electronics.channel_swap = {true, "A=B,B=A,C=C,D=D"};
  const Diagnosis d = DiagnoseWithoutAttitude(nominal, truth);
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "channel_swap") << d.verdict;
  const std::string found = d.fitted.sensor.electronics.channel_swap.mapping;
  const std::set<std::string> class_of_AB = {
      "A=A,B=B,C=D,D=C", "A=A,B=D,C=B,D=C", "A=B,B=A,C=C,D=D", "A=B,B=C,C=A,D=D",
      "A=C,B=B,C=D,D=A", "A=C,B=D,C=B,D=A", "A=D,B=A,C=C,D=B", "A=D,B=C,C=A,D=B"};
  EXPECT_TRUE(class_of_AB.count(found)) << found;
  EXPECT_NE(d.effects[0].setting.find("A=B,B=A,C=C,D=D"), std::string::npos)
      << d.effects[0].setting;
  EXPECT_TRUE(d.explained) << d.verdict;
  // B with D: the identity's class, not a candidate the data can show.
  truth.sensor.electronics.channel_swap.mapping = "A=A,B=D,C=C,D=B";
  const Diagnosis m = DiagnoseWithoutAttitude(nominal, truth);
  for (const AddedEffect& e : m.effects) EXPECT_NE(e.name, "channel_swap") << m.verdict;
}

// An inverting front end in telemetry without attitude: every recorded channel reads high, so the
// samples are chosen again by their light once the inversion is found (before, a spurious second
// effect, gap_width, was named beside it).
TEST(FrontEnd, TruthlessFindsAnInvertedOutputAlone) {
  const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=400"});
  const Scenario truth = ConcealEffects(nominal, {"inverted_output"});
  const Diagnosis d = DiagnoseWithoutAttitude(nominal, truth);
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "inverted_output");
  ExpectRecovered(d.effects[0], truth);
  EXPECT_TRUE(d.explained) << d.verdict;
}

}  // namespace
}  // namespace quadsun
