#pragma once
// Flight algorithms, step 1: ratios of the four signals (paper eq. 1-2)
//   x0 = ((B + C) - (A + D)) / S,   y0 = ((A + B) - (C + D)) / S,   S = A + B + C + D.
// A centred spot gives x0 = y0 = 0; a spot on B and C only gives x0 = 1. The quadrant's and the
// pin-cushion PSD's; a duo- or tetra-lateral PSD (A, B, C, D = X1, X2, Y1, Y2, models/detector.h)
// has its own (RatioFormula::kLateral):
//   x0 = (B - A) / (A + B),   y0 = (D - C) / (C + D),   S = A + B + C + D.
#include <array>

#include "models/detector.h"

namespace quadsun {

using Channels = std::array<double, 4>;  // A, B, C, D

struct Ratios {
  double x0 = 0, y0 = 0, sum = 0;
  bool valid = false;  // S > 0 and finite
};

Ratios ComputeRatios(const Channels& s, RatioFormula f = RatioFormula::kQuadrant);

// Gap-corrected ratios (paper eq. 3-5 with eq. 12): the signal lost in each gap piece is estimated
// from the exact areas at the current spot-position estimate,
//   G_i = S_Gi / k_G * (A + B + C + D) / (S_A + S_B + S_C + S_D),
// and added to the side it belongs to:
//   x0 = ((B + C + G_BC) - (A + D + G_DA)) / (S + G_all),
//   y0 = ((A + B + G_AB) - (C + D + G_CD)) / (S + G_all),
// G_all the lost signal of all five gap pieces (the paper's G_ABCD in the denominators; the text
// garbles it as G_ADD). The strips AB and CD have no x lever arm (they straddle x = 0), nor BC and
// DA a y one, so they enter only the denominator of the other ratio.
struct GapPieceAreas {
  double el[4];   // S_A..S_D [mm^2]
  double gap[5];  // S_AB, S_BC, S_CD, S_DA, S_ABCD [mm^2]
};
Ratios GapCorrectedRatios(const Channels& s, const GapPieceAreas& areas, double k_G);

}  // namespace quadsun
