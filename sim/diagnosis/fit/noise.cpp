#include "sim/diagnosis/fit/noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

namespace quadsun::diagnosis {

double Median(std::vector<double> a) {
  if (a.empty()) return NAN;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return a[a.size() / 2];
}

// Pooled variance of the residuals at repeated sun vectors; 0 when fewer than 10 repeat.
double RepeatSigma(const Data& d, const std::vector<Channels>& model, double dark_V,
                   std::string& method) {
  std::map<std::array<double, 3>, std::vector<size_t>> groups;
  for (size_t k = 0; k < d.sun.size(); ++k)
    groups[{d.sun[k].x(), d.sun[k].y(), d.sun[k].z()}].push_back(k);
  double ss = 0;
  size_t dof = 0, repeated = 0;
  for (const auto& [key, idx] : groups) {
    if (idx.size() < 2) continue;
    ++repeated;
    for (int i = 0; i < 4; ++i) {
      double mean = 0, level = 0;
      for (size_t k : idx) mean += d.y[k][i] - model[k][i], level += d.y[k][i];
      mean /= idx.size();
      if (d.adc && level / idx.size() < dark_V) continue;  // clipped at 0: a biased variance
      for (size_t k : idx) {
        const double r = d.y[k][i] - model[k][i] - mean;
        ss += r * r;
      }
      dof += idx.size() - 1;
    }
  }
  if (repeated < 10 || dof < 20) return 0;
  std::ostringstream m;
  m << "pooled variance of the baseline residuals at " << repeated << " repeated sun vectors ("
    << dof << " degrees of freedom)";
  method = m.str();
  return std::sqrt(ss / dof);
}

// Second differences of baseline residuals along the recording's order.
double SecondDifferenceSigma(const Data& d, const std::vector<Channels>& model, double dark_V,
                             std::string& method) {
  const size_t N = d.sun.size();
  std::vector<double> step(N, NAN);
  for (size_t k = 1; k < N; ++k) {
    const double c = std::clamp(d.sun[k].dot(d.sun[k - 1]), -1.0, 1.0);
    step[k] = std::acos(c);
  }
  std::vector<double> steps(step.begin() + std::min<size_t>(1, N), step.end());
  const double typical = Median(steps);
  std::vector<double> dd;
  for (size_t k = 1; k + 1 < N; ++k) {
    const double a = step[k], b = step[k + 1];
    if (!(a <= 2 * typical && b <= 2 * typical && a >= 0.5 * b && b >= 0.5 * a)) continue;
    for (int i = 0; i < 4; ++i) {
      bool ok = true;
      for (size_t j = k - 1; j <= k + 1; ++j) ok = ok && (!d.adc || d.y[j][i] > dark_V);
      if (!ok) continue;
      auto r = [&](size_t j) { return d.y[j][i] - model[j][i]; };
      dd.push_back(r(k - 1) - 2 * r(k) + r(k + 1));
    }
  }
  if (dd.size() < 20) return 0;
  // A MAD scale first, then the variance of the d within 4 of those scales (the truncated normal's
  // variance is (1 - 2 c phi(c) / (2 Phi(c) - 1)) of the full one, c = 4): as robust to the few
  // triples at kinks, but not biased by the ADC lattice the median of quantised data sits on.
  std::vector<double> a(dd.size());
  for (size_t i = 0; i < dd.size(); ++i) a[i] = std::abs(dd[i]);
  const double s_mad = 1.4826 * Median(a);
  constexpr double c = 4;
  double ss = 0;
  size_t kept = 0;
  for (double v : dd)
    if (std::abs(v) <= c * s_mad) {
      ss += v * v;
      ++kept;
    }
  if (kept < 20 || !(s_mad > 0)) return 0;
  const double truncation = 1 - 2 * c * phi(c) / (2 * Phi(c) - 1);
  std::ostringstream m;
  m << "second differences of the baseline residuals along the recording (" << dd.size()
    << " triples of neighbouring samples; variance within 4 MAD scales, " << dd.size() - kept
    << " outlying triples left out)";
  method = m.str();
  return std::sqrt(ss / kept / truncation / 6.0);
}

}  // namespace quadsun::diagnosis
