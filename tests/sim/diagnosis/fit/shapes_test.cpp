// The diagnosis on recordings of every path shape sensor teams make (line scans at fixed alpha_x or
// alpha_y, several lines, the paper's ground-test path, a grid, a time series, repeated samples,
// sparse scatter, one direction), and on truthless recordings without sun columns (CSV and HDF5):
// the planted effect is found, and the report (json, md, figures or the reason a figure was
// skipped) is always written.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "sim/diagnosis/diagnosis.h"
#include "sim/io/errors.h"
#include "sim/io/recording.h"
#include "sim/pipeline/sweep.h"
#include "tests/sim/diagnosis/concealed.h"

namespace quadsun {
namespace {

using namespace testing_diagnosis;

namespace fs = std::filesystem;
const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/diagnosis/";

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A file attitude set of the given sun vectors (written in the temp dir), as overrides. Written when
// the test runs, under a name of this process: ctest runs each test in its own process, and a file
// written while the parameter list is built would be rewritten by every other process (CI saw one
// test read the file another had just truncated).
std::vector<std::string> FileAttitudes(const std::string& name,
                                       const std::vector<Eigen::Vector3d>& sun) {
  const std::string path = (fs::temp_directory_path() /
                            ("quadsun_shape_" + name + "_" + std::to_string(::getpid()) + ".csv"))
                               .string();
  std::ofstream out(path);
  out.precision(17);
  out << "t,sun_x,sun_y,sun_z\n";
  for (size_t k = 0; k < sun.size(); ++k)
    out << 0.1 * k << "," << sun[k].x() << "," << sun[k].y() << "," << sun[k].z() << "\n";
  return {"attitudes.kind=file", "attitudes.path=" + path};
}

Eigen::Vector3d FromAlpha(double ax_deg, double ay_deg) {
  const double d = M_PI / 180;
  return Eigen::Vector3d(std::tan(ax_deg * d), std::tan(ay_deg * d), 1).normalized();
}

struct Shape {
  std::string name;
  std::vector<std::string> overrides;  // of scenarios/diagnosis/grid.toml
  int dims;                            // of the residual map
  std::vector<Eigen::Vector3d> sun;    // if not empty: a file attitude set of these directions
};
void PrintTo(const Shape& s, std::ostream* os) { *os << s.name; }

std::vector<Shape> Shapes() {
  std::vector<Shape> v;
  v.push_back({"line_at_fixed_alpha_y",
               {"attitudes.alpha_x_deg.n=401", "attitudes.alpha_y_deg.min=2",
                "attitudes.alpha_y_deg.max=2", "attitudes.alpha_y_deg.n=1"},
               1});
  v.push_back({"line_at_fixed_alpha_x",
               {"attitudes.alpha_x_deg.min=-1.5", "attitudes.alpha_x_deg.max=-1.5",
                "attitudes.alpha_x_deg.n=1", "attitudes.alpha_y_deg.n=401"},
               1});
  v.push_back({"three_turntable_lines",
               {"attitudes.alpha_x_deg.n=201", "attitudes.alpha_y_deg.min=-4",
                "attitudes.alpha_y_deg.max=4", "attitudes.alpha_y_deg.n=3"},
               2});
  v.push_back({"ground_test_path",
               {"attitudes.kind=ground_test", "attitudes.inclination_deg=3",
                "attitudes.rotation_deg.min=-8", "attitudes.rotation_deg.max=8",
                "attitudes.rotation_deg.n=401"},
               1});
  v.push_back({"grid", {"attitudes.alpha_x_deg.n=21", "attitudes.alpha_y_deg.n=21"}, 2});
  {  // a circle of radius 5 deg (the ground test's cone), 360 samples
    std::vector<Eigen::Vector3d> s;
    for (int k = 0; k < 360; ++k)
      s.push_back(FromAlpha(5 * std::cos(k * M_PI / 180), 5 * std::sin(k * M_PI / 180)));
    v.push_back({"circle", {}, 2, s});
  }
  {  // an arc: a quarter of the circle
    std::vector<Eigen::Vector3d> s;
    for (int k = 0; k < 300; ++k)
      s.push_back(FromAlpha(4 * std::cos(k * M_PI / 600), 4 * std::sin(k * M_PI / 600)));
    v.push_back({"arc", {}, 2, s});
  }
  {  // sparse scatter: 150 random directions within 7 deg
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-7, 7);
    std::vector<Eigen::Vector3d> s;
    for (int k = 0; k < 150; ++k) s.push_back(FromAlpha(u(rng), u(rng)));
    v.push_back({"sparse_scatter", {}, 2, s});
  }
  {  // repeated samples: 30 directions on a line, 8 times each
    std::vector<Eigen::Vector3d> s;
    for (int r = 0; r < 8; ++r)
      for (int k = 0; k < 30; ++k) s.push_back(FromAlpha(-6 + 0.4 * k, 1.0));
    v.push_back({"repeated_line", {}, 1, s});
  }
  return v;
}

class PathShape : public ::testing::TestWithParam<Shape> {};

TEST_P(PathShape, PlantedOffsetIsFoundAndTheReportIsWritten) {
  const Shape& sh = GetParam();
  const Scenario nominal = LoadScenario(
      kScen + "grid.toml", sh.sun.empty() ? sh.overrides : FileAttitudes(sh.name, sh.sun));
  Diagnosis d = Diagnose(nominal, Record(ConcealEffects(nominal, {"detector_offset"})), {});
  std::printf("%s: %s\n", sh.name.c_str(), d.verdict.c_str());
  EXPECT_EQ(d.map_before.dims, sh.dims);
  ASSERT_FALSE(d.effects.empty()) << d.verdict;
  EXPECT_EQ(d.effects[0].name, "detector_offset") << d.verdict;
  EXPECT_TRUE(d.explained) << d.verdict;
  const std::string dir = (fs::temp_directory_path() / ("quadsun_shape_" + sh.name)).string();
  fs::remove_all(dir);
  WriteDiagnosisReport(dir, d);
  const std::string json = Slurp(dir + "/report.json");
  EXPECT_NE(json.find("\"explained\": true"), std::string::npos);
  // Each figure drawn, a map or a profile along the scan.
  EXPECT_TRUE(fs::exists(dir + "/residuals_before.png")) << json.substr(json.find("figures"), 300);
  EXPECT_TRUE(fs::exists(dir + "/residuals_after.png"));
  EXPECT_NE(json.find("\"residuals_before.png\": \"written\""), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Shapes, PathShape, ::testing::ValuesIn(Shapes()),
                         [](const auto& info) { return info.param.name; });

TEST(PathShape, OneDirectionRepeatedIsDiagnosedAndTheFigureSkipIsSaid) {
  std::vector<Eigen::Vector3d> s(200, FromAlpha(1.0, -0.5));
  const Scenario nominal = LoadScenario(kScen + "grid.toml", FileAttitudes("one", s));
  Diagnosis d = Diagnose(nominal, Record(nominal), {});
  EXPECT_EQ(d.map_before.dims, 0);
  EXPECT_TRUE(d.explained) << d.verdict;
  const double expect = std::sqrt(4e-6 + std::pow(3.3 / 4095, 2) / 12);  // 2 mV + quantisation
  EXPECT_NEAR(d.noise_sigma_V, expect, 0.15 * expect) << d.noise_method;
  const std::string dir = (fs::temp_directory_path() / "quadsun_shape_one_direction").string();
  fs::remove_all(dir);
  WriteDiagnosisReport(dir, d);
  EXPECT_FALSE(fs::exists(dir + "/residuals_before.png"));
  const std::string json = Slurp(dir + "/report.json"), md = Slurp(dir + "/report.md");
  EXPECT_NE(json.find("skipped: one direction only"), std::string::npos);
  EXPECT_NE(md.find("residuals_before.png skipped: one direction only"), std::string::npos);
}

// In-orbit telemetry t,A,B,C,D: no sun columns at all.
std::string WriteWithoutSun(const Recording& r, const std::string& name, bool hdf5) {
  const std::string path =
      (fs::temp_directory_path() / ("quadsun_nosun_" + name + (hdf5 ? ".h5" : ".csv"))).string();
  if (!hdf5) {
    std::ofstream out(path);
    out.precision(17);
    out << "t,A,B,C,D,temp_C\n";
    for (size_t k = 0; k < r.signals.size(); ++k)
      out << r.t_s[k] << "," << r.signals[k][0] << "," << r.signals[k][1] << "," << r.signals[k][2]
          << "," << r.signals[k][3] << "," << 20 + 0.01 * k << "\n";
    return path;
  }
  H5::H5File f(path, H5F_ACC_TRUNC);
  auto put = [&](const std::string& n, const std::vector<double>& v) {
    hsize_t dims[1] = {v.size()};
    f.createDataSet(n, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, dims))
        .write(v.data(), H5::PredType::NATIVE_DOUBLE);
  };
  put("t", r.t_s);
  for (int i = 0; i < 4; ++i) {
    std::vector<double> c;
    for (const Channels& s : r.signals) c.push_back(s[i]);
    put(std::string(1, char('A' + i)), c);
  }
  std::vector<double> temp;
  for (size_t k = 0; k < r.signals.size(); ++k) temp.push_back(20 + 0.01 * k);
  put("temp_C", temp);
  return path;
}

// The outside recordings (tests/data/recordings/<name>/, made by another sensor model).
const std::string kRecordings = QUADSUN_SOURCE_DIR "/tests/data/recordings/";

// Outside recording `name`'s telemetry, written to `path` without its sun columns, diagnosed
// truthless against its nominal model at its noise (2 mV).
Diagnosis DiagnoseTelemetry(const std::string& name, const std::string& path) {
  DiagnosisOptions opt;
  opt.truthless = true;
  opt.noise_sigma_V = 0.002;
  return Diagnose(LoadScenario(kRecordings + name + "/nominal.toml"),
                  ReadRecording(path, {.skip_nan_rows = true, .require_sun = false}), opt);
}

TEST(Truthless, RecordingsWithoutSunColumnsAreReadWithTheirAuxiliaryColumns) {
  const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=100"});
  const Recording r = Record(nominal);
  for (bool hdf5 : {false, true}) {
    const std::string path = WriteWithoutSun(r, "aux", hdf5);
    const Recording back = ReadRecording(path, {.skip_nan_rows = true, .require_sun = false});
    EXPECT_FALSE(back.has_sun);
    ASSERT_EQ(back.signals.size(), r.signals.size()) << path;
    EXPECT_EQ(back.signals[7][2], r.signals[7][2]);
    ASSERT_EQ(back.aux.count("temp_C"), 1u) << path;
    EXPECT_DOUBLE_EQ(back.aux.at("temp_C")[10], 20.1);
    // Truth mode still needs the sun columns, and says so.
    try {
      ReadRecording(path, {.skip_nan_rows = true});
      ADD_FAILURE() << "read without sun columns";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("sun_x"), std::string::npos) << e.what();
    }
    try {
      Diagnose(nominal, back, {});
      ADD_FAILURE() << "truth mode without sun vectors";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--truthless"), std::string::npos) << e.what();
    }
  }
}

struct TruthlessCase {
  std::string name;
  std::vector<std::string> planted;  // expected found first (empty: nothing)
  bool hdf5;
};
void PrintTo(const TruthlessCase& c, std::ostream* os) { *os << c.name; }
class TruthlessNoSun : public ::testing::TestWithParam<TruthlessCase> {};

TEST_P(TruthlessNoSun, FindsThePlantedEffectFromTheSignalsAlone) {
  const TruthlessCase& c = GetParam();
  // 240 s of the orbit (186 samples): a per-sample solve at every evaluation costs (x15 under ASan).
  const Scenario nominal = LoadScenario(kScen + "orbit.toml", {"attitudes.duration_s=240"});
  Scenario truth = ConcealEffects(nominal, c.planted);
  if (!c.planted.empty() && c.planted[0] == "saturation")
    truth.sensor.electronics.saturation.U_sat_V = 1.2;
  const std::string path = WriteWithoutSun(Record(truth), c.name, c.hdf5);
  DiagnosisOptions opt;
  opt.truthless = true;
  const Diagnosis d =
      Diagnose(nominal, ReadRecording(path, {.skip_nan_rows = true, .require_sun = false}), opt);
  std::printf("%s: %s\n", c.name.c_str(), d.verdict.c_str());
  EXPECT_TRUE(d.explained) << d.verdict;
  if (c.planted.empty()) {
    EXPECT_TRUE(d.effects.empty()) << d.verdict;
  } else {
    ASSERT_FALSE(d.effects.empty()) << d.verdict;
    EXPECT_EQ(d.effects[0].name, c.planted[0]) << d.verdict;
  }
}

INSTANTIATE_TEST_SUITE_P(Recordings, TruthlessNoSun,
                         ::testing::Values(TruthlessCase{"null_csv", {}, false},
                                           TruthlessCase{"dark_offset_csv", {"dark_offset"}, false},
                                           TruthlessCase{"saturation_h5", {"saturation"}, true}),
                         [](const auto& info) { return info.param.name; });

// The outside recording dev_saturation (saturation at 1.7 V with crosstalk 0.08 on a spinning
// satellite, made by another sensor model) as telemetry t,A,B,C,D: its saturated samples have two
// lit elements and lie at the ends of the passes, where only the direction path in time places
// them (a spin about one axis shared by all passes, its prediction a prior on their directions).
// The paper's in-orbit case without attitude: saturation and crosstalk both named, in that order,
// their planted values recovered, nearly every sample used. Without the time column the same samples
// cannot be placed: they are not tested and the verdict says how many.
TEST(Truthless, OutsideSaturatedTelemetryNamesSaturationAndCrosstalk) {
  const std::string dir = kRecordings + "dev_saturation/";
  const Recording r = ReadRecording(dir + "recording.csv", {.skip_nan_rows = true});
  const Diagnosis d =
      DiagnoseTelemetry("dev_saturation", WriteWithoutSun(r, "dev_saturation", false));
  std::printf("dev_saturation telemetry: %s\n", d.verdict.c_str());
  EXPECT_TRUE(d.explained) << d.verdict;
  ExpectSaturationThenCrosstalk(d, dir);
  // All but the samples beyond a third of their pass's fine span (67 of 3000; 935 before the
  // path's prior), and the verdict says how many.
  EXPECT_LT(d.untested, d.samples_total / 20) << d.verdict;
  EXPECT_EQ(d.samples_used + d.untested, d.samples_total) << d.verdict;

  const std::string no_t = (fs::temp_directory_path() / "quadsun_nosun_no_t.csv").string();
  {
    std::ofstream out(no_t);
    out.precision(17);
    out << "A,B,C,D\n";
    for (const Channels& y : r.signals)
      out << y[0] << "," << y[1] << "," << y[2] << "," << y[3] << "\n";
  }
  const Diagnosis u = DiagnoseTelemetry("dev_saturation", no_t);
  EXPECT_GT(u.untested, 100u);
  EXPECT_NE(u.verdict.find(std::to_string(u.untested) + " lit samples were not tested"),
            std::string::npos)
      << u.verdict;
  EXPECT_EQ(u.samples_used + u.untested, u.samples_total) << u.verdict;
}

// A fit moves the fine directions, and with them where they put a shared spin's axis and rate: the
// spin's prior is centred there in every evaluation (SharedSpinShift), not at the path fitted under
// the model before. The 6000-sample spin without attitude, its dark offsets known (nominal), the
// detector offset (0.03, -0.02) mm the one candidate: the round's fit has dy within 2 sigma of
// the planted value (with the prior held at the old path it stopped at -0.0176 +- 0.0007, 3.5
// sigma off, delta BIC 610 against 718: at 60 000 samples that lost its round to gain_mismatch).
TEST(Truthless, ADetectorOffsetFitMovesTheSpinPathWithIt) {
  const Scenario spin =
      LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_spin.toml", {"attitudes.duration_s=6857"});
  const Scenario truth = ConcealEffects(spin, {"detector_offset", "dark_offset"});
  Scenario nominal = spin;
  nominal.sensor.electronics.dark_offset = truth.sensor.electronics.dark_offset;
  Recording r = Record(truth);
  for (auto& s : r.sun) s = Eigen::Vector3d(0, 0, 1);
  DiagnosisOptions opt;
  opt.truthless = true;
  opt.library = {"detector_offset"};
  opt.max_effects = 1;
  const Diagnosis d = Diagnose(nominal, r, opt);
  ASSERT_FALSE(d.rounds.empty());
  ASSERT_EQ(d.rounds[0].size(), 1u);
  const CandidateScore& c = d.rounds[0][0];
  ASSERT_EQ(c.params.size(), 2u) << d.verdict;
  const FittedParameter& dy = c.params[1];
  ASSERT_EQ(dy.key, "effects.detector_offset.dy_mm");
  EXPECT_NEAR(dy.value, truth.sensor.optics.detector_offset.dy_mm, 2 * dy.sigma)
      << dy.value << " +- " << dy.sigma;
  EXPECT_GT(c.delta_bic, 100) << d.verdict;
}

// The outside recording dev_null (nothing planted) as telemetry t,A,B,C,D: a 41 x 41 raster with
// even time stamps, so one "pass" whose direction jumps at every row's end. No path runs through
// it: its coarse samples are not placed (before DropPathlessPasses they were, on a polynomial
// through the raster, and the verdict was "nothing in the library explains", 15.8 mV). The
// nominal model fits to the noise and the verdict says how many samples were not tested.
TEST(Truthless, OutsideRasterTelemetryPlacesNothingAndFitsTheNoise) {
  const Recording r =
      ReadRecording(kRecordings + "dev_null/recording.csv", {.skip_nan_rows = true});
  const Diagnosis d = DiagnoseTelemetry("dev_null", WriteWithoutSun(r, "dev_null", false));
  std::printf("dev_null telemetry: %s\n", d.verdict.c_str());
  EXPECT_TRUE(d.effects.empty()) << d.verdict;
  EXPECT_TRUE(d.explained) << d.verdict;
  EXPECT_GT(d.untested, 0u);
  EXPECT_NE(d.verdict.find(std::to_string(d.untested) + " lit samples were not tested"),
            std::string::npos)
      << d.verdict;
}

}  // namespace
}  // namespace quadsun
