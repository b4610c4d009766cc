#pragma once
// Look-up-table baseline: the ratios (x0, y0) tabulated on a rectilinear grid of spot positions
// (the calibration grid), inverted by Newton's method on the bilinear interpolant of each cell.
#include <string>
#include <vector>

namespace quadsun {

struct Lut {
  std::vector<double> xs, ys;  // node positions [mm], strictly increasing
  std::vector<double> rx, ry;  // ratios at nodes, index j * nx + i
  size_t nx() const { return xs.size(); }
  size_t ny() const { return ys.size(); }
  // Bilinear ratios at position (x, y) (clamped to the table) and their Jacobian d(x0,y0)/d(x,y).
  void Forward(double x, double y, double& x0, double& y0, double J[4]) const;
  // Position whose interpolated ratios are (x0, y0); false when outside the table or not converged.
  bool Invert(double x0, double y0, double& x, double& y, int* iterations = nullptr) const;
  std::string Validate() const;
};

}  // namespace quadsun
