// Characterisation table: measured error of the closed form (geometry/disc_area.h) against the
// __float128 reference, per geometric regime, in units of pi r^2. The printed table is mirrored in
// docs/geometry.md; each row must stay under the 1e-12 contract of issue 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "geometry/disc_area.h"
#include "geometry/reference.h"
#include "tests/test_utils/geometry_cases.h"

namespace quadsun {
namespace {

struct Regime {
  const char* name;
  std::function<test::DiscCase(std::mt19937_64&)> make;
};

std::vector<Regime> Regimes() {
  using test::Uniform;
  const DetectorLayout L{1.45, 0.1};
  const auto lines = L.Lines();
  return {
      {"inside one element",
       [=](auto& g) {
         const double r = Uniform(g, 0.01, 0.6);
         return test::DiscCase{"", L, Uniform(g, 0.05 + r, 1.5 - r), Uniform(g, 0.05 + r, 1.5 - r),
                               r};
       }},
      {"edge cut",
       [=](auto& g) {
         const double r = Uniform(g, 0.2, 0.6);
         return test::DiscCase{"", L, lines[2] + Uniform(g, -0.9, 0.9) * r, 0.8, r};
       }},
      {"corner cut",
       [=](auto& g) {
         const double r = Uniform(g, 0.2, 0.6);
         return test::DiscCase{"", L, Uniform(g, -0.3, 0.3), Uniform(g, -0.3, 0.3), r};
       }},
      {"near tangent (1e-9 r)",
       [=](auto& g) {
         const double r = Uniform(g, 0.2, 0.6);
         return test::DiscCase{"", L, lines[2] + r * (1 + Uniform(g, -1e-9, 1e-9)), 0.8, r};
       }},
      {"near corner tangent",
       [=](auto& g) {
         const double r = Uniform(g, 0.2, 0.6), a = Uniform(g, 0.1, 1.4);
         const double k = r * (1 + Uniform(g, -1e-9, 1e-9));
         return test::DiscCase{"", L, lines[2] + k * std::cos(a), lines[2] + k * std::sin(a), r};
       }},
      {"outer edge cut",
       [=](auto& g) {
         const double r = Uniform(g, 0.2, 0.6);
         return test::DiscCase{"", L, lines[3] + Uniform(g, -r, r), Uniform(g, -1, 1), r};
       }},
      {"r -> 0 (1e-9..1e-6 mm) on a line",
       [=](auto& g) {
         const double r = std::pow(10.0, Uniform(g, -9, -6));
         return test::DiscCase{"", L, lines[1] + Uniform(g, -r, r), lines[2] + Uniform(g, -r, r),
                               r};
       }},
      {"larger than detector",
       [=](auto& g) {
         const double r = Uniform(g, 2.2, 10);
         return test::DiscCase{"", L, Uniform(g, -1, 1), Uniform(g, -1, 1), r};
       }},
      {"zero gap",
       [=](auto& g) {
         const double r = Uniform(g, 0.1, 0.7);
         return test::DiscCase{"", DetectorLayout{1.45, 0.0}, Uniform(g, -0.5, 0.5),
                               Uniform(g, -0.5, 0.5), r};
       }},
  };
}

TEST(GeometryCharacterisation, ErrorPerRegimeUnderContract) {
  std::printf("%-36s %12s %12s\n", "regime", "max|err|/pi r^2", "max|sum-pi r^2|/pi r^2");
  for (const auto& reg : Regimes()) {
    auto g = test::SeededRng(12345);
    double worst = 0, worst_sum = 0;
    for (int k = 0; k < 2000; ++k) {
      const test::DiscCase c = reg.make(g);
      const SpotPieces p = DiscPieces(c.cx, c.cy, c.r, c.layout);
      const SpotPieces ref = ReferencePieces(DiscSpot{c.cx, c.cy, c.r}, c.layout);
      const double disc = DiscArea(c.r);
      for (int i = 0; i < kNumPieces; ++i)
        worst = std::max(worst, std::abs(p.area_mm2[i] - ref.area_mm2[i]) / disc);
      worst_sum = std::max(worst_sum, std::abs(p.Sum() - disc) / disc);
    }
    std::printf("%-36s %12.2e %12.2e\n", reg.name, worst, worst_sum);
    EXPECT_LT(worst, test::kAreaRelTol) << reg.name;
    EXPECT_LT(worst_sum, test::kAreaRelTol) << reg.name;
  }
}

}  // namespace
}  // namespace quadsun
