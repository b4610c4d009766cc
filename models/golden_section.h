#pragma once
// Golden-section search for the minimum of a unimodal f on [a, b]: `iters` reductions of the
// bracket by the golden ratio, one evaluation each; returns the midpoint of the final bracket.
// Used by calibration (k_G, crosstalk k) and the diagnosis (the spin rate of truthless paths).
#include <cmath>

namespace quadsun {

template <class F>
double GoldenMin(F f, double a, double b, int iters = 40) {
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < iters; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace quadsun
