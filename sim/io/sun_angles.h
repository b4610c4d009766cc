#pragma once
// The angles of a sun vector in the sensor frame (+z boresight) that every file and statistic
// uses: the recording readers' row filter (--where), the sweeps' alpha columns, the error maps'
// radius. One definition, so a selection by angle and a file's angle columns round alike.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace quadsun {

// alpha_x, alpha_y [deg] of a sun vector: atan(sx/sz), atan(sy/sz).
inline double AlphaX_deg(const Eigen::Vector3d& s) {
  return std::atan2(s.x(), s.z()) * 180 / std::numbers::pi;
}
inline double AlphaY_deg(const Eigen::Vector3d& s) {
  return std::atan2(s.y(), s.z()) * 180 / std::numbers::pi;
}
// Off-axis angle theta [deg] of a sun vector: acos(sz).
inline double OffAxis_deg(const Eigen::Vector3d& s) {
  return std::acos(std::clamp(s.z(), -1.0, 1.0)) * 180 / std::numbers::pi;
}

}  // namespace quadsun
