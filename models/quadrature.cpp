#include "models/quadrature.h"

#include <cmath>
#include <numbers>

namespace quadsun {

void GaussLegendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0.0);
  w.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) {
        p1 = z;
        p0 = 1;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

const SolarDiscRule& GetSolarDiscRule(int radial, int azimuth, double u) {
  thread_local SolarDiscRule rule;
  if (rule.radial == radial && rule.azimuth == azimuth && rule.u == u) return rule;
  rule = SolarDiscRule{radial, azimuth, u, {}};
  std::vector<double> x, w;
  GaussLegendre(radial, x, w);
  double total = 0;
  for (int k = 0; k < radial; ++k) {
    const double phi = std::numbers::pi / 4 * (x[k] + 1);  // [0, pi/2]
    const double wk = std::numbers::pi / 4 * w[k];
    const double rho = std::sin(phi), mu = std::cos(phi);
    const double radial_weight = wk * (1 - u + u * mu) * rho * mu;
    for (int j = 0; j < azimuth; ++j) {
      const double az = 2 * std::numbers::pi * (j + 0.5) / azimuth;
      rule.nodes.push_back({rho, std::cos(az), std::sin(az), radial_weight});
      total += radial_weight;
    }
  }
  for (auto& nd : rule.nodes) nd.weight /= total;
  return rule;
}

}  // namespace quadsun
