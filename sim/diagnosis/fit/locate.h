#pragma once
// Where the recording and the model disagree (sim/diagnosis/diagnosis.h, step 2): per channel,
// against signal level, over attitude (a 15 x 15 map over alpha_x, alpha_y) and over time.
#include <Eigen/Core>
#include <vector>

#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

// Per-sample RMS residual / sigma binned over the attitude of `dirs`.
ResidualMap MakeMap(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                    const std::vector<Channels>& model, int n = 15);

// The regions, most significant first (whatever their kind); `map` receives the attitude map.
std::vector<Region> Locate(const Data& d, const std::vector<Eigen::Vector3d>& dirs,
                           const std::vector<Channels>& model, double G, ResidualMap& map);

}  // namespace quadsun::diagnosis
