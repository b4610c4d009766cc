// The diagnosis on recordings with concealed effects (ConcealEffects plants them; the nominal
// model does not know) and on the three recordings made outside quadsun: the planted effect is
// named first, its parameters come back, the residual falls to the noise, and nothing is reported
// on noise alone.
#include "sim/diagnosis/diagnosis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "sim/diagnosis/select/state.h"
#include "sim/io/errors.h"
#include "sim/pipeline/sweep.h"
#include "tests/sim/diagnosis/concealed.h"

namespace quadsun {
namespace {

using namespace testing_diagnosis;

const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";
const std::string kData = QUADSUN_SOURCE_DIR "/tests/data/recordings/";

struct ConcealCase {
  std::string name;     // test name
  std::string nominal;  // scenario under scenarios/diagnosis/
  std::vector<std::string> planted;
  std::vector<std::string> overrides;  // of the nominal (e.g. a narrower grid)
  bool truthless = false;
  bool located = true;  // the mismatch is large enough to show as a region before it is named
};
void PrintTo(const ConcealCase& c, std::ostream* os) { *os << c.name; }

class Concealed : public ::testing::TestWithParam<ConcealCase> {};

TEST_P(Concealed, PlantedEffectNamedFirstParametersRecoveredResidualAtNoise) {
  const ConcealCase& c = GetParam();
  const Scenario nominal = LoadScenario(kScen + c.nominal, c.overrides);
  const Scenario truth = ConcealEffects(nominal, c.planted);
  DiagnosisOptions opt;
  opt.truthless = c.truthless;
  const Diagnosis d = Diagnose(nominal, Record(truth), opt);
  std::printf("%s: %s\n", c.name.c_str(), d.verdict.c_str());
  ASSERT_EQ(d.effects.size(), c.planted.size()) << d.verdict;
  for (size_t i = 0; i < c.planted.size(); ++i) {
    EXPECT_EQ(d.effects[i].name, c.planted[i]) << d.verdict;
    if (d.effects[i].name == c.planted[i]) ExpectRecovered(d.effects[i], truth);
    EXPECT_GT(d.effects[i].delta_bic, 10);
  }
  if (c.located) {  // the mismatch was located before it was named
    EXPECT_FALSE(d.regions.empty());
  }
  EXPECT_TRUE(d.explained) << d.verdict;
  ExpectNoiseLevel(d);
  EXPECT_TRUE(d.regions_after.empty()) << d.regions_after.front().text;
}

std::vector<ConcealCase> Cases() {
  std::vector<ConcealCase> v;
  for (const std::string& e : EffectLibrary()) {
    if (e == "cosine") {
      v.push_back({e, "grid_nocosine.toml", {e}});
    } else if (e == "crosstalk") {
      // Too few saturated samples on the grid: the paper's in-orbit case below covers it.
    } else if (e == "refraction_index") {
      // A candidate once refraction is in the model: tests/sim/diagnosis/honesty_test.cpp.
    } else if (e == "solar_disc") {
      // The real sun (0.2666 deg) is at the detection limit at 2 mV (docs/diagnosis.md): 0.5 mV and
      // a 16-bit ADC here, on a 25 x 25 grid (the quadrature costs 32 nodes per sample).
      v.push_back({e,
                   "grid.toml",
                   {e},
                   {"attitudes.alpha_x_deg.n=25", "attitudes.alpha_y_deg.n=25",
                    "effects.noise.sigma_V=0.0005", "effects.adc.bits=16"},
                   false,
                   /*located=*/false});
    } else if (e == "mask_thickness") {
      // Lens spots and the solar-disc quadrature cost 10-30x a plain disc (50x more under ASan):
      // a 25 x 25 grid keeps the sanitized suite short; docs/diagnosis_results.md's table uses 41 x 41.
      v.push_back(
          {e, "grid.toml", {e}, {"attitudes.alpha_x_deg.n=25", "attitudes.alpha_y_deg.n=25"}});
    } else if (e == "dark_temperature" || e == "gain_temperature" || e == "stray_light_orbit") {
      // Temperature and orbit laws: a raster flown seven times in four orbits, 5-35 deg C.
      v.push_back({e, "thermal_orbit.toml", {e}});
    } else if (e == "stray_light_orbit2" || e == "stray_light_period") {
      // the second harmonic, or the period 5 % shorter than the nominal, once the first is in
      v.push_back({e, "thermal_orbit.toml", {"stray_light_orbit", e}});
    } else if (e == "psd_distortion" || e == "detector_family_of_psd") {  // under a PSD nominal
      v.push_back({e, "psd_grid.toml", {e}});
    } else if (e == "psd_resistance_length") {
      // Only h / L is identifiable while the spot is inside the area:
      // Diagnosis.APsdResistanceLengthIsAmbiguousWithTheHeight below.
    } else if (e == "angular_response2") {  // the curvature with the tilt (its plant has both)
      v.push_back({e, "grid.toml", {"angular_response", e}});
    } else {
      v.push_back({e, "grid.toml", {e}});
    }
  }
  v.push_back({"offset_and_gain", "grid.toml", {"detector_offset", "gain_mismatch"}});
  v.push_back({"rotation_and_stray_light", "grid.toml", {"detector_rotation", "stray_light"}});
  return v;
}

INSTANTIATE_TEST_SUITE_P(Library, Concealed, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

// The paper's case: saturation at 0.6 G with 8 % crosstalk on an in-orbit-like spin time series
// (the sun 4 deg off the boresight), where saturated samples keep 3 elements lit.
Scenario OrbitTruth(const Scenario& nominal) {
  Scenario t = ConcealEffects(nominal, {"crosstalk"});
  t.sensor.electronics.saturation.U_sat_V = 1.2;
  return t;
}

TEST(Diagnosis, PaperCaseSaturationThenCrosstalkOnAnOrbitTimeSeries) {
  const Scenario nominal = LoadScenario(kScen + "orbit.toml");
  const Scenario truth = OrbitTruth(nominal);
  const Diagnosis d = Diagnose(nominal, Record(truth), {});
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  EXPECT_EQ(d.effects[1].name, "crosstalk");
  ExpectRecovered(d.effects[0], truth);
  ExpectRecovered(d.effects[1], truth);
  ExpectNoiseLevel(d);
  // Located: a saturated channel's level band and the time bins.
  bool level = false, time = false;
  for (const Region& r : d.regions) {
    level = level || (r.kind == RegionKind::kLevel && r.text.find("-1.") != std::string::npos);
    time = time || r.kind == RegionKind::kTime;
  }
  EXPECT_TRUE(level && time);
}

TEST(Diagnosis, TruthlessFindsSaturationFromTheSignalsAlone) {
  // Half the orbit's duration (465 samples): a per-sample solve at every evaluation is slow under
  // the sanitizers; docs/diagnosis_results.md's table runs the whole 1200 s.
  const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=600"});
  const Scenario truth = OrbitTruth(nominal);
  const Diagnosis d = DiagnoseWithoutAttitude(nominal, truth);
  ASSERT_GE(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  ExpectRecovered(d.effects[0], truth);
  ExpectNoiseLevel(d);
  // Effects that only move the spot are not candidates: a free direction absorbs them — all but
  // the detector offset, which the cosine factor reveals (the orbit's nominal has it on and the
  // intensity is not fitted).
  bool offset_tried = false;
  for (const CandidateScore& c : d.rounds[0]) {
    EXPECT_TRUE(c.name != "height" && c.name != "refraction" && c.name != "detector_rotation")
        << c.name;
    offset_tried |= c.name == "detector_offset";
  }
  EXPECT_TRUE(offset_tried);
}

// Without attitude a detector offset (dx, dy) is absorbed by the direction up to the cosine
// factor: the direction that puts the spot back has cos(theta) of another direction, a tilt
// T ~ 1 + (dx tan alpha_x + dy tan alpha_y) / h. On a ±8° grid with only an offset planted, the
// truthless search names it (or an effect the data cannot tell from it, with it among the
// ambiguous), its value recovered where named; with the intensity fitted per sample (which absorbs
// the cosine too) and with the cosine factor off it is not a candidate at all, and invisible.
// (The grid's t column is all zeros: no direction path, the coarse samples left out.)
TEST(Diagnosis, TruthlessSeesADetectorOffsetThroughTheCosineFactor) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Scenario truth = nominal;
  truth.sensor.optics.detector_offset = {true, 0.06, -0.04};
  const Diagnosis d = DiagnoseWithoutAttitude(nominal, truth);
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  const AddedEffect& first = d.effects[0];
  const bool named = first.name == "detector_offset";
  const bool ambiguous = std::find(first.ambiguous_with.begin(), first.ambiguous_with.end(),
                                   "detector_offset") != first.ambiguous_with.end();
  std::string scores;
  for (const CandidateScore& c : d.rounds[0])
    scores += c.name + " " + std::to_string(c.delta_bic) + "; ";
  EXPECT_TRUE(named || ambiguous) << d.verdict << "\nround 1: " << scores;
  if (named) ExpectRecovered(first, truth);
  for (bool intensity : {true, false}) {
    Scenario nom = nominal;
    DiagnosisOptions opt;
    opt.truthless = true;
    opt.fit_intensity = intensity;
    if (!intensity) nom.sensor.irradiance.cosine.enabled = false;
    Scenario t = nom;
    t.sensor.optics.detector_offset = {true, 0.06, -0.04};
    Recording rec = Record(t);
    for (auto& v : rec.sun) v = Eigen::Vector3d(0, 0, 1);
    const Diagnosis e = Diagnose(nom, rec, opt);
    for (const auto& round : e.rounds)
      for (const CandidateScore& c : round) EXPECT_NE(c.name, "detector_offset") << intensity;
    // And the offset is then invisible: the directions absorb it, the nominal model fits.
    EXPECT_TRUE(e.effects.empty()) << e.verdict;
  }
}

// The paper's own case without attitude: the saturated samples have one or two lit elements, so
// their directions come from the direction path in time through the fine samples of their pass;
// with them saturation and crosstalk are both found (before, the saturated samples were dropped and
// crosstalk, read off the dark neighbours of a saturated element, was not identifiable).
TEST(Diagnosis, TruthlessFindsSaturationAndCrosstalkFromTheSignalsInTime) {
  // The whole 1200 s (930 samples): in 600 s too few samples saturate for crosstalk's ΔBIC.
  const Scenario nominal = LoadScenario(kScen + "orbit.toml");
  Scenario truth = ConcealEffects(nominal, {"crosstalk"});
  truth.sensor.electronics.saturation.U_sat_V = 1.2;
  truth.sensor.electronics.saturation.crosstalk_k = 0.1;
  const Diagnosis d = DiagnoseWithoutAttitude(nominal, truth);
  std::printf("truthless paper case: %s\n", d.verdict.c_str());
  EXPECT_TRUE(d.explained) << d.verdict;
  ASSERT_EQ(d.effects.size(), 2u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "saturation");
  EXPECT_EQ(d.effects[1].name, "crosstalk");
  ExpectRecovered(d.effects[0], truth);
  ExpectRecovered(d.effects[1], truth);
}

TEST(Diagnosis, NothingReportedOnNoiseAlone) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  const Diagnosis d = Diagnose(nominal, Record(nominal), {});
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
  EXPECT_LT(d.baseline.chi2_dof, 1.1);
  EXPECT_NE(d.verdict.find("fits the recording to the noise"), std::string::npos);
  // The noise estimate: 2 mV plus quantisation (lsb 0.806 mV).
  const double expect = std::sqrt(4e-6 + std::pow(3.3 / 4095, 2) / 12);
  EXPECT_NEAR(d.noise_sigma_V, expect, 0.1 * expect) << d.noise_method;
}

TEST(Diagnosis, HeightAndRefractionAreNamedTogetherInANarrowField) {
  // Within +-3 deg a window of thickness w acts as a height change of w (1 - 1/n) to first order.
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", {"attitudes.alpha_x_deg.min=-3", "attitudes.alpha_x_deg.max=3",
                            "attitudes.alpha_y_deg.min=-3", "attitudes.alpha_y_deg.max=3"});
  const Diagnosis d = Diagnose(nominal, Record(ConcealEffects(nominal, {"refraction"})), {});
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  ASSERT_EQ(d.ambiguous.size(), 1u) << d.verdict;
  const auto& g = d.ambiguous[0];
  EXPECT_NE(std::find(g.begin(), g.end(), "refraction"), g.end());
  EXPECT_NE(std::find(g.begin(), g.end(), "height"), g.end());
}

TEST(Diagnosis, RepeatedSunVectorsGiveThePooledNoise) {
  Scenario nominal = LoadScenario(kScen + "grid.toml",
                                  {"attitudes.alpha_x_deg.n=11", "attitudes.alpha_y_deg.n=11"});
  // Every sun vector recorded 5 times with independent noise.
  Recording rec;
  for (int rep = 0; rep < 5; ++rep) {
    Scenario s = nominal;
    s.seed = 100 + rep;
    const Recording one = Record(s);
    rec.sun.insert(rec.sun.end(), one.sun.begin(), one.sun.end());
    rec.signals.insert(rec.signals.end(), one.signals.begin(), one.signals.end());
  }
  const Diagnosis d = Diagnose(nominal, rec, {});
  EXPECT_NE(d.noise_method.find("repeated"), std::string::npos) << d.noise_method;
  const double expect = std::sqrt(4e-6 + std::pow(3.3 / 4095, 2) / 12);
  EXPECT_NEAR(d.noise_sigma_V, expect, 0.1 * expect);
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
}

TEST(Diagnosis, ReportIsIdenticalForOneAndTwoThreads) {
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", {"attitudes.alpha_x_deg.n=21", "attitudes.alpha_y_deg.n=21"});
  const Recording rec = Record(ConcealEffects(nominal, {"gain_mismatch"}));
  DiagnosisOptions one, two;
  one.threads = 1;
  two.threads = 2;
  EXPECT_EQ(DiagnosisJson(Diagnose(nominal, rec, one)), DiagnosisJson(Diagnose(nominal, rec, two)));
}

// The three recordings made outside quadsun (tests/data/recordings/README.md).
TEST(Diagnosis, OutsideRecordingNullReportsNothing) {
  const std::string dir = kData + "dev_null/";
  const Diagnosis d = Diagnose(LoadScenario(dir + "nominal.toml"),
                               ReadRecording(dir + "recording.csv", {.skip_nan_rows = true}), {});
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
  EXPECT_NEAR(d.noise_sigma_V, 0.002, 0.0002) << d.noise_method;
}

TEST(Diagnosis, OutsideRecordingOffsetFindsTheDetectorOffset) {
  const std::string dir = kData + "dev_offset/";
  const Diagnosis d = Diagnose(LoadScenario(dir + "nominal.toml"),
                               ReadRecording(dir + "recording.csv", {.skip_nan_rows = true}), {});
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "detector_offset");
  ExpectRecovered(d.effects[0], LoadScenario(dir + "truth.toml"));
  ExpectNoiseLevel(d);
  // The nominal calibration's angles are off by the offset; the fitted model predicts that.
  ASSERT_TRUE(d.accuracy.computed);
  EXPECT_GT(d.accuracy.recording_nominal, 3 * d.accuracy.nominal_predicted);
  EXPECT_NEAR(d.accuracy.fitted_predicted, d.accuracy.recording_nominal,
              0.1 * d.accuracy.recording_nominal);
}

// When the noise is re-estimated after the fit and the selection runs again, the model-choice
// spread counts only the fits of that last selection: it equals a one-pass run given the same
// noise (dev_offset: 2.25 mV from the baseline's second differences, 1.98 mV from the final
// model's). A restore that kept the first selection's fits, made under the other noise, counted
// them too.
TEST(Diagnosis, ModelSpreadCountsOnlyTheFitsOfTheFinalSelection) {
  const std::string dir = kData + "dev_offset/";
  const Scenario nominal = LoadScenario(dir + "nominal.toml");
  const Recording rec = ReadRecording(dir + "recording.csv", {.skip_nan_rows = true});
  const Diagnosis twice = Diagnose(nominal, rec, {});
  ASSERT_NE(twice.noise_method.find("re-estimated"), std::string::npos) << twice.noise_method;
  const double lsb =
      nominal.sensor.electronics.adc.enabled ? nominal.sensor.electronics.adc.Lsb_V() : 0.0;
  DiagnosisOptions given;
  given.noise_sigma_V = std::sqrt(twice.noise_sigma_V * twice.noise_sigma_V - lsb * lsb / 12);
  const Diagnosis once = Diagnose(nominal, rec, given);
  ASSERT_EQ(once.effects.size(), twice.effects.size()) << once.verdict;
  for (size_t i = 0; i < once.effects.size(); ++i)
    for (size_t j = 0; j < once.effects[i].params.size(); ++j) {
      const FittedParameter &a = once.effects[i].params[j], &b = twice.effects[i].params[j];
      EXPECT_EQ(b.variants, a.variants) << b.key;
      EXPECT_NEAR(b.model_spread, a.model_spread, 1e-6 * std::abs(a.value) + 1e-12) << b.key;
    }
}

// The selection state copies whole: every member (the fitted variants among them), its problem
// pointed at the copy's own data.
TEST(Diagnosis, SelectionStateCopiesWholeAndPointsItsProblemAtItsOwnData) {
  diagnosis::State a;
  a.p.d = &a.d;
  a.d.sigma = 0.002;
  a.variants.push_back({1.5, {"sensor.height_mm"}, {3.2}});
  const diagnosis::State b = a;
  EXPECT_EQ(b.p.d, &b.d);
  EXPECT_EQ(b.d.sigma, 0.002);
  ASSERT_EQ(b.variants.size(), 1u);
  EXPECT_EQ(b.variants[0].v[0], 3.2);
  diagnosis::State c;
  c.variants.push_back({}), c.variants.push_back({});
  c = b;
  EXPECT_EQ(c.p.d, &c.d);
  EXPECT_EQ(c.variants.size(), 1u);
}

TEST(Diagnosis, OutsideRecordingSaturationFindsSaturationAndCrosstalk) {
  const std::string dir = kData + "dev_saturation/";
  const Diagnosis d = Diagnose(LoadScenario(dir + "nominal.toml"),
                               ReadRecording(dir + "recording.csv", {.skip_nan_rows = true}), {});
  ExpectSaturationThenCrosstalk(d, dir);
  ExpectNoiseLevel(d);
}

TEST(Diagnosis, FittedScenarioIsReadBackAndReproducesTheFit) {
  const std::string dir = kData + "dev_offset/";
  const Diagnosis d = Diagnose(LoadScenario(dir + "nominal.toml"),
                               ReadRecording(dir + "recording.csv", {.skip_nan_rows = true}), {});
  const std::string path =
      (std::filesystem::temp_directory_path() / "quadsun_diagnosis_fitted.toml").string();
  std::ofstream(path) << ScenarioToToml(d.fitted);
  const Scenario back = LoadScenario(path);
  EXPECT_TRUE(back.sensor.optics.detector_offset.enabled);
  EXPECT_DOUBLE_EQ(back.sensor.optics.detector_offset.dx_mm, d.effects[0].params[0].value);
  EXPECT_EQ(GenerateAttitudes(back.attitudes).Size(), d.samples_used);
}

TEST(Diagnosis, NaNRowsAreSkippedAndCounted) {
  const std::string src = kData + "dev_null/recording.csv";
  const std::string path =
      (std::filesystem::temp_directory_path() / "quadsun_diagnosis_nan.csv").string();
  std::ifstream in(src);
  std::ofstream out(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (n == 10 || n == 20) line = line.substr(0, line.rfind(',')) + ",NaN";
    if (n == 30) line = line.substr(0, line.rfind(',')) + ",";
    out << line << "\n";
    ++n;
  }
  out.close();
  const Recording rec = ReadRecording(path, {.skip_nan_rows = true});
  EXPECT_EQ(rec.skipped.size(), 3u);
  const Diagnosis d = Diagnose(LoadScenario(kData + "dev_null/nominal.toml"), rec, {});
  EXPECT_EQ(d.samples_skipped, 3u);
  EXPECT_EQ(d.samples_used + 3, d.samples_total);
  EXPECT_NE(DiagnosisJson(d).find("\"skipped\": 3"), std::string::npos);
  // Without skipping, the same file is an error naming line and column.
  try {
    ReadRecording(path, {.skip_nan_rows = false});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":11: column 'D'"), std::string::npos) << e.what();
  }
}

TEST(Diagnosis, UnusableRecordingsAreRefusedWithAReason) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Recording rec = Record(nominal);
  Recording dark = rec;
  for (auto& s : dark.signals) s = {0, 0, 0, 0};
  auto message = [&](const Recording& r, DiagnosisOptions o = {}) {
    try {
      Diagnose(nominal, r, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dark).find("dark"), std::string::npos);
  Recording sat = rec;
  for (auto& s : sat.signals) s = {1.7, 0.3, 0.2, 0.1};
  EXPECT_NE(message(sat).find("saturated throughout"), std::string::npos);
  Recording few = rec;
  few.sun.resize(5);
  few.signals.resize(5);
  EXPECT_NE(message(few).find("at least"), std::string::npos) << message(few);
  Scenario quiet = nominal;
  quiet.sensor.electronics.noise.enabled = false;
  DiagnosisOptions tl;
  tl.truthless = true;
  try {
    Diagnose(quiet, rec, tl);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--noise"), std::string::npos) << e.what();
  }
  DiagnosisOptions unknown;
  unknown.library = {"warp_drive"};
  EXPECT_NE(message(rec, unknown).find("warp_drive"), std::string::npos);
}

// A PSD's resistance length scales its position output as the height does (x = ratio L / 2, the
// spot at h tan(alpha)): while the spot is inside the area only h / L is identifiable, and the
// diagnosis says so instead of naming either alone.
TEST(Diagnosis, APsdResistanceLengthIsAmbiguousWithTheHeight) {
  const Scenario nominal = LoadScenario(kScen + "psd_grid.toml");
  const Scenario truth = ConcealEffects(nominal, {"psd_resistance_length"});
  const Diagnosis d = Diagnose(nominal, Record(truth), DiagnosisOptions{});
  std::printf("%s\n", d.verdict.c_str());
  ASSERT_EQ(d.effects.size(), 1u) << d.verdict;
  const AddedEffect& e = d.effects[0];
  ASSERT_TRUE(e.name == "height" || e.name == "psd_resistance_length") << d.verdict;
  const std::string other = e.name == "height" ? "psd_resistance_length" : "height";
  EXPECT_NE(std::find(e.ambiguous_with.begin(), e.ambiguous_with.end(), other),
            e.ambiguous_with.end())
      << d.verdict;
  // The ratio comes back: h / L of the fitted model equals the truth's.
  const double h = d.fitted.sensor.optics.pinhole.height_mm;
  const double L = d.fitted.sensor.detector.psd.resistance_length_mm;
  const double h_true = truth.sensor.optics.pinhole.height_mm;
  const double L_true = truth.sensor.detector.psd.resistance_length_mm;
  EXPECT_NEAR(h / L, h_true / L_true, 1e-3 * h_true / L_true);
  EXPECT_TRUE(d.explained) << d.verdict;
}

// A quadrant nominal on a PSD's recording: the detector family is named in the verdict's first
// sentence with the fitted resistance length; under a PSD nominal the family row is not tried.
TEST(Diagnosis, AQuadrantNominalOnAPsdRecordingNamesTheDetectorFamily) {
  const Scenario nominal = LoadScenario(kScen + "grid.toml");
  Scenario truth = ConcealEffects(nominal, {"detector_family"});
  // Not the row's planted type: a tetra-lateral PSD, whose outputs are a duo-lateral's at half
  // the level (G absorbs it), so the two are one alternative.
  truth.sensor.detector.family = DetectorFamily::kPsdTetraLateral;
  const Diagnosis d = Diagnose(nominal, Record(truth), DiagnosisOptions{});
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "detector_family");
  EXPECT_EQ(
      d.effects[0].setting.rfind("sensor.detector = \"psd_duolateral\" or \"psd_tetralateral\"", 0),
      0u)
      << d.effects[0].setting;
  EXPECT_EQ(d.verdict.rfind("The recording follows a duo- or tetra-lateral PSD (L = 3.37", 0), 0u)
      << d.verdict;
  EXPECT_NE(d.verdict.find("not a quadrant photodiode"), std::string::npos);
  EXPECT_EQ(d.fitted.sensor.detector.family, DetectorFamily::kPsdDuoLateral);
  EXPECT_TRUE(d.explained) << d.verdict;
  const Scenario psd = LoadScenario(kScen + "psd_grid.toml");
  const Diagnosis p = Diagnose(psd, Record(psd), DiagnosisOptions{});
  bool listed = false;
  for (const auto& [name, why] : p.not_tried)
    listed |=
        name == "detector_family" && why.find("alternatives of a quadrant") != std::string::npos;
  EXPECT_TRUE(listed);
  EXPECT_TRUE(p.effects.empty()) << p.verdict;
}

// The reverse: a PSD nominal on a quadrant photodiode's recording (of the PSD's 3 mm outline, the
// nominal's gap) names the quadrant; a duo-lateral PSD's recording under the pin-cushion nominal
// names the lateral type.
TEST(Diagnosis, APsdNominalOnAQuadrantRecordingNamesTheQuadrant) {
  const Scenario nominal = LoadScenario(kScen + "psd_grid.toml");
  Scenario quadrant = nominal;
  quadrant.sensor.detector.family = DetectorFamily::kQuadrant;
  quadrant.sensor.layout.element_size_mm = 0.5 * (3.0 - quadrant.sensor.layout.gap_mm);
  const Diagnosis d = Diagnose(nominal, Record(quadrant), DiagnosisOptions{});
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "detector_family_of_psd");
  EXPECT_EQ(d.effects[0].setting, "sensor.detector = \"quadrant\"");
  EXPECT_EQ(
      d.verdict.rfind("The recording follows a quadrant photodiode, not a pin-cushion PSD.", 0), 0u)
      << d.verdict;
  EXPECT_EQ(d.fitted.sensor.detector.family, DetectorFamily::kQuadrant);
  EXPECT_TRUE(d.explained) << d.verdict;
  Scenario lateral = nominal;
  lateral.sensor.detector.family = DetectorFamily::kPsdDuoLateral;
  const Diagnosis l = Diagnose(nominal, Record(lateral), DiagnosisOptions{});
  ASSERT_FALSE(l.effects.empty()) << l.verdict;
  EXPECT_EQ(l.effects[0].setting.rfind("sensor.detector = \"psd_duolateral\" or", 0), 0u)
      << l.verdict;
  EXPECT_EQ(l.verdict.rfind(
                "The recording follows a duo- or tetra-lateral PSD, not a pin-cushion PSD.", 0),
            0u)
      << l.verdict;
}

}  // namespace
}  // namespace quadsun
