#pragma once
// Product quadrature over the solar disc with linear limb darkening (see models/optics.h).
// Nodes in normalised disc coordinates: rho = sin(phi_k) with phi_k the Gauss-Legendre nodes on
// [0, pi/2]; azimuths 2 pi (j + 1/2) / N_az. Weights include I(mu) rho drho dazimuth and sum to 1.
#include <vector>

namespace quadsun {

struct DiscNode {
  double rho, cos_az, sin_az, weight;
};
struct SolarDiscRule {
  int radial = 0, azimuth = 0;
  double u = 0;
  std::vector<DiscNode> nodes;
};

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n, double precision).
void GaussLegendre(int n, std::vector<double>& x, std::vector<double>& w);
// The rule for (radial, azimuth, u); cached per thread.
const SolarDiscRule& GetSolarDiscRule(int radial, int azimuth, double u);

}  // namespace quadsun
