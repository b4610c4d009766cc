#pragma once
// The verdict's decision as a pure step: from the scores the search produced to a tier, the named
// effects found, and whose signatures describe what is left (docs/diagnosis_signatures.md, "The verdict").
// Nothing here calls back into the search; the words (verdict.cpp) and the report (report.cpp)
// follow from its result.
//
// Rules, in order:
//  1. The final model fits to the noise (`fits`): explained, every named effect found.
//  2. A named effect that removes at least `decisive` of the mismatch is found, whatever a
//     description of the nominal model's residual scores; the others are partial, and what the
//     final model leaves is described by its own signatures -- unless compared like with like
//     they earn their place: the final model plus its signatures against the decisive effects'
//     model (the others left out, refitted) plus its own, scored as in rule 3. A decisive
//     inversion leaves a small share of the mismatch for the rest, so a share cannot tell; the
//     held-out score can.
//     An effect named beside the description (`earned`: it lowered the described score of the
//     final model, compared like with like) is found as a decisive one is.
//  3. Without a decisive effect the description replaces the partial fits only when compared like
//     with like: the nominal model plus its signatures against the final model plus its own, each
//     scored as its held-out chi^2 (whole-region blocks) plus ln(M) per fitted parameter (G, the
//     effects', the signatures' coefficients), so that the margin favours fewer parameters.
#include <vector>

#include "sim/diagnosis/policy.h"

namespace quadsun::diagnosis {

// A model plus the signatures of what it leaves, as the classification sees it.
struct DescribedScore {
  bool any = false;          // signatures were found
  double chi2_held_out = 0;  // the model's chi^2 less the signatures' held-out gains
  double parameters = 0;     // fitted: the model's (G, the effects') and the signatures'
};

struct ClassifyPolicy {
  // Share of the mismatch a named effect removes to be found with a remainder.
  double decisive = kPolicy.decisive;
};

struct ClassifyInputs {
  bool fits = false;                     // final chi^2/dof within the noise limit, no region left
  std::vector<double> mismatch_removed;  // per named effect, in the order named
  std::vector<bool> earned;              // per named effect: named beside the description
  double entries = 0;                    // M, the used entries (ln M per parameter)
  DescribedScore final_described;        // the final model plus its remainder's signatures
  DescribedScore nominal_described;      // the nominal model (G) plus its own signatures
  // The decisive effects' model plus its own signatures (rule 2; `any` false: not computed).
  DescribedScore decisive_described;
};

enum class Tier {
  kExplained,    // the final model fits to the noise: every named effect found
  kFound,        // decisive effects found, the remainder described (or not) by signatures
  kPartial,      // no decisive effect: named effects partial, the final model's remainder described
  kDescribed,    // no library effect kept: the recording described by signatures of the nominal
  kUnexplained,  // nothing named, nothing described
};
const char* TierName(Tier t);  // "explained", "found", ...

struct Classification {
  Tier tier = Tier::kUnexplained;
  std::vector<bool> found;          // per named effect
  bool nominal_signatures = false;  // the signatures reported are the nominal model's
};

Classification Classify(const ClassifyInputs& in, const ClassifyPolicy& policy = {});

// A described model's score, the quantity rules 2 and 3 compare (lower is better): its held-out
// chi^2 plus ln(M) per fitted parameter, M the used entries.
double DescribedTotal(const DescribedScore& s, double entries);

}  // namespace quadsun::diagnosis
