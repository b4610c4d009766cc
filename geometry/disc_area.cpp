#include "geometry/disc_area.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quadsun {
namespace {

constexpr double kPi = std::numbers::pi;

// Per-line terms for a normalised line coordinate w: clamped value, acos, sqrt(1-w^2), T(w).
struct LineTerm {
  double w;   // clamped to [-1, 1]
  double ac;  // acos(w)
  double sq;  // sqrt(1 - w^2), computed as sqrt((1-w)(1+w))
  double t;   // area of the unit disc beyond the line: acos w - w sqrt(1-w^2)
};

LineTerm MakeLineTerm(double w) {
  LineTerm l;
  l.w = std::clamp(w, -1.0, 1.0);
  l.ac = std::acos(l.w);
  l.sq = std::sqrt((1.0 - l.w) * (1.0 + l.w));
  l.t = l.ac - l.w * l.sq;
  return l;
}

// Area of the unit disc in {X >= u, Y >= v}.
double Corner(const LineTerm& u, const LineTerm& v) {
  if (u.w * u.w + v.w * v.w < 1.0) {
    return 0.5 * (u.ac + v.ac - 0.5 * kPi - u.w * u.sq - v.w * v.sq + 2.0 * u.w * v.w);
  }
  if (u.w >= 0 && v.w >= 0) return 0.0;
  if (u.w < 0 && v.w >= 0) return v.t;
  if (v.w < 0 && u.w >= 0) return u.t;
  return u.t + v.t - kPi;
}

double ClampArea(double a, double hi) { return std::clamp(a, 0.0, hi); }

}  // namespace

double DiscArea(double r) { return kPi * (r * r); }

double DiscRectArea(double cx, double cy, double r, const Rect& rect) {
  if (!(r > 0)) return 0.0;
  const double inv = 1.0 / r;
  const LineTerm u0 = MakeLineTerm((rect.x0 - cx) * inv), u1 = MakeLineTerm((rect.x1 - cx) * inv);
  const LineTerm v0 = MakeLineTerm((rect.y0 - cy) * inv), v1 = MakeLineTerm((rect.y1 - cy) * inv);
  const double unit = Corner(u0, v0) - Corner(u1, v0) - Corner(u0, v1) + Corner(u1, v1);
  const double r2 = r * r;
  return ClampArea(unit * r2, std::min(DiscArea(r), rect.Area()));
}

SpotPieces DiscPieces(double cx, double cy, double r, const DetectorLayout& layout) {
  SpotPieces out;
  const double r2 = r * r, disc = DiscArea(r);
  if (!(r > 0)) return out;
  const auto lines = layout.Lines();
  const double inv = 1.0 / r;
  LineTerm u[4], v[4];
  for (int i = 0; i < 4; ++i) {
    u[i] = MakeLineTerm((lines[i] - cx) * inv);
    v[i] = MakeLineTerm((lines[i] - cy) * inv);
  }
  double c[4][4];  // c[i][j] = unit-disc area in {X >= u_i, Y >= v_j}
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) c[i][j] = Corner(u[i], v[j]);
  double inner = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double unit = c[i][j] - c[i + 1][j] - c[i][j + 1] + c[i + 1][j + 1];
      const double cell = (lines[i + 1] - lines[i]) * (lines[j + 1] - lines[j]);
      const double a = ClampArea(unit * r2, std::min(disc, cell));
      out[DetectorLayout::CellPiece(i, j)] = a;
      inner += a;
    }
  }
  out[Piece::kOutside] = ClampArea(disc - inner, disc);
  return out;
}

SpotPieces DiscPiecesScalar(double cx, double cy, double r, const DetectorLayout& layout) {
  SpotPieces out;
  double inner = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double a = DiscRectArea(cx, cy, r, layout.Cell(i, j));
      out[DetectorLayout::CellPiece(i, j)] = a;
      inner += a;
    }
  }
  const double disc = DiscArea(r);
  out[Piece::kOutside] = ClampArea(disc - inner, disc);
  return out;
}

}  // namespace quadsun
