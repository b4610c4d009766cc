#pragma once
// Seeded random and adversarial spot cases shared by the geometry tests and benchmarks.
#include <cmath>
#include <string>
#include <vector>

#include "geometry/detector_layout.h"
#include "tests/test_utils/tolerances.h"

namespace quadsun::test {

struct DiscCase {
  std::string regime;
  DetectorLayout layout;
  double cx, cy, r;
};

// A layout whose grid lines are exactly representable (dyadic): +-0.0625, +-1.5625.
inline DetectorLayout DyadicLayout() { return DetectorLayout{1.5, 0.125}; }

// Adversarial cases built from exactly representable numbers.
inline std::vector<DiscCase> AdversarialDiscCases() {
  const DetectorLayout L = DyadicLayout();
  const double hg = 0.0625, hs = 1.5625;
  std::vector<DiscCase> c;
  c.push_back({"inside one element", L, 0.8125, 0.8125, 0.25});
  c.push_back({"centred", L, 0.0, 0.0, 0.5});
  c.push_back({"tangent to inner edge (outside)", L, hg + 0.5, 0.8125, 0.5});
  c.push_back({"tangent to inner edge (inside gap)", L, 0.0, 0.8125, hg});
  c.push_back({"tangent to outer edge", L, hs - 0.5, 0.8125, 0.5});
  c.push_back({"tangent to outer edge from outside", L, hs + 0.5, 0.0, 0.5});
  // corner at distance exactly r (3-4-5 triangle, scaled by 1/8)
  c.push_back({"tangent to inner corner", L, hg + 0.375, hg + 0.5, 0.625});
  c.push_back({"tangent to outer corner", L, hs + 0.375, hs + 0.5, 0.625});
  c.push_back({"fully outside", L, 5.0, -4.0, 0.5});
  c.push_back({"larger than detector", L, 0.125, -0.25, 5.0});
  c.push_back({"detector inside spot, tangent", L, 0.0, 0.0, std::sqrt(2.0) * hs});
  c.push_back({"zero gap", DetectorLayout{1.5, 0.0}, 0.1, -0.2, 0.5});
  c.push_back({"zero gap centred", DetectorLayout{1.5, 0.0}, 0.0, 0.0, 0.5});
  c.push_back({"r -> 0 on gap line", L, hg, 0.3, 1e-9});
  c.push_back({"r -> 0 on corner", L, hg, hg, 1e-12});
  c.push_back({"r -> 0 inside element", L, 1.0, 1.0, 1e-15});
  c.push_back({"huge gap", DetectorLayout{1.0, 2.0}, 0.3, 0.7, 0.9});
  c.push_back({"tiny gap", DetectorLayout{1.0, 1e-9}, 1e-10, -2e-10, 0.4});
  c.push_back({"spot spans gap exactly", L, 0.0, 0.8125, hg});
  c.push_back({"centre on corner of element", L, hg, hg, 0.5});
  return c;
}

// Seeded random cases over scales: radius 10^[-6, 1] mm, centre within +-3 detector sizes.
inline std::vector<DiscCase> RandomDiscCases(uint64_t seed, int n) {
  auto rng = SeededRng(seed);
  std::vector<DiscCase> c;
  for (int i = 0; i < n; ++i) {
    DetectorLayout L{Uniform(rng, 0.2, 3.0), Uniform(rng, 0.0, 0.3)};
    const double r = std::pow(10.0, Uniform(rng, -6.0, 1.0));
    const double span = 1.5 * L.HalfSize() + r;
    // Half of the cases near a grid line, to exercise cuts at every scale.
    double cx = Uniform(rng, -span, span), cy = Uniform(rng, -span, span);
    if (i % 2 == 0) {
      const auto lines = L.Lines();
      cx = lines[rng() % 4] + Uniform(rng, -1.2 * r, 1.2 * r);
      if (i % 4 == 0) cy = lines[rng() % 4] + Uniform(rng, -1.2 * r, 1.2 * r);
    }
    c.push_back({"random", L, cx, cy, r});
  }
  return c;
}

}  // namespace quadsun::test
