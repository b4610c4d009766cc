#pragma once
// Saturation compensation (paper eq. 19-26). Assumptions (paper sec. 2.2.3): 3 or 4 elements lit,
// one element saturated at a time, the unsaturated sum constant and known (U_max), the two
// neighbours of the saturated element receiving equal spurious signals k/2 of its lost signal
// (eq. 18). With U_ABCD = A + B + C + D (eq. 22) and B the saturated element:
//   U_B_satur = (U_max - U_ABCD) / (1 - k)                       (23)
//   A_comp = A - k (U_max - U_ABCD) / (2 (1 - k))                 (24)
//   C_comp = C - k (U_max - U_ABCD) / (2 (1 - k))                 (25)
//   B_comp = B + (U_max - U_ABCD) / (1 - k)                       (26)
// A sample breaking the assumptions (two or more saturated, fewer than 3 lit) is flagged, not
// compensated.
#include <array>
#include <string>

namespace quadsun {

using Channels = std::array<double, 4>;

struct SaturationCompensationParams {
  bool enabled = false;
  double U_max_V = 2.0;  // expected unsaturated sum (calibrated)
  double U_sat_V = 1.7;  // a channel at or above this is saturated (calibrated detection level)
  double k = 0.1;        // crosstalk coefficient of eq. (18) (calibrated)
  double lit_threshold_V = 0.01;  // a channel above this is lit
  bool gap_aware_sum =
      false;              // U_max from the element areas at the estimated position (processor.h)
  double U_full_V = 2.0;  // full-spot signal for gap_aware_sum (calibrated)
  std::string Validate() const;
};

struct CompensationResult {
  Channels signals{};
  int saturated = 0;  // number of saturated channels
  int saturated_channel = -1;
  bool applied = false;  // compensated with eq. (24)-(26)
  bool assumptions_fail = false;
};

CompensationResult CompensateSaturation(const SaturationCompensationParams& p, const Channels& s);

}  // namespace quadsun
