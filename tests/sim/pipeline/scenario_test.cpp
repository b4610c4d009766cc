#include "sim/pipeline/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/io/errors.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("quadsun_test_" + name);
  std::ofstream(p) << text;
  return p.string();
}

std::string ErrorOf(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    LoadScenario(path, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, DefaultHoryu4Loads) {
  const Scenario s = LoadScenario(kScenarios + "horyu4.toml");
  EXPECT_EQ(s.name, "horyu4");
  EXPECT_DOUBLE_EQ(s.sensor.layout.element_size_mm, 1.45);
  EXPECT_DOUBLE_EQ(s.sensor.layout.gap_mm, 0.1);
  EXPECT_DOUBLE_EQ(s.sensor.optics.pinhole.diameter_mm, 1.0);
  EXPECT_DOUBLE_EQ(s.sensor.optics.pinhole.height_mm, 3.16);
}

TEST(Scenario, EveryShippedScenarioLoads) {
  for (const auto& e : std::filesystem::directory_iterator(kScenarios))
    if (e.path().extension() == ".toml") {
      EXPECT_EQ(ErrorOf(e.path().string()), "") << e.path();
    }
}

TEST(Scenario, SetOverridesAnyKey) {
  const Scenario s = LoadScenario(kScenarios + "horyu4.toml",
                                  {"sensor.height_mm=6.76", "effects.detector_offset.enabled=true",
                                   "effects.detector_offset.dx_mm=0.01", "attitudes.kind=cone"});
  EXPECT_DOUBLE_EQ(s.sensor.optics.pinhole.height_mm, 6.76);
  EXPECT_TRUE(s.sensor.optics.detector_offset.enabled);
  EXPECT_DOUBLE_EQ(s.sensor.optics.detector_offset.dx_mm, 0.01);
  EXPECT_STREQ(s.attitudes.Kind(), "cone");
  ASSERT_NE(s.attitudes.As<ConeAttitudes>(), nullptr);
  EXPECT_EQ(s.attitudes.As<ConeAttitudes>()->theta_deg, ConeAttitudes{}.theta_deg);  // defaults
}

// Each kind reads its own keys and writes only them; the keys of the other kinds are accepted
// (a base scenario's grid keys under --set attitudes.kind=spin) and not written back.
TEST(Scenario, AttitudeKindsReadAndWriteTheirOwnKeys) {
  const Scenario spin =
      LoadScenario(kScenarios + "horyu4.toml", {"attitudes.kind=spin", "attitudes.duration_s=12"});
  ASSERT_NE(spin.attitudes.As<SpinAttitudes>(), nullptr);
  EXPECT_DOUBLE_EQ(spin.attitudes.As<SpinAttitudes>()->duration_s, 12);
  const std::string text = ScenarioToToml(spin);
  EXPECT_NE(text.find("duration_s = 12"), std::string::npos);
  EXPECT_EQ(text.find("alpha_x_deg"), std::string::npos);
  EXPECT_EQ(text.find("theta_deg"), std::string::npos);
  EXPECT_EQ(ScenarioToToml(ParseScenario(text, "spin.toml")), text);
  const Scenario grid = LoadScenario(kScenarios + "horyu4.toml");
  EXPECT_EQ(ScenarioToToml(grid).find("duration_s"), std::string::npos);
  try {
    LoadScenario(kScenarios + "horyu4.toml", {"attitudes.kind=helix"});
    ADD_FAILURE() << "an unknown kind was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--set attitudes.kind=helix: must be one of grid, cone, "
              "ground_test, spin, file (got \"helix\")");
    EXPECT_EQ(e.where().key, "attitudes.kind");
  }
}

TEST(Scenario, UnknownKeyNamesFileLineAndKey) {
  const std::string p = WriteTemp("unknown.toml", "[sensor]\nheight_mm = 3\nhieght_mm = 3\n");
  EXPECT_EQ(ErrorOf(p), p + ":3: unknown key 'sensor.hieght_mm' (nearest: 'sensor.height_mm')");
  const std::string q = WriteTemp("unknown2.toml", "[effects.noise]\nenabled = true\nsigma = 1\n");
  EXPECT_EQ(ErrorOf(q),
            q + ":3: unknown key 'effects.noise.sigma' (nearest: 'effects.noise.sigma_V')");
  // Nothing near: no suggestion.
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"sensor.colour=1"}),
            "--set sensor.colour=1: unknown key 'sensor.colour'");
  // An unknown table: the nearest at its level, nearest first (a transposition counts one).
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"effects.nosie.enabled=true"}),
            "--set effects.nosie.enabled=true: unknown key 'effects.nosie' (nearest: "
            "'effects.noise', 'effects.cosine')");
}

TEST(Scenario, AnOverridesErrorNamesTheOverrideNotTheFile) {
  // The file does not have the key; the override put it there.
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"sensor.heigth_mm=4"}),
            "--set sensor.heigth_mm=4: unknown key 'sensor.heigth_mm' (nearest: "
            "'sensor.height_mm')");
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"sensor.height_mm=\"high\""}),
            "--set sensor.height_mm=\"high\": expected a number");
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"sensor.height_mm=-1"}),
            "--set sensor.height_mm=-1: must be finite and > 0 (got -1)");
  try {
    LoadScenario(kScenarios + "horyu4.toml", {"seed=3", "sensor.height_mm=-1"});
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().key, "sensor.height_mm");
    EXPECT_EQ(e.where().file, "");  // not the file's
  }
  // A file's own bad value still names the file and line, whatever the overrides.
  const std::string p = WriteTemp("own.toml", "[sensor]\n\nheight_mm = -2\n");
  EXPECT_EQ(ErrorOf(p, {"seed=3"}).rfind(p + ":3: sensor.height_mm must be finite", 0), 0u)
      << ErrorOf(p, {"seed=3"});
}

TEST(Scenario, AnOverrideOfADisabledEffectsParameterIsRefused) {
  // It would change nothing: an error, naming the switch to turn on.
  EXPECT_EQ(ErrorOf(kScenarios + "horyu4.toml", {"effects.gain_mismatch.gains=[1.05, 1, 1, 1]"}),
            "--set effects.gain_mismatch.gains=[1.05, 1, 1, 1]: effect 'gain_mismatch' is "
            "disabled, so the value changes nothing (also set effects.gain_mismatch.enabled=true)");
  // Enabled in either order, it is taken.
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {"effects.gain_mismatch.gains=[1.05, 1, 1, 1]", "effects.gain_mismatch.enabled=true"},
           {"effects.gain_mismatch.enabled=true", "effects.gain_mismatch.gains=[1.05, 1, 1, 1]"}})
    EXPECT_EQ(
        LoadScenario(kScenarios + "horyu4.toml", sets).sensor.electronics.gain_mismatch.gains[0],
        1.05);
  // Disabling one is fine, and a file may keep a disabled effect's parameters.
  EXPECT_NO_THROW(LoadScenario(kScenarios + "horyu4.toml", {"effects.noise.enabled=false"}));
  const std::string p =
      WriteTemp("kept.toml", "[effects.gain_mismatch]\nenabled = false\ngains = [1.1, 1, 1, 1]\n");
  EXPECT_NO_THROW(LoadScenario(p));
}

TEST(Scenario, WrongTypeNamesExpectedType) {
  const std::string p = WriteTemp("type.toml", "[sensor]\nheight_mm = \"high\"\n");
  EXPECT_EQ(ErrorOf(p), p + ":2: key 'sensor.height_mm': expected a number");
}

TEST(Scenario, OutOfRangeValueNamesLineAndConstraint) {
  const std::string p = WriteTemp("range.toml", "[sensor]\n\npinhole_diameter_mm = -1.0\n");
  EXPECT_EQ(ErrorOf(p), p + ":3: sensor.pinhole_diameter_mm must be finite and > 0 (got -1)");
  const std::string q = WriteTemp("wide.toml", "[sensor]\npinhole_diameter_mm = 3.5\n");
  EXPECT_NE(ErrorOf(q).find(":2: sensor.pinhole_diameter_mm (3.5) must not exceed"),
            std::string::npos);
}

TEST(Scenario, SyntaxErrorNamesLineAndColumn) {
  const std::string p = WriteTemp("syntax.toml", "[sensor\nheight_mm = 3\n");
  EXPECT_EQ(ErrorOf(p).rfind(p + ":1:", 0), 0u) << ErrorOf(p);
}

TEST(Scenario, NanIsRejected) {
  const std::string p = WriteTemp("nan.toml", "[sensor]\nheight_mm = nan\n");
  EXPECT_EQ(ErrorOf(p), p + ":2: key 'sensor.height_mm': must be finite");
}

TEST(Scenario, MissingFile) {
  EXPECT_EQ(ErrorOf("/nonexistent.toml"), "/nonexistent.toml: cannot open file");
}

TEST(Scenario, ResolvedDumpRoundTrips) {
  const Scenario a = LoadScenario(kScenarios + "horyu4.toml",
                                  {"effects.gain_mismatch.enabled=true",
                                   "effects.gain_mismatch.gains=[1.01,0.99,1,1.0000000000000002]"});
  const std::string text = ScenarioToToml(a);
  const std::string p = WriteTemp("roundtrip.toml", text);
  const Scenario b = LoadScenario(p);
  EXPECT_EQ(ScenarioToToml(b).substr(text.find("[attitudes]")),
            text.substr(text.find("[attitudes]")));
  EXPECT_EQ(b.sensor.electronics.gain_mismatch.gains[3], 1.0000000000000002);
  EXPECT_EQ(b.sensor.optics.pinhole.height_mm, 3.16);
}

}  // namespace
}  // namespace quadsun
