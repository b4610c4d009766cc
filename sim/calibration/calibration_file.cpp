// Calibration files: TOML written by calibrate, read by errormap and the flight code path.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/format.h"
#include "sim/io/toml_reader.h"

namespace quadsun {

Algorithm AlgorithmNamed(const std::string& name, const std::string& where) {
  try {
    return ParseAlgorithm(name);
  } catch (const std::invalid_argument& e) {
    throw InputError(where + e.what());
  }
}

std::string CalibrationToToml(const Calibration& c) {
  auto arr = [](const std::vector<double>& v) {
    toml::array a;
    for (double x : v) a.push_back(x);
    return a;
  };
  toml::table t{
      {"calibration", toml::table{{"algorithm", AlgorithmName(c.algorithm)}, {"source", c.source}}},
      {"design", toml::table{{"element_size_mm", c.layout.element_size_mm},
                             {"gap_mm", c.layout.gap_mm},
                             {"pinhole_diameter_mm", c.pinhole_diameter_mm},
                             {"height_mm", c.height_mm}}},
      {"signals", toml::table{{"lit_threshold_V", c.lit_threshold_V}}},
      {"saturation", toml::table{{"enabled", c.compensation.enabled},
                                 {"U_max_V", c.compensation.U_max_V},
                                 {"U_sat_V", c.compensation.U_sat_V},
                                 {"gap_aware_sum", c.compensation.gap_aware_sum},
                                 {"U_full_V", c.compensation.U_full_V},
                                 {"k", c.compensation.k}}},
      {"fit", toml::table{{"rms_mm", c.fit.rms_mm},
                          {"outliers", static_cast<int64_t>(c.outliers)},
                          {"condition", c.fit.condition},
                          {"samples", static_cast<int64_t>(c.fit.samples)}}},
  };
  if (IsPsd(c.family))  // a quadrant's file stays as it was
    t["design"].as_table()->insert("detector", DetectorFamilyName(c.family));
  if (!c.warnings.empty()) {
    toml::array w;
    for (const auto& s : c.warnings) w.push_back(s);
    t["calibration"].as_table()->insert("warnings", w);
  }
  if (c.algorithm == Algorithm::kPoly || c.algorithm == Algorithm::kPolyGap)
    t.insert("poly", toml::table{{"order", static_cast<int64_t>(c.poly.Order())},
                                 {"coefficients", arr(c.poly.coeffs)}});
  if (c.algorithm == Algorithm::kPolyGap)
    t.insert("gap", toml::table{{"k_G", c.k_G},
                                {"max_iterations", static_cast<int64_t>(c.gap_max_iterations)},
                                {"tol_mm", c.gap_tol_mm}});
  if (c.algorithm == Algorithm::kPoly2D)
    t.insert("poly2d", toml::table{{"order", static_cast<int64_t>(c.poly2d.order)},
                                   {"ax", arr(c.poly2d.ax)},
                                   {"ay", arr(c.poly2d.ay)}});
  if (c.algorithm == Algorithm::kLut)
    t.insert("lut", toml::table{{"xs_mm", arr(c.lut.xs)},
                                {"ys_mm", arr(c.lut.ys)},
                                {"x0", arr(c.lut.rx)},
                                {"y0", arr(c.lut.ry)}});
  std::ostringstream out;
  out << "# quadsun calibration file (quadsun calibrate)\n" << t << "\n";
  return out.str();
}

namespace {
Calibration CalibrationFromTable(toml::table& root, const std::string& path);
}

Calibration ReadCalibration(const std::string& path) {
  toml::table root = ParseTomlFile(path);
  return CalibrationFromTable(root, path);
}

Calibration ParseCalibration(const std::string& text, const std::string& name) {
  toml::table root = ParseTomlText(text, name);
  return CalibrationFromTable(root, name);
}

namespace {
Calibration CalibrationFromTable(toml::table& root, const std::string& path) {
  TomlSection top(&root, "", std::make_shared<const std::string>(path));
  Calibration c;
  TomlSection& cs = top.Sub("calibration");
  if (!cs.Has("algorithm"))
    throw InputError(path + ":1: not a calibration file (no [calibration] algorithm)");
  const std::string alg = cs.String("algorithm", "poly");
  c.algorithm = AlgorithmNamed(alg, cs.Where("algorithm"));
  c.source = cs.String("source", "");
  c.warnings = cs.Strings("warnings");
  TomlSection& d = top.Sub("design");
  c.layout.element_size_mm = d.Double("element_size_mm", NAN);
  c.layout.gap_mm = d.Double("gap_mm", NAN);
  c.pinhole_diameter_mm = d.Double("pinhole_diameter_mm", NAN);
  c.height_mm = d.Double("height_mm", NAN);
  const std::string family = d.String("detector", "quadrant");
  if (!ParseDetectorFamily(family, c.family))
    throw InputError(
        d.Where("detector") + "key 'design.detector': unknown detector family \"" + family + "\"",
        InputErrorKind::kBadValue, d.Place("detector"));
  if (!(c.height_mm > 0 && c.pinhole_diameter_mm > 0 && c.layout.element_size_mm > 0 &&
        c.layout.gap_mm >= 0))
    throw InputError(
        path +
        ": [design] needs element_size_mm, gap_mm, pinhole_diameter_mm, height_mm (all > 0)");
  c.lit_threshold_V = top.Sub("signals").Double("lit_threshold_V", c.lit_threshold_V);
  TomlSection& s = top.Sub("saturation");
  c.compensation.enabled = s.Bool("enabled", false);
  c.compensation.U_max_V = s.Double("U_max_V", c.compensation.U_max_V);
  c.compensation.U_sat_V = s.Double("U_sat_V", 0.0);
  c.compensation.k = s.Double("k", c.compensation.k);
  if (!(c.compensation.k >= 0 && c.compensation.k < 1))
    throw InputError(s.Where("k") + "saturation.k must be in [0, 1) (got " +
                     FormatShortest(c.compensation.k) + ")");
  if (!(c.compensation.U_max_V >= 0) || !(c.compensation.U_sat_V >= 0))
    throw InputError(s.Where("U_max_V") + "saturation.U_max_V and U_sat_V must be >= 0");
  c.compensation.gap_aware_sum = s.Bool("gap_aware_sum", false);
  c.compensation.U_full_V = s.Double("U_full_V", c.compensation.U_full_V);
  c.compensation.lit_threshold_V = c.lit_threshold_V;
  if (const std::string m = c.compensation.Validate(); !m.empty())
    throw InputError(path + ": " + m);
  TomlSection& f = top.Sub("fit");
  c.fit.rms_mm = f.Double("rms_mm", 0);
  c.fit.condition = f.Double("condition", 0);
  c.fit.samples = static_cast<size_t>(f.Int("samples", 0));
  c.outliers = static_cast<size_t>(f.Int("outliers", 0));
  auto need = [&](TomlSection& t, const std::string& key) {
    std::vector<double> v = t.Doubles(key);
    if (v.empty()) throw InputError(t.Where(key) + "key '" + t.Key(key) + "': missing or empty");
    return v;
  };
  if (c.algorithm == Algorithm::kPoly || c.algorithm == Algorithm::kPolyGap) {
    TomlSection& p = top.Sub("poly");
    const int64_t order = p.Int("order", 0);
    c.poly.coeffs = need(p, "coefficients");
    if (order != c.poly.Order())
      throw InputError(p.Where("order") + "poly.order (" + std::to_string(order) +
                       ") does not match " + std::to_string(c.poly.coeffs.size()) +
                       " coefficients");
  }
  if (c.algorithm == Algorithm::kPolyGap) {
    TomlSection& g = top.Sub("gap");
    c.k_G = g.Double("k_G", 1.0);
    const int64_t iters = g.Int("max_iterations", c.gap_max_iterations);
    if (iters < 1 || iters > 100000)
      throw InputError(g.Where("max_iterations") + "gap.max_iterations must be in [1, 100000]");
    c.gap_max_iterations = static_cast<int>(iters);
    c.gap_tol_mm = g.Double("tol_mm", c.gap_tol_mm);
    if (!(c.k_G > 0)) throw InputError(g.Where("k_G") + "gap.k_G must be > 0");
  }
  if (c.algorithm == Algorithm::kPoly2D) {
    TomlSection& p = top.Sub("poly2d");
    const int64_t order = p.Int("order", 0);
    if (order < 0 || order > 20)  // found by fuzzing: a huge order overflowed the term count
      throw InputError(p.Where("order") + "poly2d.order must be in [0, 20] (got " +
                       std::to_string(order) + ")");
    c.poly2d.order = static_cast<int>(order);
    c.poly2d.ax = need(p, "ax");
    c.poly2d.ay = need(p, "ay");
    if (static_cast<int>(c.poly2d.ax.size()) != Poly2D::NumTerms(c.poly2d.order) ||
        c.poly2d.ay.size() != c.poly2d.ax.size())
      throw InputError(p.Where("order") + "poly2d coefficient count does not match its order");
  }
  if (c.algorithm == Algorithm::kLut) {
    TomlSection& l = top.Sub("lut");
    c.lut.xs = need(l, "xs_mm");
    c.lut.ys = need(l, "ys_mm");
    c.lut.rx = need(l, "x0");
    c.lut.ry = need(l, "y0");
    if (const std::string m = c.lut.Validate(); !m.empty()) throw InputError(path + ": " + m);
  }
  top.CheckAllUsed();
  return c;
}
}  // namespace

void CheckDesign(const Calibration& cal, const Design& d, const std::string& cal_path) {
  if (cal.family != d.family)
    throw InputError(cal_path +
                     ": calibration made for another detector: " + DetectorFamilyName(cal.family) +
                     " vs scenario " + DetectorFamilyName(d.family));
  auto differs = [](double a, double b) {
    return std::abs(a - b) > 1e-9 * std::max(1.0, std::abs(b));
  };
  std::string key;
  double a = 0, b = 0;
  if (differs(cal.layout.element_size_mm, d.layout.element_size_mm))
    key = "element_size_mm", a = cal.layout.element_size_mm, b = d.layout.element_size_mm;
  else if (differs(cal.layout.gap_mm, d.layout.gap_mm))
    key = "gap_mm", a = cal.layout.gap_mm, b = d.layout.gap_mm;
  else if (differs(cal.pinhole_diameter_mm, d.pinhole_diameter_mm))
    key = "pinhole_diameter_mm", a = cal.pinhole_diameter_mm, b = d.pinhole_diameter_mm;
  else if (differs(cal.height_mm, d.height_mm))
    key = "height_mm", a = cal.height_mm, b = d.height_mm;
  else
    return;
  // The line of [design] <key> in the calibration file, when it can be read back.
  std::string where = cal_path;
  try {
    const toml::table root = ParseTomlFile(cal_path);
    if (const toml::node* n = root.at_path("design." + key).node())
      where += ":" + std::to_string(n->source().begin.line);
  } catch (const InputError&) {
  }
  std::ostringstream m;
  m << where << ": calibration made for another sensor design: " << key << " " << a
    << " vs scenario " << b;
  throw InputError(m.str());
}

}  // namespace quadsun
