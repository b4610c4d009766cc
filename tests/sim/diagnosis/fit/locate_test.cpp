// The locator (sim/diagnosis/fit/locate.h) on residuals made by hand: exactly +-sigma everywhere
// (nothing located), one channel at +-2 sigma (that channel and nothing else), a burst of 4 sigma
// in a known stretch of time (that stretch, in the recording's seconds).
#include "sim/diagnosis/fit/locate.h"

#include <gtest/gtest.h>

#include <cmath>

namespace quadsun::diagnosis {
namespace {

constexpr double kSigma = 0.002;

// 200 samples on a 20 x 10 grid within a few degrees, one second apart; the model 1 V on every
// channel (a level that does not vary: no level bands), residuals +-sigma alternating.
Data Recording(std::vector<Channels>& model, std::vector<Eigen::Vector3d>& dirs) {
  Data d;
  d.sigma = kSigma;
  for (int k = 0; k < 200; ++k) {
    dirs.push_back(SunFromTan(0.004 * (k % 20) - 0.04, 0.006 * (k / 20) - 0.03));
    model.push_back({1, 1, 1, 1});
    const double r = (k % 2 ? 1 : -1) * kSigma;
    d.y.push_back({1 + r, 1 - r, 1 + r, 1 - r});
    d.t.push_back(k);
    d.at.push_back({double(k), 20});
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
  }
  d.sun = dirs;
  d.M = d.use.size();
  return d;
}

TEST(DiagnosisLocate, NoiseAloneLocatesNothing) {
  std::vector<Channels> model;
  std::vector<Eigen::Vector3d> dirs;
  const Data d = Recording(model, dirs);
  ResidualMap map;
  EXPECT_TRUE(Locate(d, dirs, model, 2.0, map).empty());
  EXPECT_EQ(map.dims, 2);
  for (double v : map.value)
    if (!std::isnan(v)) {
      EXPECT_NEAR(v, 1.0, 1e-12);
    }
}

// Channel C at +-2 sigma: its chi^2 per entry is 4, z = 3 / sqrt(2 / 200) = 42; the map's cells
// reach sqrt(7 / 4) = 1.3 sigma, under the 3 sigma of a hot cell; the time bins 1.75, under theirs.
TEST(DiagnosisLocate, OneChannelOffIsThatChannel) {
  std::vector<Channels> model;
  std::vector<Eigen::Vector3d> dirs;
  Data d = Recording(model, dirs);
  for (size_t k = 0; k < d.y.size(); ++k) d.y[k][2] = 1 + 2 * (d.y[k][2] - 1);
  ResidualMap map;
  const std::vector<Region> r = Locate(d, dirs, model, 2.0, map);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].kind, RegionKind::kChannel);
  EXPECT_EQ(r[0].channel, 'C');
  EXPECT_NEAR(r[0].significance, 3 / std::sqrt(2.0 / 200), 1e-9);
  EXPECT_NE(r[0].text.find("residual RMS 2 sigma"), std::string::npos) << r[0].text;
}

// Samples 100-119 at +4 sigma on every channel: time bins 10 and 11 of 20 over t = 0-199 s, so the
// time region is t = 99.5-119.4 s with an RMS of exactly 4 sigma.
TEST(DiagnosisLocate, ABurstInTimeIsThatStretch) {
  std::vector<Channels> model;
  std::vector<Eigen::Vector3d> dirs;
  Data d = Recording(model, dirs);
  for (size_t k = 100; k < 120; ++k)
    for (int i = 0; i < 4; ++i) d.y[k][i] = 1 + 4 * kSigma;
  ResidualMap map;
  const std::vector<Region> r = Locate(d, dirs, model, 2.0, map);
  int time_regions = 0;
  for (const Region& g : r) {
    if (g.kind != RegionKind::kTime) continue;
    ++time_regions;
    EXPECT_NE(g.text.find("t 99.5-119.4 s"), std::string::npos) << g.text;
    EXPECT_NEAR(g.significance, 4.0, 1e-12);
  }
  EXPECT_EQ(time_regions, 1);
}

}  // namespace
}  // namespace quadsun::diagnosis
