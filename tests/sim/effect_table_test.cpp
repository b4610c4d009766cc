// The closed set of effect switches (models/effects.h): every field of every switch round-trips
// through the scenario TOML, every switch has a row in docs/physics.md, and a non-finite value of any
// switch's parameter is refused naming that switch.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <fstream>
#include <sstream>
#include <type_traits>

#include "models/effects.h"
#include "sim/io/errors.h"
#include "sim/pipeline/scenario.h"

namespace quadsun {
namespace {

const std::string kSource = QUADSUN_SOURCE_DIR;

Scenario Nominal() { return LoadScenario(kSource + "/scenarios/horyu4.toml"); }

// Every key of the table with its kind: 'b' bool, 'i' int, 'd' double, 'c' four channels, 'v' a
// list of numbers, 's' text.
std::vector<std::pair<std::string, char>> AllKeys() {
  std::vector<std::pair<std::string, char>> keys;
  SensorConfig c;
  ForEachSensorField(c, [&](const std::string& key, auto& m, const char*) {
    using T = std::decay_t<decltype(m)>;
    keys.push_back({key, std::is_same_v<T, bool>                  ? 'b'
                         : std::is_same_v<T, int>                 ? 'i'
                         : std::is_same_v<T, double>              ? 'd'
                         : std::is_same_v<T, Channels>            ? 'c'
                         : std::is_same_v<T, std::vector<double>> ? 'v'
                                                                  : 's'});
  });
  return keys;
}

TEST(EffectTable, ListsTheSwitchesInChainOrder) {
  const std::vector<std::string> expected = {"detector_offset",
                                             "detector_rotation",
                                             "refraction",
                                             "mask_thickness",
                                             "solar_disc",
                                             "cosine",
                                             "angular_response",
                                             "stray_light",
                                             "gain_mismatch",
                                             "gain_temperature",
                                             "dark_offset",
                                             "dark_temperature",
                                             "saturation",
                                             "inverted_output",
                                             "channel_swap",
                                             "empirical",
                                             "noise",
                                             "adc"};
  EXPECT_EQ(EffectSwitchNames(), expected);
}

TEST(EffectTable, TextFieldsRoundTripAndAreNotNumbers) {
  Scenario s = Nominal();
  ASSERT_TRUE(SetSensorText(s.sensor, "effects.channel_swap.mapping", "A=C,B=B,C=A,D=D"));
  s.sensor.electronics.channel_swap.enabled = true;
  const Scenario back = ParseScenario(ScenarioToToml(s), "text round trip");
  std::string m;
  ASSERT_TRUE(GetSensorText(back.sensor, "effects.channel_swap.mapping", &m));
  EXPECT_EQ(m, "A=C,B=B,C=A,D=D");
  double v = 0;
  EXPECT_FALSE(GetSensorNumber(s.sensor, "effects.channel_swap.mapping", &v));
  EXPECT_FALSE(GetSensorText(s.sensor, "effects.inverted_output.reference_V", &m));
}

TEST(EffectTable, ListElementsBeyondTheEndReadZeroAndLengthenWhenWritten) {
  SensorConfig c;
  double v = 1;
  ASSERT_TRUE(GetSensorNumber(c, "effects.stray_light.cos_V[2]", &v));
  EXPECT_EQ(v, 0.0);
  ASSERT_TRUE(SetSensorNumber(c, "effects.stray_light.cos_V[2]", 0.5));
  EXPECT_EQ(c.irradiance.stray_light.cos_V, (std::vector<double>{0, 0, 0.5}));
  EXPECT_FALSE(SetSensorNumber(c, "effects.stray_light.cos_V[64]", 1));
}

TEST(EffectTable, EveryFieldRoundTripsThroughToml) {
  for (const auto& [key, kind] : AllKeys()) {
    if (kind == 's') continue;  // text: TextFieldsRoundTripAndAreNotNumbers
    std::vector<std::string> subkeys = {key};
    if (kind == 'c') subkeys = {key + "[0]", key + "[1]", key + "[2]", key + "[3]"};
    if (kind == 'v') subkeys = {key + "[0]", key + "[1]"};
    for (const std::string& k : subkeys) {
      Scenario s = Nominal();
      // [sensor.psd] is written for a PSD only (a quadrant's file stays as it was).
      if (k.rfind("sensor.psd.", 0) == 0) s.sensor.detector.family = DetectorFamily::kPsdPinCushion;
      double v = 0;
      ASSERT_TRUE(GetSensorNumber(s.sensor, k, &v)) << k;
      // A changed value that every validator accepts.
      const double changed = kind == 'b'   ? (v == 0 ? 1 : 0)
                             : kind == 'i' ? v + 1
                                           : v * 1.01 + 0.001;
      ASSERT_TRUE(SetSensorNumber(s.sensor, k, changed)) << k;
      ASSERT_EQ(s.sensor.Validate(), "") << k;
      const std::string text = ScenarioToToml(s);
      const toml::table t = toml::parse(text);
      EXPECT_TRUE(t.at_path(key).node() != nullptr) << key << " is not written";
      const Scenario back = ParseScenario(text, "round-trip of " + k);
      double w = 0;
      ASSERT_TRUE(GetSensorNumber(back.sensor, k, &w)) << k;
      EXPECT_EQ(w, changed) << k << " does not survive the TOML round trip";
    }
  }
}

TEST(EffectTable, UnknownKeysAreNotNumbersOfTheTable) {
  SensorConfig c;
  double v = 0;
  EXPECT_FALSE(GetSensorNumber(c, "effects.warp_drive.enabled", &v));
  EXPECT_FALSE(GetSensorNumber(c, "effects.gain_mismatch.gains[4]", &v));
  EXPECT_FALSE(GetSensorNumber(c, "effects.gain_mismatch.gains", &v));  // an array, not a number
  EXPECT_FALSE(GetSensorNumber(c, "effects.detector_offset.dx_mm[0]", &v));
  EXPECT_FALSE(SetSensorNumber(c, "sensor.pinhole_shape", 1));
}

TEST(EffectTable, EverySwitchHasARowInThePhysicsDoc) {
  std::ifstream in(kSource + "/docs/physics.md");
  ASSERT_TRUE(in) << "docs/physics.md";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  for (const std::string& name : EffectSwitchNames()) {
    EXPECT_NE(doc.find("\n| `" + name + "`"), std::string::npos)
        << "docs/physics.md has no table row for the switch " << name;
    SensorConfig c;
    ForEachEffect(c, [&](auto& p) {
      if (name != std::decay_t<decltype(p)>::kName) return;
      p.Fields([&](const char* key, auto&, const char*) {
        if (std::string(key) == "enabled") return;
        EXPECT_NE(doc.find("`" + std::string(key) + "`"), std::string::npos)
            << "docs/physics.md does not name " << name << "." << key;
      });
    });
  }
}

// The generated part of the bad-input corpus: each real parameter of each switch, switched on and
// set to NaN, is refused with a message naming the switch.
TEST(EffectTable, NonFiniteParameterOfEverySwitchIsRefusedNamingIt) {
  int cases = 0;
  for (const auto& [key, kind] : AllKeys()) {
    if (key.rfind("effects.", 0) != 0 || (kind != 'd' && kind != 'c' && kind != 'v')) continue;
    const std::string section = key.substr(0, key.rfind('.'));
    const std::string value = kind == 'd' ? "nan" : kind == 'c' ? "[1.0, nan, 1.0, 1.0]" : "[nan]";
    std::string message;
    try {
      ParseScenario(ScenarioToToml(Nominal()), "nan-case",
                    {section + ".enabled=true", key + "=" + value});
    } catch (const InputError& e) {
      message = e.what();
    }
    EXPECT_NE(message.find(section + "."), std::string::npos)
        << key << " = " << value << " gave '" << message << "'";
    ++cases;
  }
  EXPECT_EQ(cases, 31);  // every real, four-channel or list parameter of the switches
}

}  // namespace
}  // namespace quadsun
