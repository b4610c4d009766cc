#include "sim/diagnosis/report/classify.h"

#include <algorithm>
#include <cmath>

namespace quadsun::diagnosis {

const char* TierName(Tier t) {
  switch (t) {
    case Tier::kExplained:
      return "explained";
    case Tier::kFound:
      return "found";
    case Tier::kPartial:
      return "partial";
    case Tier::kDescribed:
      return "described";
    case Tier::kUnexplained:
      return "unexplained";
  }
  return "";
}

double DescribedTotal(const DescribedScore& s, double entries) {
  return s.chi2_held_out + std::log(std::max(entries, 2.0)) * s.parameters;
}

Classification Classify(const ClassifyInputs& in, const ClassifyPolicy& policy) {
  Classification c;
  const size_t n = in.mismatch_removed.size();
  if (in.fits) {
    c.tier = Tier::kExplained;
    c.found.assign(n, true);
    return c;
  }
  c.found.assign(n, false);
  bool decisive = false;
  for (size_t i = 0; i < n; ++i)
    if (in.mismatch_removed[i] >= policy.decisive || (i < in.earned.size() && in.earned[i]))
      c.found[i] = true, decisive = true;
  auto score = [&](const DescribedScore& s) { return DescribedTotal(s, in.entries); };
  if (decisive) {
    c.tier = Tier::kFound;
    if (in.decisive_described.any && in.final_described.any &&
        score(in.final_described) < score(in.decisive_described))
      c.found.assign(n, true);
    return c;
  }
  if (n == 0) {
    c.tier = in.final_described.any ? Tier::kDescribed : Tier::kUnexplained;
    return c;
  }
  if (in.nominal_described.any && score(in.nominal_described) < score(in.final_described)) {
    c.tier = Tier::kDescribed;
    c.nominal_signatures = true;
    return c;
  }
  c.tier = Tier::kPartial;
  return c;
}

}  // namespace quadsun::diagnosis
