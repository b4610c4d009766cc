#include "sim/calibration/calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>

#include "sim/calibration/errormap.h"
#include "sim/io/errors.h"
#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"
#include "sim/pipeline/sweep_output.h"
#include "sim/studies/reproduce.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";
namespace fs = std::filesystem;

CalibrationSet Simulate(const Scenario& sc, uint64_t seed) {
  CalibrationSet c = SimulateCalibrationSet(sc, seed, 2);
  c.source = "test";
  return c;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Calibration, EveryAlgorithmReachesItsAccuracyOnTheDefaultSensor) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const CalibrationSet cal_set = Simulate(sc, sc.seed + 1), eval = Simulate(sc, sc.seed);
  // Bounds: the polynomial method's error over the fine FOV is ~0.1 deg (docs/reproduction.md);
  // a method regressing beyond 0.2 deg mean is broken.
  for (Algorithm a : {Algorithm::kPoly, Algorithm::kPolyGap, Algorithm::kPoly2D, Algorithm::kLut}) {
    CalibrationOptions o;
    o.algorithm = a;
    const Calibration cal = Calibrate(cal_set, Design::Of(sc.sensor), o);
    size_t used = 0;
    const double err = MeanAngleError_deg(cal, eval, &used);
    EXPECT_LT(err, 0.2) << AlgorithmName(a);
    EXPECT_GT(used, 800u) << AlgorithmName(a);
    if (a == Algorithm::kPolyGap) {  // the simulated gaps are exact
      EXPECT_NEAR(cal.k_G, 1.0, 0.1);
    }
  }
}

TEST(Calibration, FileRoundTripsAndRejectsAnotherDesign) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  CalibrationOptions o;
  o.algorithm = Algorithm::kPolyGap;
  const Calibration cal = Calibrate(Simulate(sc, 3), Design::Of(sc.sensor), o);
  const std::string path = (fs::temp_directory_path() / "quadsun_cal_test.toml").string();
  std::ofstream(path) << CalibrationToToml(cal);
  const Calibration back = ReadCalibration(path);
  EXPECT_EQ(back.poly.coeffs, cal.poly.coeffs);
  EXPECT_EQ(back.k_G, cal.k_G);
  EXPECT_EQ(CalibrationToToml(back), CalibrationToToml(cal));
  EXPECT_EQ(ErrorOf([&] { CheckDesign(back, Design::Of(sc.sensor), path); }), "");
  Design other = Design::Of(sc.sensor);
  other.height_mm = 6.76;
  EXPECT_EQ(
      ErrorOf([&] { CheckDesign(back, other, path); }),
      path +
          ":9: calibration made for another sensor design: height_mm 3.16 vs scenario 6.76");  // line
                                                                                               // of
  // [design]
  // height_mm
}

TEST(Calibration, BadSetsGetOneLineReasons) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Design d = Design::Of(sc.sensor);
  CalibrationSet dark;
  dark.source = "dark.csv";
  dark.sun.assign(50, Eigen::Vector3d::UnitZ());
  dark.signals.assign(50, Channels{0, 0, 0, 0});
  EXPECT_EQ(ErrorOf([&] { Calibrate(dark, d, {}); }),
            "dark.csv: all samples are dark (no positive signal)");
  CalibrationSet few =
      Simulate(LoadScenario(kScenarios + "horyu4.toml",
                            {"attitudes.alpha_x_deg.n=3", "attitudes.alpha_y_deg.n=3"}),
               1);
  few.source = "few";
  EXPECT_NE(ErrorOf([&] { Calibrate(few, d, {}); }).find("too few calibration points"),
            std::string::npos);
  CalibrationSet nan = Simulate(sc, 1);
  nan.source = "nan";
  nan.signals[7][2] = NAN;
  EXPECT_EQ(ErrorOf([&] { Calibrate(nan, d, {}); }), "nan: sample 7 has a non-finite signal");
  CalibrationSet small =
      Simulate(LoadScenario(kScenarios + "horyu4.toml",
                            {"attitudes.alpha_x_deg.min=-5", "attitudes.alpha_x_deg.max=5",
                             "attitudes.alpha_x_deg.n=11", "attitudes.alpha_y_deg.min=0",
                             "attitudes.alpha_y_deg.max=0", "attitudes.alpha_y_deg.n=1"}),
               1);
  small.source = "small";
  CalibrationOptions high;
  high.order = 21;
  EXPECT_NE(ErrorOf([&] { Calibrate(small, d, high); }).find("cannot support"), std::string::npos);
  CalibrationOptions lut;
  lut.algorithm = Algorithm::kLut;
  CalibrationSet scattered = Simulate(sc, 1);
  scattered.sun.pop_back();
  scattered.signals.pop_back();
  scattered.source = "scattered";
  EXPECT_NE(
      ErrorOf([&] { Calibrate(scattered, d, lut); }).find("needs a rectilinear calibration grid"),
      std::string::npos);
}

TEST(Calibration, CompensationCalibratedOnSaturatedDataRecoversAccuracy) {
  const std::vector<std::string> sat = {"effects.saturation.enabled=true",
                                        "effects.saturation.U_sat_V=1.2",
                                        "effects.saturation.crosstalk_k=0.1"};
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml", sat);
  const Scenario clean = LoadScenario(kScenarios + "horyu4.toml");
  const Calibration unsat = Calibrate(Simulate(clean, 11), Design::Of(sc.sensor), {});
  CalibrationOptions o;
  o.compensate = true;
  o.gap_aware_sum = true;
  const Calibration comp = Calibrate(Simulate(sc, 11), Design::Of(sc.sensor), o);
  EXPECT_NEAR(comp.compensation.U_sat_V, 1.2,
              0.02);  // the detection level sits just below the plateau
  EXPECT_NEAR(comp.compensation.U_full_V, 2.0, 0.01);
  const ErrorMap direct = ComputeErrorMap(sc, unsat, 5, 0.3, 2),
                 fixed = ComputeErrorMap(sc, comp, 5, 0.3, 2);
  // Saturated signals processed directly (fine FOV as the calibration sees it): the worst points
  // are several times the unsaturated 0.29 deg; compensation brings max and mean back.
  EXPECT_GT(direct.fine_stats.max, 0.7);
  EXPECT_LT(fixed.fine_stats.max, 0.6);
  EXPECT_LT(fixed.fine_stats.mean, 0.12);
  EXPECT_LT(fixed.fine_stats.mean, 0.7 * direct.fine_stats.mean);
}

TEST(ErrorStats, NearestRankPercentilesAndMoments) {
  std::vector<double> e;
  for (int i = 1; i <= 1000; ++i) e.push_back(i * 0.001);
  const ErrorStats s = ComputeStats(e, 3);
  EXPECT_NEAR(s.mean, 0.5005, 1e-12);
  EXPECT_DOUBLE_EQ(s.max, 1.0);
  EXPECT_DOUBLE_EQ(s.p95, 0.95);
  EXPECT_DOUBLE_EQ(s.p997, 0.997);
  EXPECT_NEAR(s.rms, std::sqrt(1000.0 * 1001 * 2001 / 6) * 0.001 / std::sqrt(1000.0), 1e-12);
  EXPECT_EQ(s.failed, 3u);
  EXPECT_EQ(ComputeStats({}, 0).n, 0u);
}

TEST(ErrorMap, FovAtAccuracyIsTheLargestCleanDisc) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Calibration cal = Calibrate(Simulate(sc, sc.seed + 1), Design::Of(sc.sensor), {});
  const ErrorMap m = ComputeErrorMap(sc, cal, 5.0, 0.15, 2);
  // Every point inside the radius has an angle under the threshold; some point just outside does
  // not.
  double nearest_bad = INFINITY;
  for (size_t k = 0; k < m.set.Size(); ++k) {
    const double th = std::acos(m.set.sun[k].z()) * 180 / std::numbers::pi;
    const bool bad = std::isnan(m.error_deg[k]) || m.error_deg[k] >= 0.15;
    if (th < m.fov_at_accuracy_deg) {
      EXPECT_FALSE(bad) << k;
    }
    if (bad) nearest_bad = std::min(nearest_bad, th);
  }
  EXPECT_DOUBLE_EQ(nearest_bad, m.fov_at_accuracy_deg);
  EXPECT_GT(m.fov_at_accuracy_deg, 2.0);
}

TEST(Reproduce, ReplacesOnlyTheGeneratedSection) {
  const std::string p = (fs::temp_directory_path() / "quadsun_repro.md").string();
  std::ofstream(p) << "# head\n<!-- BEGIN GENERATED -->\nold\n<!-- END GENERATED -->\ntail\n";
  ReplaceGeneratedSection(p, "new table\n");
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(),
            "# head\n<!-- BEGIN GENERATED -->\nnew table\n<!-- END GENERATED -->\ntail\n");
  std::ofstream(p) << "no markers\n";
  EXPECT_NE(ErrorOf([&] { ReplaceGeneratedSection(p, "x"); }).find("missing the markers"),
            std::string::npos);
}

TEST(ChannelMap, ParsesAndRejects) {
  const ChannelMap m = ParseChannelMap("A=V4,B=V2,C=V3,D=V1");
  EXPECT_EQ(m.columns[0], "V4");
  EXPECT_EQ(m.columns[3], "V1");
  EXPECT_NE(ErrorOf([] { ParseChannelMap("A=V4,B=V2,C=V3"); }).find("channel D missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseChannelMap("A=V4,A=V2,C=V3,D=V1"); }).find("given twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseChannelMap("X=V4"); }).find("expected A=<column>"),
            std::string::npos);
}

TEST(Recording, ChannelMapAndPolarity) {
  const std::string p = (fs::temp_directory_path() / "quadsun_chmap.csv").string();
  std::ofstream(p) << "sun_x,sun_y,sun_z,V1,V2,V3,V4\n0,0,1,0.1,0.2,0.3,0.4\n";
  ChannelMap m = ParseChannelMap("A=V4,B=V2,C=V3,D=V1");
  m.invert = true;
  m.reference_V = 3.3;
  const Recording r = ReadRecordingCsv(p, {.map = m});
  EXPECT_DOUBLE_EQ(r.signals[0][0], 3.3 - 0.4);
  EXPECT_DOUBLE_EQ(r.signals[0][3], 3.3 - 0.1);
}

TEST(Recording, Hdf5ReaderReadsSimulateOutputAndRejectsTruncatedFiles) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=7", "attitudes.alpha_y_deg.n=5"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 1);
  const std::string p = (fs::temp_directory_path() / "quadsun_rec_sim.h5").string();
  WriteHdf5(p, sc, set, r);
  const Recording rec = ReadRecording(p);
  ASSERT_EQ(rec.sun.size(), 35u);
  for (size_t k = 0; k < 35; ++k) {
    EXPECT_EQ(rec.sun[k], set.sun[k]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(rec.signals[k][i], r.signals_V[k * 4 + i]);
  }
  const std::string t = (fs::temp_directory_path() / "quadsun_rec_trunc.h5").string();
  {
    std::ifstream in(p, std::ios::binary);
    std::string head(2000, '\0');
    in.read(head.data(), 2000);
    std::ofstream(t, std::ios::binary) << head;
  }
  EXPECT_NE(ErrorOf([&] { ReadRecording(t); }).find(t + ": cannot read HDF5"), std::string::npos);
  const std::string garbage = (fs::temp_directory_path() / "quadsun_rec_garbage.h5").string();
  std::ofstream(garbage) << "not hdf5 at all";
  EXPECT_EQ(ErrorOf([&] { ReadRecording(garbage); }), garbage + ": not an HDF5 file");
}

}  // namespace
}  // namespace quadsun
