// Row selection (--where, --split) against the rule written in sim/io/row_filter.h, on recordings
// built here with known columns.
#include "sim/io/row_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/sun_angles.h"

namespace quadsun {
namespace {

// A turntable-like recording: `lines` values of alpha_y (and of an aux column beta), `steps` of
// alpha_x, `repeats` samples at each; signals A = row index (to follow rows), t = 0.1 row.
Recording Turntable(int lines, int steps, int repeats) {
  Recording r;
  r.path = "test.csv";
  constexpr double kRad = std::numbers::pi / 180;
  int row = 0;
  for (int j = 0; j < lines; ++j)
    for (int i = 0; i < steps; ++i)
      for (int k = 0; k < repeats; ++k, ++row) {
        const double ax = -4 + i, ay = -3 + 0.5 * j;
        r.sun.push_back(Eigen::Vector3d(std::tan(ax * kRad), std::tan(ay * kRad), 1).normalized());
        r.signals.push_back({double(row), 1, 2, 3});
        r.t_s.push_back(0.1 * row);
        r.line.push_back(row + 2);
        r.aux["beta"].push_back(ay);
      }
  return r;
}

TEST(RowFilter, WhereKeepsExactlyTheRowsTheExpressionAccepts) {
  Recording r = Turntable(5, 9, 2);
  const Recording all = r;
  SelectRows(r, {"abs(alpha_x_deg) <= 2.5 && t >= 1", ""}, SplitRole::kTrain);
  size_t m = 0;
  for (size_t k = 0; k < all.sun.size(); ++k) {
    const double ax = std::atan2(all.sun[k].x(), all.sun[k].z()) * 180 / std::numbers::pi;
    if (!(std::abs(ax) <= 2.5 && all.t_s[k] >= 1)) continue;
    ASSERT_LT(m, r.sun.size());
    // Every column moved together: the signal carries the original row.
    EXPECT_EQ(r.signals[m][0], double(k));
    EXPECT_EQ(r.t_s[m], all.t_s[k]);
    EXPECT_EQ(r.line[m], all.line[k]);
    EXPECT_EQ(r.aux["beta"][m], all.aux.at("beta")[k]);
    EXPECT_EQ(r.sun[m], all.sun[k]);
    ++m;
  }
  EXPECT_EQ(m, r.sun.size());
  // |ax| <= 2.5: 5 of 9 steps, 50 rows; t >= 1 drops rows 0-9 (line 0, steps -4..0), of which
  // steps -2, -1, 0 (6 rows) were in.
  EXPECT_EQ(m, 44u);
}

// The angle columns are the files' own (sim/io/sun_angles.h): a selection by theta_deg keeps
// exactly the samples an error map's or process's radius keeps, even on the boundary.
TEST(RowFilter, AngleColumnsAreTheFilesDefinitionsToTheLastBit) {
  Recording r = Turntable(13, 17, 1);
  const Recording all = r;
  // A radius exactly at one sample's off-axis angle: that sample is on the boundary.
  const double radius = OffAxis_deg(all.sun[40]);
  std::ostringstream e;
  e.precision(17);
  e << "theta_deg <= " << radius;
  SelectRows(r, {e.str(), ""}, SplitRole::kTrain);
  std::vector<Eigen::Vector3d> want;
  for (const auto& s : all.sun)
    if (OffAxis_deg(s) <= radius) want.push_back(s);
  ASSERT_EQ(r.sun.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) EXPECT_EQ(r.sun[k], want[k]);
  Recording x = all;
  std::ostringstream ex;
  ex.precision(17);
  ex << "alpha_x_deg == " << AlphaX_deg(all.sun[5]);
  SelectRows(x, {ex.str(), ""}, SplitRole::kTrain);
  EXPECT_EQ(x.sun.size(), 13u);  // one alpha_x step on every line
}

// A recording's sun vectors carry the digits its file wrote: at 9 significant digits the sample
// meant at alpha_x = 20 deg computes to 20.00000002 deg, and `abs(alpha_x_deg) <= 20` must keep it
// (the angles are rounded to the vectors' resolution, 1e-7 deg at 9 digits).
TEST(RowFilter, WhereAnglesAreRoundedToTheResolutionTheSunVectorsCarry) {
  auto with_digits = [](const Recording& full, int digits) {
    Recording r = full;
    for (auto& s : r.sun)
      for (int i = 0; i < 3; ++i) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.*g", digits, s[i]);
        s[i] = std::strtod(buf, nullptr);
      }
    return r;
  };
  Recording full;
  full.path = "nine_digits.csv";
  constexpr double kRad = std::numbers::pi / 180;
  for (int j = 0; j <= 40; ++j)
    for (int i = 0; i <= 40; ++i) {
      const double ax = -20 + i, ay = -20 + j;
      full.sun.push_back(Eigen::Vector3d(std::tan(ax * kRad), std::tan(ay * kRad), 1).normalized());
      full.signals.push_back({1, 1, 1, 1});
    }
  EXPECT_LE(SunAngleResolution_deg(full.sun), 1e-14);
  const Recording nine = with_digits(full, 9), six = with_digits(full, 6);
  EXPECT_EQ(SunAngleResolution_deg(nine.sun), 1e-7);
  EXPECT_EQ(SunAngleResolution_deg(six.sun), 1e-4);
  // Without the rounding the edge columns fall out: some |alpha| computes above 20 at 9 digits.
  size_t above = 0;
  for (const auto& s : nine.sun) above += std::abs(AlphaX_deg(s)) > 20;
  ASSERT_GT(above, 0u);
  for (const Recording& rec : {nine, six}) {
    Recording r = rec;
    SelectRows(r, {"abs(alpha_x_deg) <= 20 && abs(alpha_y_deg) <= 20", ""}, SplitRole::kTrain);
    EXPECT_EQ(r.sun.size(), full.sun.size());
    r = rec;
    SelectRows(r, {"abs(alpha_x_deg) <= 19 && alpha_y_deg == -20", ""}, SplitRole::kTrain);
    EXPECT_EQ(r.sun.size(), 39u);  // columns -19..19 of the bottom row, exactly
  }
}

// --average-repeats: each run of consecutive samples on one direction is one sample, its columns
// the run's means; the same direction met again later is another run; after --where.
TEST(RowFilter, AverageRepeatsMakesEachRunOnOneDirectionOneSample) {
  Recording r = Turntable(3, 4, 5);
  const Recording all = r;
  RowSelection sel;
  sel.average_repeats = true;
  SelectRows(r, sel, SplitRole::kTrain);
  ASSERT_EQ(r.sun.size(), 12u);
  for (size_t g = 0; g < 12; ++g) {
    EXPECT_EQ(r.sun[g], all.sun[5 * g]);
    EXPECT_DOUBLE_EQ(r.signals[g][0], 5.0 * g + 2);  // rows 5g..5g+4
    EXPECT_DOUBLE_EQ(r.t_s[g], 0.1 * (5.0 * g + 2));
    EXPECT_EQ(r.line[g], all.line[5 * g]);
    EXPECT_DOUBLE_EQ(r.aux["beta"][g], all.aux.at("beta")[5 * g]);
  }
  // Two visits of one direction, apart: two samples.
  Recording twice = Turntable(1, 2, 2);
  twice.sun.push_back(twice.sun[0]);
  twice.signals.push_back({10, 1, 2, 3});
  twice.t_s.push_back(9);
  twice.line.push_back(99);
  twice.aux["beta"].push_back(twice.aux["beta"][0]);
  SelectRows(twice, sel, SplitRole::kTrain);
  ASSERT_EQ(twice.sun.size(), 3u);
  EXPECT_EQ(twice.signals[2][0], 10);
  // After --where: the repeats of the kept directions only.
  Recording w = all;
  sel.where = "t >= 1.05";  // drops rows 0..10: the third run keeps 4 of its 5
  SelectRows(w, sel, SplitRole::kTrain);
  ASSERT_EQ(w.sun.size(), 10u);
  EXPECT_DOUBLE_EQ(w.signals[0][0], (11 + 12 + 13 + 14) / 4.0);
  EXPECT_EQ(sel.Describe(), "--where 't >= 1.05' --average-repeats");
  // Telemetry without sun vectors has no directions to group by.
  Recording tl = Turntable(1, 2, 2);
  tl.has_sun = false;
  sel.where.clear();
  try {
    SelectRows(tl, sel, SplitRole::kTrain);
    ADD_FAILURE() << "averaged repeats without sun vectors";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--average-repeats needs the sun vectors"),
              std::string::npos);
  }
}

TEST(RowFilter, SplitHalvesTheLinesOfAColumnAndEvenOddMeansTrainEvenTestOdd) {
  for (const std::string col : {"beta", "alpha_y_deg"}) {
    Recording even = Turntable(7, 4, 3), odd = even, train = even, test = even;
    const Recording all = even;
    SelectRows(even, {"", "even:" + col}, SplitRole::kTest);
    SelectRows(odd, {"", "odd:" + col}, SplitRole::kTrain);
    SelectRows(train, {"", "even-odd:" + col}, SplitRole::kTrain);
    SelectRows(test, {"", "even-odd:" + col}, SplitRole::kTest);
    EXPECT_EQ(even.sun.size(), 4u * 4 * 3) << col;  // lines 0, 2, 4, 6
    EXPECT_EQ(odd.sun.size(), 3u * 4 * 3) << col;
    EXPECT_EQ(train.signals, even.signals) << col;
    EXPECT_EQ(test.signals, odd.signals) << col;
    // Line of row k = k / 12; even keeps exactly the even lines.
    for (const auto& s : even.signals) EXPECT_EQ((int(s[0]) / 12) % 2, 0) << col;
    for (const auto& s : odd.signals) EXPECT_EQ((int(s[0]) / 12) % 2, 1) << col;
  }
}

TEST(RowFilter, SplitRanksTheLinesLeftByWhere) {
  Recording r = Turntable(6, 3, 1);
  SelectRows(r, {"beta >= -2", "even:beta"}, SplitRole::kTrain);  // lines -2, -1, 0 ... ranked anew
  for (double b : r.aux["beta"]) EXPECT_TRUE(b == -2 || b == -1) << b;
  EXPECT_EQ(r.sun.size(), 6u);
}

std::string ErrorOf(Recording r, const RowSelection& s) {
  try {
    SelectRows(r, s, SplitRole::kTrain);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RowFilter, BadSelectionsAreOneLineNamingTheProblem) {
  const Recording r = Turntable(3, 3, 1);
  EXPECT_NE(ErrorOf(r, {"bta > 0", ""}).find("not a column; the columns are A, B, C, D, t, sun_x"),
            std::string::npos);
  EXPECT_NE(ErrorOf(r, {"beta >", ""}).find("--where 'beta >'"), std::string::npos);
  EXPECT_NE(ErrorOf(r, {"A < 0", ""}).find("keeps none of the 9 samples"), std::string::npos);
  EXPECT_NE(ErrorOf(r, {"", "half:beta"}).find("expected even:COLUMN"), std::string::npos);
  EXPECT_NE(ErrorOf(r, {"", "odd:gamma"}).find("no column 'gamma'"), std::string::npos);
  EXPECT_NE(ErrorOf(r, {"beta == -3", "odd:beta"}).find("has a single line"), std::string::npos);
  EXPECT_EQ(ErrorOf(r, {"", ""}), "");
}

}  // namespace
}  // namespace quadsun
