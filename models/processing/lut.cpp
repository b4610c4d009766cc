#include "models/processing/lut.h"

#include <algorithm>
#include <cmath>

namespace quadsun {
namespace {

// Cell index and local coordinate t in [0, 1] for v in nodes (clamped).
void Locate(const std::vector<double>& nodes, double v, size_t& i, double& t) {
  const size_t n = nodes.size();
  if (v <= nodes.front()) {
    i = 0;
  } else if (v >= nodes.back()) {
    i = n - 2;
  } else {
    i = static_cast<size_t>(std::upper_bound(nodes.begin(), nodes.end(), v) - nodes.begin()) - 1;
    i = std::min(i, n - 2);
  }
  t = std::clamp((v - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0, 1.0);
}

}  // namespace

std::string Lut::Validate() const {
  if (xs.size() < 2 || ys.size() < 2)
    return "look-up table needs at least 2 x 2 calibration grid nodes";
  if (rx.size() != nx() * ny() || ry.size() != nx() * ny()) return "look-up table size mismatch";
  for (size_t i = 1; i < xs.size(); ++i)
    if (!(xs[i] > xs[i - 1])) return "look-up table x nodes must increase";
  for (size_t j = 1; j < ys.size(); ++j)
    if (!(ys[j] > ys[j - 1])) return "look-up table y nodes must increase";
  return "";
}

void Lut::Forward(double x, double y, double& x0, double& y0, double J[4]) const {
  size_t i, j;
  double u, v;
  Locate(xs, x, i, u);
  Locate(ys, y, j, v);
  const size_t n = nx();
  auto at = [&](const std::vector<double>& t, size_t a, size_t b) { return t[b * n + a]; };
  const double hx = xs[i + 1] - xs[i], hy = ys[j + 1] - ys[j];
  for (int k = 0; k < 2; ++k) {
    const auto& t = k == 0 ? rx : ry;
    const double f00 = at(t, i, j), f10 = at(t, i + 1, j), f01 = at(t, i, j + 1),
                 f11 = at(t, i + 1, j + 1);
    const double f = (1 - u) * (1 - v) * f00 + u * (1 - v) * f10 + (1 - u) * v * f01 + u * v * f11;
    const double fu = ((1 - v) * (f10 - f00) + v * (f11 - f01)) / hx;
    const double fv = ((1 - u) * (f01 - f00) + u * (f11 - f10)) / hy;
    (k == 0 ? x0 : y0) = f;
    J[2 * k] = fu;
    J[2 * k + 1] = fv;
  }
}

bool Lut::Invert(double x0, double y0, double& x, double& y, int* iterations) const {
  // Start from the centre, Newton with clamping to the table.
  x = 0.5 * (xs.front() + xs.back());
  y = 0.5 * (ys.front() + ys.back());
  for (int it = 1; it <= 50; ++it) {
    double fx, fy, J[4];
    Forward(x, y, fx, fy, J);
    const double det = J[0] * J[3] - J[1] * J[2];
    if (!(std::abs(det) > 0)) return false;
    const double rx_ = fx - x0, ry_ = fy - y0;
    const double dx = (J[3] * rx_ - J[1] * ry_) / det, dy = (-J[2] * rx_ + J[0] * ry_) / det;
    x = std::clamp(x - dx, xs.front(), xs.back());
    y = std::clamp(y - dy, ys.front(), ys.back());
    if (iterations) *iterations = it;
    if (std::abs(dx) < 1e-10 && std::abs(dy) < 1e-10) {
      Forward(x, y, fx, fy, J);
      return std::abs(fx - x0) < 1e-9 && std::abs(fy - y0) < 1e-9;
    }
  }
  return false;
}

}  // namespace quadsun
