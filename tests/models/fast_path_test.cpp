// Every switch of the effect table through both paths of the forward model: the vectorised one
// (SimulateMany, NoiselessSignalsMany: the batch area kernel for a plain disc) against the
// per-point one (IdealSignals, NoiselessSignals: EvaluateOptics per direction). The switches are
// walked from the table (models/effects.h) and their parameters moved from the defaults generically,
// so a new switch is tested without naming it here; a switch that moves or reshapes the spot
// (models/spot_role.h) must change the signals, so the comparison is not vacuous.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "models/effects.h"
#include "models/sensor_model.h"

namespace quadsun {
namespace {

// Moves a parameter from its default: numbers by 10 % and 0.02 (per channel a different amount),
// an empty list to two coefficients; integers (node counts, bits) and text (mappings) are left.
struct Perturb {
  void operator()(const char*, bool& b, const char*) const { b = true; }
  void operator()(const char*, int&, const char*) const {}
  void operator()(const char*, double& v, const char*) const { v = 1.1 * v + 0.02; }
  void operator()(const char*, Channels& c, const char*) const {
    for (int i = 0; i < 4; ++i) c[i] = 1.1 * c[i] + 0.01 * (i + 1);
  }
  void operator()(const char*, std::vector<double>& v, const char*) const {
    if (v.empty()) v = {0.3, -0.2};
    for (double& x : v) x = 1.1 * x + 0.01;
  }
  void operator()(const char*, std::string&, const char*) const {}
};

struct Case {
  std::string name;
  SpotRole role;
  SensorConfig cfg;
};

// One configuration per switch: that switch on, its parameters moved (each field kept at its
// default where moving it alone makes the configuration invalid).
std::vector<Case> OneSwitchEach() {
  std::vector<Case> out;
  const SensorConfig base;
  for (size_t n = 0; n < EffectSwitchNames().size(); ++n) {
    SensorConfig c = base;
    size_t index = 0;
    SpotRole role = SpotRole::kNone;
    ForEachEffect(c, [&](auto& p) {
      if (index++ != n) return;
      role = std::decay_t<decltype(p)>::kSpotRole;
      int field = 0, fields = 0;
      p.Fields([&](const char*, auto&, const char*) { ++fields; });
      for (field = 0; field < fields; ++field) {
        const auto saved = p;
        int f = 0;
        p.Fields([&](const char* key, auto& m, const char* unit) {
          if (f++ == field || std::string(key) == "enabled") Perturb{}(key, m, unit);
        });
        if (!c.Validate().empty()) p = saved;
      }
    });
    EXPECT_EQ(c.Validate(), "") << EffectSwitchNames()[n];
    out.push_back({EffectSwitchNames()[n], role, c});
  }
  return out;
}

std::vector<Eigen::Vector3d> Directions() {
  std::vector<Eigen::Vector3d> s;
  for (int k = 0; k < 40; ++k)
    s.push_back(Eigen::Vector3d(std::tan((0.31 * k - 6) * M_PI / 180),
                                std::tan((4.5 - 0.23 * k) * M_PI / 180), 1)
                    .normalized());
  s.push_back(Eigen::Vector3d(0, 0, 1));
  return s;
}

void ExpectBothPathsAgree(const SensorConfig& c, const std::string& what) {
  const std::vector<Eigen::Vector3d> sun = Directions();
  const size_t n = sun.size();
  std::vector<Sample> many(n);
  SimulateMany(c, sun.data(), n, 3, 0, many.data());
  std::vector<double> scale(n, 1.0);
  std::vector<Conditions> at(n, Conditions{});
  std::vector<Channels> noiseless(n);
  NoiselessSignalsMany(c, sun.data(), scale.data(), at.data(), n, noiseless.data());
  const bool noisy = c.electronics.noise.enabled || c.electronics.adc.enabled;
  for (size_t k = 0; k < n; ++k) {
    const Channels ideal = IdealSignals(c, sun[k]);
    const Channels one = NoiselessSignals(c, sun[k]);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(many[k].ideal_V[i], ideal[i], 1e-13) << what << " sample " << k;
      EXPECT_NEAR(noiseless[k][i], one[i], 1e-13) << what << " sample " << k;
      if (!noisy) {
        EXPECT_NEAR(many[k].volts[i], one[i], 1e-13) << what << " sample " << k;
      }
    }
  }
}

TEST(FastPath, EverySwitchGivesTheSameSignalsOnBothPaths) {
  const std::vector<Case> cases = OneSwitchEach();
  ASSERT_EQ(cases.size(), EffectSwitchNames().size());
  const SensorConfig off;
  const std::vector<Eigen::Vector3d> sun = Directions();
  for (const Case& k : cases) {
    ExpectBothPathsAgree(k.cfg, k.name);
    if (k.role == SpotRole::kNone) continue;
    double change = 0;  // a switch of the spot must change it
    for (const Eigen::Vector3d& s : sun) {
      const Channels a = IdealSignals(off, s), b = IdealSignals(k.cfg, s);
      for (int i = 0; i < 4; ++i) change = std::max(change, std::abs(a[i] - b[i]));
    }
    EXPECT_GT(change, 1e-4) << k.name << ": moving its parameters did not change the spot";
  }
}

// Copies switch `name`'s parameters from `from` into `to`, through the table's keys.
void CopySwitch(SensorConfig& to, SensorConfig from, const std::string& name) {
  const std::string prefix = "effects." + name + ".";
  ForEachSensorField(to, [&](const std::string& key, auto& m, const char*) {
    if (key.rfind(prefix, 0) != 0) return;
    ForEachSensorField(from, [&](const std::string& k2, auto& m2, const char*) {
      if constexpr (std::is_same_v<std::decay_t<decltype(m)>, std::decay_t<decltype(m2)>>)
        if (k2 == key) m = m2;
    });
  });
}

// All switches at once, and all but the spot-shaping ones (the fast path then serves the spot
// moved by every other optics switch, with the irradiance and electronics): the paths agree in
// combination too.
TEST(FastPath, SwitchesTogetherGiveTheSameSignalsOnBothPaths) {
  SensorConfig all, plain;
  for (const Case& k : OneSwitchEach()) {
    CopySwitch(all, k.cfg, k.name);
    if (k.role != SpotRole::kShapesSpot) CopySwitch(plain, k.cfg, k.name);
  }
  ASSERT_EQ(all.Validate(), "");
  ASSERT_EQ(plain.Validate(), "");
  EXPECT_TRUE(all.optics.solar_disc.enabled && all.optics.detector_offset.enabled);
  EXPECT_TRUE(!plain.optics.solar_disc.enabled && plain.optics.refraction.enabled);
  ExpectBothPathsAgree(all, "all switches");
  ExpectBothPathsAgree(plain, "all switches but the spot-shaping ones");
}

}  // namespace
}  // namespace quadsun
