// Screening on a subsample (sim/diagnosis/select/selection.cpp): a recording above the threshold has each
// round's candidates fitted on ~4000 samples and only the contenders on every sample. On
// recordings generated here — a spin with a displaced detector and dark offsets, and the paper's
// in-orbit case (saturation with crosstalk: an effect of few, bright samples) at three times the
// benchmark's length — the screened search names what the full search names, with parameters
// within their uncertainties, the planted values recovered, and its report says what each stage
// used. Truthless, the same holds with whole passes in the subsample, and below the threshold
// (every truthless round above 3000 samples is screened on ~1500).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sim/diagnosis/diagnosis.h"
#include "tests/sim/diagnosis/concealed.h"

namespace quadsun {
namespace {

using testing_diagnosis::ExpectRecovered;
using testing_diagnosis::Record;

const std::string kScen = QUADSUN_SOURCE_DIR "/scenarios/";

struct Case {
  std::string name;
  Scenario nominal, truth;
};

std::vector<Case> Cases() {
  std::vector<Case> out;
  {
    const Scenario nominal =
        LoadScenario(kScen + "horyu4_spin.toml", {"attitudes.duration_s=16000"});
    out.push_back({"spin", nominal, ConcealEffects(nominal, {"detector_offset", "dark_offset"})});
  }
  {
    const Scenario nominal =
        LoadScenario(kScen + "diagnosis/orbit.toml", {"attitudes.duration_s=23220"});
    Scenario truth = ConcealEffects(nominal, {"crosstalk"});
    truth.sensor.electronics.saturation.U_sat_V = 1.2;
    out.push_back({"orbit saturation and crosstalk", nominal, truth});
  }
  return out;
}

// The screened search's effect a is the full search's b: the same name, each parameter within half
// their combined sigma.
void ExpectSameEffect(const AddedEffect& a, const AddedEffect& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.params.size(), b.params.size());
  for (size_t j = 0; j < a.params.size(); ++j) {
    const FittedParameter &p = a.params[j], &q = b.params[j];
    EXPECT_LE(std::abs(p.value - q.value), 0.5 * std::hypot(p.sigma, q.sigma) + 1e-12)
        << p.key << ": screened " << p.value << " +- " << p.sigma << ", full " << q.value << " +- "
        << q.sigma;
  }
}

TEST(Screening, NamesWhatTheFullSearchNamesWithinTheUncertainties) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const Recording rec = Record(c.truth);
    ASSERT_GT(rec.sun.size(), 12000u);
    DiagnosisOptions screened, full;
    screened.threads = full.threads = 2;
    full.screen_above_samples = 0;
    const Diagnosis a = Diagnose(c.nominal, rec, screened), b = Diagnose(c.nominal, rec, full);
    ASSERT_EQ(a.effects.size(), b.effects.size());
    ASSERT_FALSE(a.effects.empty());
    for (size_t i = 0; i < a.effects.size(); ++i) {
      ExpectSameEffect(a.effects[i], b.effects[i]);
      ExpectRecovered(a.effects[i], c.truth);
      // The model choice: the last round fitted supersets of the final model on every sample;
      // with the truth in the library they move a found parameter by less than its sigma.
      for (const FittedParameter& p : b.effects[i].params) {
        EXPECT_GT(p.variants, 0) << p.key;
        EXPECT_LT(p.model_spread, p.sigma) << p.key << " over " << p.variants << " variants";
      }
    }
    EXPECT_NEAR(a.final.chi2_dof, b.final.chi2_dof, 0.01);
    // What each stage used: the screened rounds on ~4000 samples, the contenders on all; some
    // candidates reported as the subsample found them; the full search never screens.
    size_t on_subsample = 0, on_all = 0;
    for (const StageCost& s : a.cost) {
      if (s.stage.find("on the subsample") != std::string::npos) {
        ++on_subsample;
        EXPECT_GT(s.samples, 3000u);
        EXPECT_LE(s.samples, 4000u);
      }
      if (s.stage.find("on every sample") != std::string::npos) {
        ++on_all;
        EXPECT_EQ(s.samples, rec.sun.size());
      }
    }
    EXPECT_GT(on_subsample, 2 * on_all);
    size_t screened_scores = 0;
    for (const auto& round : a.rounds)
      for (const CandidateScore& s : round) screened_scores += s.screened_on > 0;
    EXPECT_GT(screened_scores, 0u);
    for (const auto& round : b.rounds)
      for (const CandidateScore& s : round) EXPECT_EQ(s.screened_on, 0u);
    for (const StageCost& s : b.cost)
      EXPECT_EQ(s.stage.find("on the subsample"), std::string::npos) << s.stage;
  }
}

// The paper's in-orbit case without attitude (saturation at u_sat with crosstalk k, `duration_s`
// of the orbit series), diagnosed screened (a) and with every candidate on every sample (b): both
// name saturation then crosstalk, the same within the uncertainties, the planted values recovered.
struct ScreenedAndFull {
  Diagnosis a, b;
};
ScreenedAndFull TruthlessOrbit(double duration_s, double u_sat, double k, size_t min_samples,
                               size_t max_samples) {
  const Scenario nominal = LoadScenario(kScen + "diagnosis/orbit.toml",
                                        {"attitudes.duration_s=" + std::to_string(duration_s)});
  Scenario truth = ConcealEffects(nominal, {"crosstalk"});
  truth.sensor.electronics.saturation.U_sat_V = u_sat;
  truth.sensor.electronics.saturation.crosstalk_k = k;
  Recording rec = Record(truth);
  for (auto& s : rec.sun) s = Eigen::Vector3d(0, 0, 1);
  EXPECT_GT(rec.sun.size(), min_samples);
  EXPECT_LT(rec.sun.size(), max_samples);
  DiagnosisOptions screened, full;
  screened.threads = full.threads = 2;
  screened.truthless = full.truthless = true;
  full.screen_above_samples = 0;
  ScreenedAndFull out{Diagnose(nominal, rec, screened), Diagnose(nominal, rec, full)};
  const Diagnosis &a = out.a, &b = out.b;
  EXPECT_EQ(a.effects.size(), 2u) << a.verdict;
  EXPECT_EQ(b.effects.size(), 2u) << b.verdict;
  for (size_t i = 0; i < 2 && i < a.effects.size() && i < b.effects.size(); ++i) {
    EXPECT_EQ(a.effects[i].name, i == 0 ? "saturation" : "crosstalk");
    ExpectSameEffect(a.effects[i], b.effects[i]);
    ExpectRecovered(a.effects[i], truth);
  }
  return out;
}

// Truthless with direction paths: the subsample keeps whole passes, so the saturated samples (one
// or two lit elements, placed on the path in time) are screened as on every sample. The paper's
// in-orbit case without attitude, 9300 samples (12 000 s): the screened search names saturation and
// crosstalk as the full search does, within the uncertainties, the planted values recovered.
TEST(Screening, TruthlessWithDirectionPathsNamesWhatTheFullSearchNames) {
  const Diagnosis a = TruthlessOrbit(12000, 1.2, 0.1, 8000, 100000).a;
  size_t on_subsample = 0;
  for (const StageCost& s : a.cost)
    if (s.stage.find("on the subsample") != std::string::npos) {
      ++on_subsample;
      EXPECT_LE(s.samples, 4000u);
    }
  EXPECT_GT(on_subsample, 0u);
}

// Truthless below the threshold (above 3000 samples), every round is screened on ~1500 samples
// (whole passes among them): round 1 on a gross misfit, round 2 (after saturation) on a fine one.
// The in-orbit case without attitude at 4600 s (~3600 samples, round 1 at chi^2/dof ~140): the
// names and parameters of the full search (TruthlessOrbit), which never screens.
TEST(Screening, TruthlessRoundsAreScreenedBelowTheThreshold) {
  const ScreenedAndFull r = TruthlessOrbit(4600, 1.3, 0.12, 3000, 8000);
  const Diagnosis &a = r.a, &b = r.b;
  size_t round1 = 0, round2 = 0;
  for (const StageCost& s : a.cost) {
    const bool sub = s.stage.find("on the subsample") != std::string::npos;
    if (sub) {
      EXPECT_LE(s.samples, 1500u) << s.stage;
    }
    if (sub && s.stage.rfind("round 1: ", 0) == 0) ++round1;
    if (sub && s.stage.rfind("round 2: ", 0) == 0) ++round2;
  }
  EXPECT_GT(round1, 5u);
  EXPECT_GT(round2, 3u);
  for (const StageCost& s : b.cost)
    EXPECT_EQ(s.stage.find("on the subsample"), std::string::npos) << s.stage;
}

// Truthless on a fine misfit: the 6000-sample spin without attitude, a displaced detector and dark
// offsets concealed (the benchmark's BM_TelemetryScaleTruthless/6000). Screened, every round on
// ~1500 samples; the full search every candidate on every sample: the same names in the same
// order, every parameter within half their combined sigma, the offset within 2 sigma of the
// planted (0.03, -0.02) mm, the same final chi^2/dof. Along this spin's path dx is fixed only
// through the cosine factor, in a valley the directions nearly absorb: its sigma is the profiled
// chi^2's (FittedParameter::profiled; from J^T J it was 0.007-0.027 mm, and fits that differed
// only by rounding left the valley at -0.092 to +0.0006 mm).
TEST(Screening, TruthlessSpinNamesWhatTheFullSearchNames) {
  const Scenario nominal = LoadScenario(kScen + "horyu4_spin.toml", {"attitudes.duration_s=6857"});
  const Scenario truth = ConcealEffects(nominal, {"detector_offset", "dark_offset"});
  Recording rec = Record(truth);
  for (auto& s : rec.sun) s = Eigen::Vector3d(0, 0, 1);
  ASSERT_GT(rec.sun.size(), 6000u);
  DiagnosisOptions screened, full;
  screened.threads = full.threads = 2;
  screened.truthless = full.truthless = true;
  full.screen_above_samples = 0;
  const Diagnosis a = Diagnose(nominal, rec, screened), b = Diagnose(nominal, rec, full);
  ASSERT_EQ(a.effects.size(), 2u) << a.verdict;
  ASSERT_EQ(b.effects.size(), 2u) << b.verdict;
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a.effects[i].name, i == 0 ? "dark_offset" : "detector_offset");
    ASSERT_EQ(a.effects[i].name, b.effects[i].name);
    ASSERT_EQ(a.effects[i].params.size(), b.effects[i].params.size());
    for (size_t j = 0; j < a.effects[i].params.size(); ++j) {
      const FittedParameter &p = a.effects[i].params[j], &q = b.effects[i].params[j];
      EXPECT_LE(std::abs(p.value - q.value), 0.5 * std::hypot(p.sigma, q.sigma))
          << p.key << ": screened " << p.value << " +- " << p.sigma << ", full " << q.value
          << " +- " << q.sigma;
      if (p.key == "effects.detector_offset.dx_mm") {
        EXPECT_TRUE(p.profiled);
        EXPECT_NEAR(p.value, truth.sensor.optics.detector_offset.dx_mm, 2 * p.sigma);
      }
      if (p.key == "effects.detector_offset.dy_mm") {
        EXPECT_NEAR(p.value, truth.sensor.optics.detector_offset.dy_mm, 2 * p.sigma);
      }
    }
  }
  EXPECT_NEAR(a.final.chi2_dof, b.final.chi2_dof, 0.01);
  size_t on_subsample = 0;
  for (const StageCost& s : a.cost)
    if (s.stage.find("on the subsample") != std::string::npos) {
      ++on_subsample;
      EXPECT_LE(s.samples, 1500u) << s.stage;
    }
  EXPECT_GT(on_subsample, 10u);
}

}  // namespace
}  // namespace quadsun
