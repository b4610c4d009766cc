// A calibration applied to a recording (quadsun process) and the calibration's real-data checks:
// repeats in the LUT, the warning for odd polynomials on offset ratios, a constant on its bound.
#include "sim/calibration/process_recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/io/errors.h"
#include "sim/io/format.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";

Recording Record(const Scenario& sc, uint64_t seed) {
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  return AsRecording(set, RunSweep(sc.sensor, set, seed, 2, false), "test");
}

CalibrationSet AsSet(const Recording& r) { return {r.sun, r.signals, "test"}; }

Calibration Fit(const Scenario& sc, const CalibrationSet& set, Algorithm a) {
  CalibrationOptions o;
  o.algorithm = a;
  return Calibrate(set, Design::Of(sc.sensor), o);
}

// errormap simulates and scores; process scores a recording. On the recording of the same
// simulation (same seed) both must give the same error at every point, bit for bit, and the same
// statistics within the radius (the fine FOV differs by definition: ideal vs recorded signals).
TEST(ProcessRecording, EqualsTheErrorMapOnTheRecordingOfTheSameSimulation) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Calibration cal = Fit(sc, AsSet(Record(sc, sc.seed + 1)), Algorithm::kPolyGap);
  const ErrorMap m = ComputeErrorMap(sc, cal, 5.0, 0.1, 2);
  const Recording rec = Record(sc, sc.seed);
  const ProcessedRecording p = ProcessRecording(cal, rec, 5.0, 0.1, 2);
  ASSERT_EQ(p.error_deg.size(), m.set.Size());
  size_t with_angle = 0;
  for (size_t k = 0; k < p.error_deg.size(); ++k) {
    if (std::isnan(m.error_deg[k])) {
      EXPECT_TRUE(std::isnan(p.error_deg[k])) << k;
      continue;
    }
    ++with_angle;
    EXPECT_EQ(p.error_deg[k], m.error_deg[k]) << k;
    EXPECT_EQ(p.estimates[k].flags, m.est_flags[k]) << k;
  }
  EXPECT_GT(with_angle, 800u);
  EXPECT_EQ(p.radius_stats.n, m.radius_stats.n);
  EXPECT_EQ(p.radius_stats.failed, m.radius_stats.failed);
  EXPECT_EQ(p.radius_stats.mean, m.radius_stats.mean);
  EXPECT_EQ(p.radius_stats.p997, m.radius_stats.p997);
  EXPECT_EQ(p.fov_at_accuracy_deg, m.fov_at_accuracy_deg);
  // Independent of the thread count.
  const ProcessedRecording p1 = ProcessRecording(cal, rec, 5.0, 0.1, 1);
  for (size_t k = 0; k < p.error_deg.size(); ++k)
    if (!std::isnan(p.error_deg[k])) {
      ASSERT_EQ(p1.error_deg[k], p.error_deg[k]);
    }
}

TEST(ProcessRecording, WithoutTruthGivesAnglesAndNoStatistics) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Calibration cal = Fit(sc, AsSet(Record(sc, sc.seed + 1)), Algorithm::kPoly);
  Recording rec = Record(sc, sc.seed);
  rec.has_sun = false;
  const ProcessedRecording p = ProcessRecording(cal, rec, 5.0, 0.1, 2);
  size_t valid = 0;
  for (size_t k = 0; k < p.estimates.size(); ++k) {
    valid += p.estimates[k].valid;
    EXPECT_TRUE(std::isnan(p.error_deg[k]));
  }
  EXPECT_GT(valid, 800u);
  EXPECT_FALSE(p.has_truth);
  EXPECT_EQ(p.fine_stats.n, 0u);
}

// A turntable dwells on each direction: the LUT of a set repeated three times is the LUT of the
// set (the mean of three equal ratios), and with noise differing per repeat it is their mean.
TEST(Calibration, LutAveragesRepeatedSamplesAtANode) {
  Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Recording a = Record(sc, 1), b = Record(sc, 2), c = Record(sc, 3);
  CalibrationSet triple = AsSet(a), same = AsSet(a);
  for (const Recording* r : {&b, &c}) {
    triple.sun.insert(triple.sun.end(), r->sun.begin(), r->sun.end());
    triple.signals.insert(triple.signals.end(), r->signals.begin(), r->signals.end());
    same.sun.insert(same.sun.end(), a.sun.begin(), a.sun.end());
    same.signals.insert(same.signals.end(), a.signals.begin(), a.signals.end());
  }
  const Calibration single = Fit(sc, AsSet(a), Algorithm::kLut);
  const Calibration thrice = Fit(sc, same, Algorithm::kLut);
  const Calibration mean = Fit(sc, triple, Algorithm::kLut);
  ASSERT_EQ(thrice.lut.rx.size(), single.lut.rx.size());
  for (size_t node = 0; node < single.lut.rx.size(); ++node)
    EXPECT_NEAR(thrice.lut.rx[node], single.lut.rx[node], 1e-15);
  const size_t nx = single.lut.xs.size();
  auto at = [](const std::vector<double>& u, double v) {
    return static_cast<size_t>(std::lower_bound(u.begin(), u.end(), v - 1e-9) - u.begin());
  };
  size_t checked = 0;
  for (size_t k = 0; k < a.sun.size(); ++k) {
    const double h = sc.sensor.optics.pinhole.height_mm;
    const size_t node = at(single.lut.ys, -h * a.sun[k].y() / a.sun[k].z()) * nx +
                        at(single.lut.xs, -h * a.sun[k].x() / a.sun[k].z());
    const Ratios qa = ComputeRatios(a.signals[k]), qb = ComputeRatios(b.signals[k]),
                 qc = ComputeRatios(c.signals[k]);
    if (!(qa.valid && qb.valid && qc.valid)) continue;
    EXPECT_NEAR(mean.lut.rx[node], (qa.x0 + qb.x0 + qc.x0) / 3, 1e-15) << node % nx;
    EXPECT_NEAR(mean.lut.ry[node], (qa.y0 + qb.y0 + qc.y0) / 3, 1e-15) << node / nx;
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
}

bool Warns(const Calibration& c, const std::string& what) {
  for (const auto& w : c.warnings)
    if (w.find(what) != std::string::npos) return true;
  return false;
}

// The odd polynomials cannot fit ratios offset at the centre; calibrate says so and names poly2d
// — and says nothing on the nominal sensor.
TEST(Calibration, OddPolynomialOnOffsetRatiosWarnsAndNamesPoly2dOnlyThen) {
  Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  for (Algorithm a : {Algorithm::kPoly, Algorithm::kPolyGap}) {
    const Calibration nominal = Fit(sc, AsSet(Record(sc, 5)), a);
    EXPECT_TRUE(nominal.warnings.empty()) << AlgorithmName(a) << ": " << nominal.warnings.front();
  }
  const Scenario off =
      LoadScenario(kScenarios + "horyu4.toml",
                   {"effects.detector_offset.enabled=true", "effects.detector_offset.dx_mm=0.02"});
  const CalibrationSet set = AsSet(Record(off, 5));
  for (Algorithm a : {Algorithm::kPoly, Algorithm::kPolyGap}) {
    const Calibration cal = Fit(sc, set, a);
    EXPECT_TRUE(Warns(cal, "offset at the centre")) << AlgorithmName(a);
    EXPECT_TRUE(Warns(cal, "use --algorithm poly2d")) << AlgorithmName(a);
  }
  // ... and poly2d, which has the constant, fits it (no warning, far smaller residual).
  const Calibration p2 = Fit(sc, set, Algorithm::kPoly2D), p1 = Fit(sc, set, Algorithm::kPoly);
  EXPECT_TRUE(p2.warnings.empty());
  EXPECT_LT(p2.fit.rms_mm, 0.5 * p1.fit.rms_mm);
}

// A gap coefficient driven to the edge of its search range (a design gap far below the real one)
// is a warning, kept in the calibration file.
TEST(Calibration, ConstantOnItsSearchBoundIsAWarningInTheFile) {
  Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const CalibrationSet set = AsSet(Record(sc, 5));
  Scenario wrong = sc;
  wrong.sensor.layout.gap_mm = 0.02;  // the die has 0.1 mm
  const Calibration cal = Fit(wrong, set, Algorithm::kPolyGap);
  ASSERT_TRUE(Warns(cal, "ended on its search bound [0.25, 8]")) << cal.k_G;
  EXPECT_FALSE(Warns(Fit(sc, set, Algorithm::kPolyGap), "search bound"));
  const std::string path = ::testing::TempDir() + "bound_" + std::to_string(getpid()) + ".toml";
  { std::ofstream(path) << CalibrationToToml(cal); }
  EXPECT_EQ(ReadCalibration(path).warnings, cal.warnings);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace quadsun

namespace quadsun {
namespace {

// A recording's sun vectors carry its text precision: rounded to 9 digits, one grid line's spot
// positions differ by nanometres and must still be one line; scattered directions are no grid.
TEST(Calibration, LutGroupsRoundedGridPositionsAndRefusesScatteredOnes) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  CalibrationSet rounded = AsSet(Record(sc, 5)), scattered = rounded;
  for (auto& s : rounded.sun) {
    for (int i = 0; i < 3; ++i) s[i] = std::stod(FormatSignificant(s[i], 9));
  }
  const Calibration cal = Fit(sc, rounded, Algorithm::kLut);
  EXPECT_EQ(cal.lut.xs.size(), 61u);
  EXPECT_EQ(cal.lut.ys.size(), 61u);
  for (size_t k = 0; k < scattered.sun.size(); ++k)  // a deterministic jitter of ~0.05 deg
    scattered.sun[k] =
        (scattered.sun[k] + Eigen::Vector3d(1e-3 * std::sin(k * 1.7), 0, 0)).normalized();
  try {
    Fit(sc, scattered, Algorithm::kLut);
    ADD_FAILURE() << "a scattered set made a LUT";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not fall on grid lines"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("use poly2d"), std::string::npos);
  }
}

}  // namespace
}  // namespace quadsun

namespace quadsun {
namespace {

// Inverted outputs fit (ratios still move with the spot) but anti-correlate with the light the
// design lets through: calibrate says so; read with the inversion undone it does not.
TEST(Calibration, InvertedOutputsAreAWarningAndTheirInversionSilencesIt) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml");
  const Scenario inv = LoadScenario(
      kScenarios + "horyu4.toml",
      {"effects.inverted_output.enabled=true", "effects.inverted_output.reference_V=2.5"});
  CalibrationSet raw = AsSet(Record(inv, 5));
  EXPECT_TRUE(Warns(Fit(sc, raw, Algorithm::kPoly2D), "the outputs look inverted"));
  for (auto& s : raw.signals)
    for (double& v : s) v = 2.5 - v;
  const Calibration undone = Fit(sc, raw, Algorithm::kPoly2D);
  EXPECT_TRUE(undone.warnings.empty()) << undone.warnings.front();
  EXPECT_TRUE(Fit(sc, AsSet(Record(sc, 5)), Algorithm::kPoly2D).warnings.empty());
}

}  // namespace
}  // namespace quadsun

namespace quadsun {
namespace {

std::string Warning(const Calibration& c, const std::string& what) {
  for (const auto& w : c.warnings)
    if (w.find(what) != std::string::npos) return w;
  return "";
}

// The polarity check is decided by signs at significance, not by a correlation's size: on a
// restricted field (a user calibrating |alpha| <= 3 deg, where the design's light varies little)
// an inverted sensor that is not the design (die offset, unequal gains) is still named, with the
// field it was judged on; the same sensor uninverted, on every field, and a sensor whose pinhole is
// twice the design's (its sum falls where the design's rises) are not; on +-1 deg, where the sum
// cannot decide, the warning names both readings of ratios that move against the spot.
TEST(Calibration, PolarityIsDecidedOnARestrictedFieldAndNotByADesignMismatch) {
  const Scenario design = LoadScenario(kScenarios + "horyu4.toml");
  const std::vector<std::string> sensor = {
      "effects.detector_offset.enabled=true", "effects.detector_offset.dx_mm=0.025",
      "effects.detector_offset.dy_mm=-0.015", "effects.gain_mismatch.enabled=true",
      "effects.gain_mismatch.gains=[1.03, 0.98, 1.0, 0.96]"};
  auto field = [&](double lim, int n, std::vector<std::string> sets) {
    sets.push_back("attitudes.alpha_x_deg={min=" + std::to_string(-lim) +
                   ", max=" + std::to_string(lim) + ", n=" + std::to_string(n) + "}");
    sets.push_back("attitudes.alpha_y_deg={min=" + std::to_string(-lim) +
                   ", max=" + std::to_string(lim) + ", n=" + std::to_string(n) + "}");
    return LoadScenario(kScenarios + "horyu4.toml", sets);
  };
  std::vector<std::string> inverted = sensor;
  inverted.push_back("effects.inverted_output.enabled=true");
  inverted.push_back("effects.inverted_output.reference_V=2.5");
  for (uint64_t seed : {3u, 4u}) {
    const std::string w =
        Warning(Fit(design, AsSet(Record(field(3, 31, inverted), seed)), Algorithm::kPoly2D),
                "the outputs look inverted");
    EXPECT_NE(w.find("alpha_x -3..3 deg, alpha_y -3..3 deg"), std::string::npos) << w;
  }
  for (double lim : {1.0, 3.0, 5.0, 15.0})
    for (Algorithm a : {Algorithm::kPoly, Algorithm::kPoly2D}) {
      const Calibration c = Fit(design, AsSet(Record(field(lim, 31, sensor), 7)), a);
      EXPECT_EQ(Warning(c, "inverted"), "") << lim;
    }
  const Calibration wide =
      Fit(design, AsSet(Record(field(15, 61, {"sensor.pinhole_diameter_mm=2.0"}), 7)),
          Algorithm::kPoly2D);
  EXPECT_EQ(Warning(wide, "inverted"), "");
  const std::string narrow =
      Warning(Fit(design, AsSet(Record(field(1, 21, inverted), 3)), Algorithm::kPoly2D),
              "the ratios move against the spot");
  EXPECT_NE(narrow.find("or the detector is turned 180 deg"), std::string::npos) << narrow;
}

// A calibration that leaves many of its own training samples without an angle says so: a
// recording of a sensor with a 0.6 mm pinhole calibrated with poly_gap on the 1 mm design.
TEST(Calibration, TrainingSamplesWithoutAnAngleAreAWarningWithTheCount) {
  const Scenario design = LoadScenario(kScenarios + "horyu4.toml");
  const Scenario small =
      LoadScenario(kScenarios + "horyu4.toml", {"sensor.pinhole_diameter_mm=0.6"});
  const Calibration c = Fit(design, AsSet(Record(small, 5)), Algorithm::kPolyGap);
  const std::string w = Warning(c, "get an angle from the calibrated poly_gap map");
  ASSERT_NE(w, "");
  const CalibrationSet set = AsSet(Record(small, 5));
  size_t used = 0;
  MeanAngleError_deg(c, set, &used);
  EXPECT_GT(set.sun.size() - used, 0.05 * set.sun.size());
  // The design's own recording: every training sample gets an angle, no warning.
  EXPECT_EQ(Warning(Fit(design, AsSet(Record(design, 5)), Algorithm::kPolyGap), "get an angle"),
            "");
}

}  // namespace
}  // namespace quadsun
