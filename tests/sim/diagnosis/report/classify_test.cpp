// The verdict's decision (sim/diagnosis/report/classify.h) driven by synthetic scores: each rule, and the
// cases where a description must not win and where it must.
#include "sim/diagnosis/report/classify.h"

#include <gtest/gtest.h>

namespace quadsun::diagnosis {
namespace {

constexpr double kM = 47560;  // entries: the real turntable recording's 11 890 samples x 4

// A decisive library effect (97 % of the mismatch) beside a description of the nominal residual
// with 676 coefficients that scores better held out: the effect is found all the same.
TEST(Classify, DecisiveEffectIsFoundWhateverADescriptionScores) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.97, 0.02};
  in.final_described = {true, 2.1e5, 1 + 2 + 5 + 676};
  in.nominal_described = {true, 1.0e5, 1 + 676};
  const Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kFound);
  EXPECT_EQ(c.found, (std::vector<bool>{true, false}));
  EXPECT_FALSE(c.nominal_signatures);
}

// After a decisive inversion (98 %) an effect that removes 1 % of the nominal's mismatch is found
// when, like with like, the final model and its description beat the decisive effect's model and
// its own; not when they do not.
TEST(Classify, EffectsAfterADecisiveOneAreFoundWhenTheyBeatItsDescription) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.98, 0.01};
  in.final_described = {true, 4.8e4, 1 + 1 + 3 + 14};
  in.decisive_described = {true, 6.0e4, 1 + 1 + 14 + 169};
  Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kFound);
  EXPECT_EQ(c.found, (std::vector<bool>{true, true}));
  in.decisive_described = {true, 4.8e4, 1 + 1 + 14};  // as good with three fewer parameters
  c = Classify(in);
  EXPECT_EQ(c.found, (std::vector<bool>{true, false}));
  in.decisive_described = {};  // not computed
  c = Classify(in);
  EXPECT_EQ(c.found, (std::vector<bool>{true, false}));
}

// An effect found beside the description (crosstalk beside a dominating glint: 0.5 % of the
// mismatch, described_gain > 0) is found as a decisive one is, although the decisive effect's
// model and its own description score better than the final's; without the mark it is partial.
TEST(Classify, AnEffectEarnedBesideTheDescriptionIsFound) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.986, 0.005};
  in.earned = {false, true};
  in.final_described = {true, 5.0e4, 1 + 1 + 1 + 144};
  in.decisive_described = {true, 4.0e4, 1 + 1 + 36};
  Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kFound);
  EXPECT_EQ(c.found, (std::vector<bool>{true, true}));
  in.earned = {false, false};
  c = Classify(in);
  EXPECT_EQ(c.found, (std::vector<bool>{true, false}));
  // Earned without a decisive effect: found, and the tier is found.
  in.mismatch_removed = {0.3};
  in.earned = {true};
  in.decisive_described = {};
  c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kFound);
  EXPECT_EQ(c.found, (std::vector<bool>{true}));
}

// Partial fits (30 % and 20 %) that a description of the nominal residual models better, like with
// like and after the parameter margin: the description replaces them.
TEST(Classify, DescriptionReplacesPartialFitsItBeats) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.3, 0.2};
  in.final_described = {true, 9.0e4, 1 + 4 + 16};
  in.nominal_described = {true, 5.0e4, 1 + 36};
  const Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kDescribed);
  EXPECT_EQ(c.found, (std::vector<bool>{false, false}));
  EXPECT_TRUE(c.nominal_signatures);
}

// The same description, held out no better than the partial fits once its extra coefficients are
// paid for (ln M each): the partial fits stay, the final model's remainder described.
TEST(Classify, DescriptionWithoutHeldOutGainDoesNotReplace) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.3};
  in.final_described = {true, 5.0e4, 1 + 2 + 16};
  // 600 more coefficients, 1000 lower held-out chi^2: under 600 ln M ~ 6460.
  in.nominal_described = {true, 4.9e4, 1 + 616};
  const Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kPartial);
  EXPECT_FALSE(c.nominal_signatures);
  // No description of the nominal model at all: partial.
  in.nominal_described = {};
  EXPECT_EQ(Classify(in).tier, Tier::kPartial);
}

// A library fit at the noise is explained, whatever the scores; with nothing named and nothing
// described, unexplained; with a description only, described.
TEST(Classify, LibraryFitAtTheNoiseIsExplained) {
  ClassifyInputs in;
  in.entries = kM;
  in.fits = true;
  in.mismatch_removed = {0.5, 0.99};
  in.nominal_described = {true, 1, 1};
  const Classification c = Classify(in);
  EXPECT_EQ(c.tier, Tier::kExplained);
  EXPECT_EQ(c.found, (std::vector<bool>{true, true}));
  ClassifyInputs none;
  none.entries = kM;
  EXPECT_EQ(Classify(none).tier, Tier::kUnexplained);
  none.final_described = {true, 5e4, 20};
  EXPECT_EQ(Classify(none).tier, Tier::kDescribed);
  EXPECT_FALSE(Classify(none).nominal_signatures);  // the final model is the nominal one
}

// The decisive threshold is the policy's: 0.9 by default, an effect at 0.89 is partial.
TEST(Classify, DecisiveThresholdIsThePolicys) {
  ClassifyInputs in;
  in.entries = kM;
  in.mismatch_removed = {0.89};
  in.final_described = {true, 5e4, 30};
  EXPECT_EQ(Classify(in).tier, Tier::kPartial);
  ClassifyPolicy lax;
  lax.decisive = 0.85;
  EXPECT_EQ(Classify(in, lax).tier, Tier::kFound);
}

}  // namespace
}  // namespace quadsun::diagnosis
