// The noise estimators of the diagnosis (sim/diagnosis/fit/noise.h) on residuals whose answer is known
// by hand: pairs of repeats +-delta (pooled sigma delta sqrt 2), and an alternating +-a along a
// path (second differences 4a, sigma = 4a / sqrt(6 c) with c the truncation factor), unchanged by
// a linear trend.
#include "sim/diagnosis/fit/noise.h"

#include <gtest/gtest.h>

#include <cmath>

namespace quadsun::diagnosis {
namespace {

// n samples along alpha_x at equal steps; model 0, so the signals are the residuals.
Data Path(size_t n) {
  Data d;
  for (size_t k = 0; k < n; ++k) {
    d.sun.push_back(SunFromTan(0.001 * double(k), 0.0));
    d.y.push_back({0, 0, 0, 0});
    for (int c = 0; c < 4; ++c) d.use.push_back(1);
  }
  return d;
}

TEST(DiagnosisNoise, RepeatsGiveThePooledVariance) {
  const double delta = 0.0015;
  Data d;
  for (int g = 0; g < 12; ++g)
    for (int rep = 0; rep < 2; ++rep) {
      d.sun.push_back(SunFromTan(0.01 * g, 0.0));
      Channels y;
      for (int i = 0; i < 4; ++i) y[i] = 0.5 + 0.1 * i + (rep ? delta : -delta);
      d.y.push_back(y);
    }
  const std::vector<Channels> model(d.y.size(), Channels{0.5, 0.6, 0.7, 0.8});
  std::string method;
  // Each pair: (r1 - r2)^2 / 2 = 2 delta^2 with one degree of freedom; 48 such.
  EXPECT_NEAR(RepeatSigma(d, model, 0.1, method), delta * std::sqrt(2.0), 1e-15);
  EXPECT_NE(method.find("12 repeated sun vectors (48 degrees of freedom)"), std::string::npos)
      << method;
  // Nine repeated directions are too few.
  Data few = d;
  few.sun.resize(18), few.y.resize(18);
  EXPECT_EQ(RepeatSigma(few, model, 0.1, method), 0.0);
}

TEST(DiagnosisNoise, SecondDifferencesOfAnAlternatingResidual) {
  const double a = 0.001;
  Data d = Path(100);
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i) d.y[k][i] = (k % 2 ? a : -a);
  const std::vector<Channels> model(d.y.size(), Channels{0, 0, 0, 0});
  std::string method;
  const double c = 4, truncation = 1 - 2 * c * phi(c) / (2 * Phi(c) - 1);
  const double expected = std::sqrt(16 * a * a / truncation / 6.0);
  EXPECT_NEAR(SecondDifferenceSigma(d, model, 0.0, method), expected, 1e-12 * expected);
  EXPECT_NE(method.find("392 triples"), std::string::npos) << method;  // 98 per channel
  // A linear trend in the residuals cancels in the second differences.
  Data t = d;
  for (size_t k = 0; k < t.y.size(); ++k)
    for (int i = 0; i < 4; ++i) t.y[k][i] += 0.02 + 0.0003 * double(k) * (i + 1);
  EXPECT_NEAR(SecondDifferenceSigma(t, model, 0.0, method), expected, 1e-9 * expected);
  // A jump in the path (a step over twice the typical) drops the two triples across it.
  Data j = d;
  for (size_t k = 50; k < j.sun.size(); ++k) j.sun[k] = SunFromTan(0.001 * double(k) + 0.01, 0);
  SecondDifferenceSigma(j, model, 0.0, method);
  EXPECT_NE(method.find("384 triples"), std::string::npos) << method;
  // Too few triples.
  EXPECT_EQ(
      SecondDifferenceSigma(Path(6), std::vector<Channels>(6, Channels{0, 0, 0, 0}), 0.0, method),
      0.0);
}

}  // namespace
}  // namespace quadsun::diagnosis
