#include "geometry/detector_layout.h"

#include <cmath>
#include <sstream>

namespace quadsun {

const char* PieceName(Piece p) {
  static const char* kNames[kNumPieces] = {"A",      "B",      "C",      "D",        "gap_AB",
                                           "gap_BC", "gap_CD", "gap_DA", "gap_ABCD", "outside"};
  return kNames[static_cast<int>(p)];
}

double SpotPieces::Sum() const {
  double s = 0;
  for (double a : area_mm2) s += a;
  return s;
}

double SpotPieces::GapSum() const {
  double s = 0;
  for (int i = 4; i < 9; ++i) s += area_mm2[i];
  return s;
}

std::string DetectorLayout::Validate() const {
  std::ostringstream m;
  if (!(std::isfinite(element_size_mm) && element_size_mm > 0))
    m << "sensor.element_size_mm must be finite and > 0 (got " << element_size_mm << ")";
  else if (!(std::isfinite(gap_mm) && gap_mm >= 0))
    m << "sensor.gap_mm must be finite and >= 0 (got " << gap_mm << ")";
  return m.str();
}

std::array<double, 4> DetectorLayout::Lines() const {
  const double hg = HalfGap(), hs = HalfSize();
  return {-hs, -hg, hg, hs};
}

Rect DetectorLayout::Cell(int i, int j) const {
  const auto l = Lines();
  return {l[i], l[i + 1], l[j], l[j + 1]};
}

Piece DetectorLayout::CellPiece(int i, int j) {
  // rows j: 0 bottom, 1 middle, 2 top; columns i: 0 left, 1 middle, 2 right
  static const Piece kMap[3][3] = {
      /*j=0*/ {Piece::kD, Piece::kGapCD, Piece::kC},
      /*j=1*/ {Piece::kGapDA, Piece::kGapCentre, Piece::kGapBC},
      /*j=2*/ {Piece::kA, Piece::kGapAB, Piece::kB},
  };
  return kMap[j][i];
}

}  // namespace quadsun
