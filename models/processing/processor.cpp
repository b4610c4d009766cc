#include "models/processing/processor.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "geometry/disc_area.h"

namespace quadsun {

const char* AlgorithmName(Algorithm a) {
  switch (a) {
    case Algorithm::kPoly:
      return "poly";
    case Algorithm::kPolyGap:
      return "poly_gap";
    case Algorithm::kPoly2D:
      return "poly2d";
    case Algorithm::kLut:
      return "lut";
  }
  return "?";
}

Algorithm ParseAlgorithm(const std::string& name) {
  if (name == "poly") return Algorithm::kPoly;
  if (name == "poly_gap") return Algorithm::kPolyGap;
  if (name == "poly2d") return Algorithm::kPoly2D;
  if (name == "lut") return Algorithm::kLut;
  throw std::invalid_argument("algorithm must be one of poly, poly_gap, poly2d, lut (got '" + name +
                              "')");
}

GapPieceAreas AreasAt(const DetectorLayout& layout, double x, double y, double r) {
  const SpotPieces p = DiscPieces(x, y, r, layout);
  GapPieceAreas a;
  for (int i = 0; i < 4; ++i) a.el[i] = p.area_mm2[i];
  for (int i = 0; i < 5; ++i) a.gap[i] = p.area_mm2[4 + i];
  return a;
}

double AngleBetween_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
}

namespace {

// Steps 3-5 on (compensated) signals: ratios -> position -> sun vector.
void EstimateFromSignals(const Calibration& cal, const Channels& s, Estimate& e) {
  e.lit = 0;
  for (double v : s) e.lit += v > cal.lit_threshold_V;
  const Ratios r = ComputeRatios(s, RatioFormulaOf(cal.family));
  if (!r.valid) {
    e.flags |= kEstDark;
    return;
  }
  if (e.lit < 3) {
    e.flags |= kEstCoarse;
    return;
  }
  e.x0 = r.x0;
  e.y0 = r.y0;
  switch (cal.algorithm) {
    case Algorithm::kPoly:
      e.x_mm = cal.poly.Eval(r.x0);
      e.y_mm = cal.poly.Eval(r.y0);
      break;
    case Algorithm::kPolyGap: {
      double x = cal.poly.Eval(r.x0), y = cal.poly.Eval(r.y0);
      const double radius = 0.5 * cal.pinhole_diameter_mm;
      bool converged = false;
      for (int it = 1; it <= cal.gap_max_iterations; ++it) {
        const Ratios g = GapCorrectedRatios(s, AreasAt(cal.layout, x, y, radius), cal.k_G);
        if (!g.valid) break;
        const double nx = cal.poly.Eval(g.x0), ny = cal.poly.Eval(g.y0);
        const double d = std::max(std::abs(nx - x), std::abs(ny - y));
        x = nx;
        y = ny;
        e.x0 = g.x0;
        e.y0 = g.y0;
        e.iterations = it;
        if (d < cal.gap_tol_mm) {
          converged = true;
          break;
        }
      }
      if (!converged) e.flags |= kEstNotConverged;
      e.x_mm = x;
      e.y_mm = y;
      break;
    }
    case Algorithm::kPoly2D:
      cal.poly2d.Eval(r.x0, r.y0, e.x_mm, e.y_mm);
      break;
    case Algorithm::kLut:
      if (!cal.lut.Invert(r.x0, r.y0, e.x_mm, e.y_mm, &e.iterations)) e.flags |= kEstNotConverged;
      break;
  }
  e.sun = Eigen::Vector3d(-e.x_mm / cal.height_mm, -e.y_mm / cal.height_mm, 1.0).normalized();
  e.valid = std::isfinite(e.x_mm) && std::isfinite(e.y_mm) && !(e.flags & kEstNotConverged);
}

}  // namespace

double ExpectedSum_V(const Calibration& cal, double x_mm, double y_mm, double cos_theta) {
  const double r = 0.5 * cal.pinhole_diameter_mm;
  const GapPieceAreas a = AreasAt(cal.layout, x_mm, y_mm, r);
  return cal.compensation.U_full_V * cos_theta * (a.el[0] + a.el[1] + a.el[2] + a.el[3]) /
         DiscArea(r);
}

Estimate Process(const Calibration& cal, const Channels& input) {
  Estimate e;
  if (!cal.compensation.enabled) {
    for (double v : input)
      if (v >= cal.compensation.U_sat_V && cal.compensation.U_sat_V > 0) e.flags |= kEstSaturated;
    EstimateFromSignals(cal, input, e);
    return e;
  }
  SaturationCompensationParams p = cal.compensation;
  CompensationResult c = CompensateSaturation(p, input);
  if (c.saturated > 0) e.flags |= kEstSaturated;
  if (c.applied) e.flags |= kEstCompensated;
  if (c.assumptions_fail) {
    e.flags |= kEstCompensationFailed;
    return e;  // never a silently wrong angle
  }
  EstimateFromSignals(cal, c.signals, e);
  if (c.applied && p.gap_aware_sum && e.valid) {
    // U_max at the estimated position (gap losses and cosine), re-compensate, re-estimate.
    for (int it = 0; it < 8; ++it) {
      p.U_max_V = ExpectedSum_V(cal, e.x_mm, e.y_mm, e.sun.z());
      c = CompensateSaturation(p, input);
      Estimate next;
      next.flags = e.flags;
      EstimateFromSignals(cal, c.signals, next);
      const double d = std::max(std::abs(next.x_mm - e.x_mm), std::abs(next.y_mm - e.y_mm));
      e = next;
      if (!e.valid || d < 1e-9) break;
    }
  }
  return e;
}

}  // namespace quadsun
