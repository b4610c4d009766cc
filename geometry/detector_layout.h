#pragma once
// Detector layout of a quadrant photodiode and the ten pieces a spot is cut into.
//
// Detector frame D: origin at the centre of the cross-shaped gap, x and y along the gap strips.
// Four square elements of side s = element_size_mm separated by a gap of width g = gap_mm:
//   A = [-g/2-s, -g/2] x [ g/2,  g/2+s]      B = [ g/2, g/2+s] x [ g/2,  g/2+s]
//   D = [-g/2-s, -g/2] x [-g/2-s, -g/2]      C = [ g/2, g/2+s] x [-g/2-s, -g/2]
// Gap pieces (paper eq. 3-6): strips AB (between A and B, x in [-g/2, g/2], y > g/2), BC (x > g/2),
// CD (y < -g/2), DA (x < -g/2), and the central square ABCD = [-g/2, g/2]^2.
// Everything not on an element or a gap piece is Outside.
#include <array>
#include <string>

namespace quadsun {

enum class Piece : int {
  kA = 0,
  kB,
  kC,
  kD,
  kGapAB,
  kGapBC,
  kGapCD,
  kGapDA,
  kGapCentre,
  kOutside,
};
inline constexpr int kNumPieces = 10;
inline constexpr int kNumElements = 4;
const char* PieceName(Piece p);

// The ten areas [mm^2] a spot is cut into, indexed by Piece.
struct SpotPieces {
  std::array<double, kNumPieces> area_mm2{};
  double& operator[](Piece p) { return area_mm2[static_cast<int>(p)]; }
  double operator[](Piece p) const { return area_mm2[static_cast<int>(p)]; }
  double Element(int i) const { return area_mm2[i]; }
  double Sum() const;
  double GapSum() const;
};

struct Rect {
  double x0, x1, y0, y1;  // [mm], x0 <= x1, y0 <= y1
  double Area() const { return (x1 - x0) * (y1 - y0); }
};

struct DetectorLayout {
  double element_size_mm = 1.45;  // s: side of one square element
  double gap_mm = 0.1;            // g: width of the cross-shaped gap

  // Empty string when valid, otherwise the violated constraint.
  std::string Validate() const;
  double HalfGap() const { return 0.5 * gap_mm; }
  double HalfSize() const { return 0.5 * gap_mm + element_size_mm; }  // half the detector side
  // Grid lines of the 3x3 cells covering the detector: -g/2-s, -g/2, g/2, g/2+s.
  std::array<double, 4> Lines() const;
  // Cell (i, j), i = column 0..2 (left to right), j = row 0..2 (bottom to top).
  Rect Cell(int i, int j) const;
  // The piece occupying cell (i, j).
  static Piece CellPiece(int i, int j);
};

}  // namespace quadsun
