// The screening subsample of a selection round (sim/diagnosis/fit/samples.h, ScreeningSamples) on
// synthetic scores: its size, order and determinism, each of its parts (evenly spaced, the
// brightest, the field's edge, the worst direction cells), and that no sample is chosen for its
// own residual alone.
#include "sim/diagnosis/fit/samples.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace quadsun::diagnosis {
namespace {

// A 60 x 60 raster of directions over +-10 deg, signals growing to one bright sample.
struct Synthetic {
  Data d;
  std::vector<double> misfit;
  std::vector<Eigen::Vector3d> directions;
};
Synthetic Raster() {
  Synthetic s;
  const int n = 60;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double tx = std::tan((-10 + 20.0 * i / (n - 1)) * M_PI / 180);
      const double ty = std::tan((-10 + 20.0 * j / (n - 1)) * M_PI / 180);
      s.directions.push_back(Eigen::Vector3d(tx, ty, 1).normalized());
      const double level = 0.5 + 0.001 * ((i * 7 + j * 13) % 97);
      s.d.y.push_back({level, level, level, level});
      s.misfit.push_back(1.0);
    }
  return s;
}

TEST(ScreeningSamples, SizeOrderAndDeterminism) {
  const Synthetic s = Raster();
  const std::vector<size_t> a = ScreeningSamples(s.d, s.misfit, s.directions, 400);
  EXPECT_LE(a.size(), 400u);
  EXPECT_GE(a.size(), 250u);  // five eighths at least, whatever overlaps
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::adjacent_find(a.begin(), a.end()), a.end());
  EXPECT_EQ(a, ScreeningSamples(s.d, s.misfit, s.directions, 400));
  // Evenly spaced: the whole recording order covered.
  EXPECT_LT(a.front(), s.d.y.size() / 16);
  EXPECT_GT(a.back(), s.d.y.size() - s.d.y.size() / 16);
}

TEST(ScreeningSamples, TakesTheBrightestTheEdgeAndTheWorstCells) {
  Synthetic s = Raster();
  const size_t bright = 1234, corner = 0;  // (-10, -10) deg: farthest off axis, with its 3 peers
  s.d.y[bright] = {1.9, 0.2, 0.2, 0.2};
  // A cell where the model misses: directions near (5, 5) deg.
  std::vector<size_t> bad;
  for (size_t k = 0; k < s.directions.size(); ++k) {
    const double ax = std::atan(s.directions[k].x() / s.directions[k].z()) * 180 / M_PI;
    const double ay = std::atan(s.directions[k].y() / s.directions[k].z()) * 180 / M_PI;
    if (std::abs(ax - 5) < 0.6 && std::abs(ay - 5) < 0.6) s.misfit[k] = 50, bad.push_back(k);
  }
  ASSERT_GE(bad.size(), 8u);
  const std::vector<size_t> a = ScreeningSamples(s.d, s.misfit, s.directions, 400);
  auto has = [&](size_t k) { return std::binary_search(a.begin(), a.end(), k); };
  EXPECT_TRUE(has(bright));
  EXPECT_TRUE(has(corner));
  size_t in_bad = 0;
  for (size_t k : bad) in_bad += has(k);
  EXPECT_GE(in_bad, bad.size() / 2) << "the worst cell's samples are taken";
}

TEST(ScreeningSamples, NoSampleIsChosenForItsOwnResidual) {
  // A region where the model misses (16 cells around (5, 5) deg) and, elsewhere, one sample with a
  // residual 20 times the others': the worst cells are the region's, and the lone sample is not
  // taken for its own residual (the cells are ranked by their mean over ~14 samples).
  Synthetic s = Raster();
  for (size_t k = 0; k < s.directions.size(); ++k) {
    const double ax = std::atan(s.directions[k].x() / s.directions[k].z()) * 180 / M_PI;
    const double ay = std::atan(s.directions[k].y() / s.directions[k].z()) * 180 / M_PI;
    if (std::abs(ax - 5) < 2.5 && std::abs(ay - 5) < 2.5) s.misfit[k] = 50;
  }
  const std::vector<size_t> before = ScreeningSamples(s.d, s.misfit, s.directions, 400);
  size_t lone = 1801;  // near (-4, 0) deg, outside the region
  while (std::binary_search(before.begin(), before.end(), lone)) ++lone;
  s.misfit[lone] = 20;
  const std::vector<size_t> after = ScreeningSamples(s.d, s.misfit, s.directions, 400);
  EXPECT_FALSE(std::binary_search(after.begin(), after.end(), lone));
  EXPECT_EQ(after, before);
}

}  // namespace
}  // namespace quadsun::diagnosis
