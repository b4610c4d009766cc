#include "sim/pipeline/sweep.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "sim/io/errors.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep_output.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";

TEST(Attitudes, GridConventionAndOrder) {
  AttitudeSpec a{GridAttitudes{{-10, 10, 3}, {-5, 5, 2}}, {}};
  const AttitudeSet s = GenerateAttitudes(a);
  ASSERT_EQ(s.Size(), 6u);
  EXPECT_NEAR(AlphaX_deg(s.sun[0]), -10, 1e-12);
  EXPECT_NEAR(AlphaY_deg(s.sun[0]), -5, 1e-12);
  EXPECT_NEAR(AlphaX_deg(s.sun[1]), 0, 1e-12);  // index = j * nx + i
  EXPECT_NEAR(AlphaY_deg(s.sun[3]), 5, 1e-12);
  for (const auto& v : s.sun) EXPECT_NEAR(v.norm(), 1, 1e-15);
}

// The detector temperature of each sample: the file's temp_C column, else the [temperature] law;
// the sweep applies it and the recording carries it.
TEST(Attitudes, TemperatureFromTheFileColumnOrTheLaw) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "quadsun_attitudes_temperature.csv").string();
  {
    std::ofstream out(path);
    out << "t,sun_x,sun_y,sun_z,temp_C\n0,0,0,1,25\n10,0,0,1,33\n20,0,0,1,41\n";
  }
  const std::vector<std::string> dark = {
      "effects.dark_temperature.enabled=true", "effects.dark_temperature.offsets_V=[0.01,0,0,0]",
      "effects.dark_temperature.doubling_K=8", "effects.noise.enabled=false",
      "effects.adc.enabled=false"};
  std::vector<std::string> file = dark;
  file.push_back("attitudes.kind=\"file\"");
  file.push_back("attitudes.path=\"" + path + "\"");
  const Scenario f = LoadScenario(kScenarios + "horyu4.toml", file);
  const AttitudeSet a = GenerateAttitudes(f.attitudes);
  ASSERT_EQ(a.temp_C.size(), 3u);
  EXPECT_EQ(a.At(1).T_C, 33);
  EXPECT_EQ(a.At(2).t_s, 20);
  const SweepResults r = RunSweep(f.sensor, a, f.seed, 1);
  // A dark offset doubling every 8 K: 0.01, 0.02, 0.04 V on A above the same spot.
  EXPECT_NEAR(r.signals_V[4] - r.signals_V[0], 0.01, 1e-12);
  EXPECT_NEAR(r.signals_V[8] - r.signals_V[0], 0.03, 1e-12);
  EXPECT_EQ(AsRecording(a, r, "x").aux.at("temp_C"), (std::vector<double>{25, 33, 41}));

  std::vector<std::string> law = dark;
  for (const char* o : {"temperature.T_C=30", "temperature.amplitude_K=10",
                        "temperature.period_s=40", "attitudes.kind=\"spin\""})
    law.push_back(o);
  const Scenario l = LoadScenario(kScenarios + "horyu4.toml", law);
  const AttitudeSet b = GenerateAttitudes(l.attitudes);
  ASSERT_GT(b.Size(), 10u);
  EXPECT_TRUE(b.temp_C.empty());
  for (size_t k : {size_t(0), b.Size() / 2, b.Size() - 1})
    EXPECT_NEAR(b.At(k).T_C, 30 + 10 * std::sin(2 * std::numbers::pi * b.t_s[k] / 40), 1e-12);
  // Written back with the scenario, and read again to the same law.
  const Scenario again = ParseScenario(ScenarioToToml(l), "again");
  EXPECT_EQ(again.attitudes.temperature, l.attitudes.temperature);
  EXPECT_THROW(LoadScenario(kScenarios + "horyu4.toml", {"temperature.period_s=0"}), InputError);
}

TEST(Attitudes, GroundTestPathIsInclinedAboutXRotatedAboutY) {
  AttitudeSpec a{GroundTestAttitudes{5, {-20, 20, 41}}, {}};
  const AttitudeSet s = GenerateAttitudes(a);
  ASSERT_EQ(s.Size(), 41u);
  for (const auto& v : s.sun) EXPECT_NEAR(std::asin(-v.y()) * 180 / std::numbers::pi, 5, 1e-12);
  EXPECT_NEAR(AlphaX_deg(s.sun[0]), -20, 1e-12);
}

TEST(Attitudes, SpinKeepsOnlySamplesInView) {
  SpinAttitudes spin;
  spin.duration_s = 80;
  AttitudeSpec a{spin, {}};
  const AttitudeSet s = GenerateAttitudes(a);
  ASSERT_GT(s.Size(), 0u);
  for (const auto& v : s.sun) EXPECT_GE(v.z(), std::cos(20 * std::numbers::pi / 180) - 1e-15);
  for (size_t k = 1; k < s.Size(); ++k) EXPECT_GT(s.t_s[k], s.t_s[k - 1]);
}

TEST(Sweep, BitIdenticalWhateverTheThreadCount) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml", {"effects.saturation.enabled=true"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r1 = RunSweep(sc.sensor, set, sc.seed, 1);
  for (int t : {2, 4}) {
    const SweepResults rt = RunSweep(sc.sensor, set, sc.seed, t);
    EXPECT_EQ(r1.signals_V, rt.signals_V) << t << " threads";
    EXPECT_EQ(r1.areas_mm2, rt.areas_mm2);
    EXPECT_EQ(r1.status, rt.status);
  }
  // And the noise really is on: a different seed changes the signals.
  const SweepResults other = RunSweep(sc.sensor, set, sc.seed + 1, 2);
  EXPECT_NE(r1.signals_V, other.signals_V);
}

TEST(Output, Hdf5IsSelfDescribingAndMarkedComplete) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=5", "attitudes.alpha_y_deg.n=4"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 2);
  const std::string path =
      (std::filesystem::temp_directory_path() / "quadsun_out_test.h5").string();
  WriteHdf5(path, sc, set, r);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  H5::H5File f(path, H5F_ACC_RDONLY);
  int complete = 0;
  f.openGroup("/").openAttribute("complete").read(H5::PredType::NATIVE_INT32, &complete);
  EXPECT_EQ(complete, 1);
  H5::DataSet sig = f.openDataSet("signals");
  hsize_t dims[2];
  sig.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 20u);
  EXPECT_EQ(dims[1], 4u);
  std::vector<double> data(80);
  sig.read(data.data(), H5::PredType::NATIVE_DOUBLE);
  EXPECT_TRUE(std::equal(data.begin(), data.end(), r.signals_V.begin(), r.signals_V.end()));
  std::string units;
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  sig.openAttribute("units").read(st, units);
  EXPECT_EQ(units, "V");
  std::string cfg;
  f.openDataSet("config_toml").read(cfg, st);
  EXPECT_EQ(cfg, ScenarioToToml(sc));
  H5::DataSet ax = f.openDataSet("axes/alpha_x_deg");
  ax.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 5u);
}

TEST(Output, CsvHasHeaderCommentAndRows) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=3", "attitudes.alpha_y_deg.n=2"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 1);
  const std::string path =
      (std::filesystem::temp_directory_path() / "quadsun_out_test.csv").string();
  WriteCsv(path, sc, set, r);
  std::ifstream in(path);
  std::string line;
  int comments = 0, rows = 0;
  while (std::getline(in, line)) (line[0] == '#' ? comments : rows)++;
  EXPECT_GE(comments, 3);
  EXPECT_EQ(rows, 1 + 6);
}

}  // namespace
}  // namespace quadsun
