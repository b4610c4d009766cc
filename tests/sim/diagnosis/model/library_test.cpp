// The diagnosis library against the effect table: every switch is a candidate or excluded with a
// reason, every row names real scenario keys, and the generic apply / read / plant do what the rows
// say.
#include "sim/diagnosis/model/library.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "models/effects.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/pipeline/scenario.h"

namespace quadsun::diagnosis {
namespace {

SensorConfig Nominal() {
  return LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/diagnosis/grid_nocosine.toml").sensor;
}

bool IsKey(const SensorConfig& c, const char* key) {
  double v = 0;
  return key && GetSensorNumber(c, key, &v);
}

TEST(DiagnosisLibrary, EverySwitchIsACandidateOrExcludedWithAReason) {
  for (const std::string& name : EffectSwitchNames()) {
    const std::string key = "effects." + name + ".enabled";
    const bool candidate =
        std::any_of(Candidates().begin(), Candidates().end(),
                    [&](const Candidate& e) { return e.switch_key && key == e.switch_key; });
    const auto& x = ExcludedSwitches();
    const auto excluded =
        std::find_if(x.begin(), x.end(), [&](const auto& p) { return p.first == name; });
    EXPECT_TRUE(candidate != (excluded != x.end()))
        << name << ": must be a candidate or excluded, not both nor neither";
    if (excluded != x.end()) {
      EXPECT_GT(excluded->second.size(), 20u) << name;
    }
  }
  for (const auto& [name, reason] : ExcludedSwitches())
    EXPECT_NE(std::find(EffectSwitchNames().begin(), EffectSwitchNames().end(), name),
              EffectSwitchNames().end())
        << "excluded '" << name << "' is no switch";
}

TEST(DiagnosisLibrary, RowsNameScenarioKeysAndPlausibleStarts) {
  const SensorConfig n = Nominal();
  EXPECT_EQ(EffectLibrary().size(), Candidates().size());
  for (const Candidate& e : Candidates()) {
    if (e.switch_key) {
      EXPECT_TRUE(IsKey(n, e.switch_key)) << e.name;
    }
    if (e.present_key) {
      EXPECT_TRUE(IsKey(n, e.present_key)) << e.name;
    }
    if (e.dependent_key) {
      EXPECT_TRUE(IsKey(n, e.dependent_key)) << e.name;
    }
    if (e.needs) {
      EXPECT_NE(FindCandidate(e.needs), nullptr) << e.name;
    }
    for (const std::string& x : e.excludes) EXPECT_NE(FindCandidate(x), nullptr) << e.name;
    std::vector<double> v(e.params.size());
    if (!v.empty()) StartValues(e, n, 1.9, v.data());
    for (size_t j = 0; j < e.params.size(); ++j) {
      const CandidateParam& p = e.params[j];
      EXPECT_TRUE(IsKey(n, p.key)) << e.name << ": " << p.key;
      if (p.at_most) {
        EXPECT_TRUE(IsKey(n, p.at_most)) << e.name;
      }
      EXPECT_GT(p.scale, 0) << p.key;
      EXPECT_LE(p.lo, v[j]) << p.key << " starts below its range";
      EXPECT_GE(p.hi, v[j]) << p.key << " starts above its range";
    }
    for (const PlantStep& s : e.plant) EXPECT_TRUE(IsKey(n, s.key)) << e.name << ": " << s.key;
  }
}

TEST(DiagnosisLibrary, ApplyThenReadGivesTheValuesBack) {
  for (const Candidate& e : Candidates()) {
    SensorConfig c = Nominal();
    std::vector<double> v(e.params.size()), back(e.params.size());
    for (size_t j = 0; j < v.size(); ++j)  // inside the range, away from the start
      v[j] = e.params[j].lo + (0.37 + 0.05 * j) * (std::min(e.params[j].hi, 1.0) - e.params[j].lo);
    Apply(e, c, v.data());
    if (e.switch_key) {
      EXPECT_TRUE(InNominal(e, c) || e.present_key) << e.name;
    }
    if (!v.empty()) Read(e, c, back.data());
    for (size_t j = 0; j < v.size(); ++j) {
      const double expected =
          e.params[j].at_most ? std::min(v[j], c.optics.pinhole.height_mm) : v[j];
      EXPECT_NEAR(back[j], expected, 1e-12) << e.name << ": " << e.params[j].key;
    }
  }
}

TEST(DiagnosisLibrary, GainsKeepTheirMeanAtOne) {
  const Candidate* e = FindCandidate("gain_mismatch");
  ASSERT_NE(e, nullptr);
  SensorConfig c = Nominal();
  const double v[3] = {1.1, 0.95, 1.02};
  Apply(*e, c, v);
  const Channels& g = c.electronics.gain_mismatch.gains;
  EXPECT_TRUE(c.electronics.gain_mismatch.enabled);
  EXPECT_DOUBLE_EQ(g[0] + g[1] + g[2] + g[3], 4.0);
  EXPECT_DOUBLE_EQ(g[3], 4 - 1.1 - 0.95 - 1.02);
}

TEST(DiagnosisLibrary, PlantingSwitchesTheEffectOnAtTheRowsMagnitude) {
  for (const Candidate& e : Candidates()) {
    SensorConfig c = Nominal();
    if (e.needs) Plant(*FindCandidate(e.needs), c);
    const SensorConfig before = c;
    Plant(e, c);
    if (e.switch_key) {
      EXPECT_TRUE(InNominal(e, c)) << e.name << " not on after planting";
    }
    for (const PlantStep& s : e.plant) {
      double was = 0, now = 0;
      GetSensorNumber(before, s.key, &was);
      GetSensorNumber(c, s.key, &now);
      const double expected = s.op == PlantStep::kSet     ? s.value
                              : s.op == PlantStep::kTimes ? was * s.value
                              : s.op == PlantStep::kPlus  ? was + s.value
                                                          : s.value * c.irradiance.G_V;
      EXPECT_DOUBLE_EQ(now, expected) << e.name << ": " << s.key;
    }
    EXPECT_EQ(c.Validate(), "") << e.name << ": the planted model is invalid";
  }
}

}  // namespace
}  // namespace quadsun::diagnosis
