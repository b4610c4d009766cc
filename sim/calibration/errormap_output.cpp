// Error-map files: statistics JSON, HDF5, PNG.
#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/calibration/stats_json.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"

namespace quadsun {

std::string ErrorMapStatsJson(const ErrorMap& m, const std::string& algorithm) {
  nlohmann::ordered_json j;
  j["algorithm"] = algorithm;
  j["points"] = m.points;
  if (!m.shard.empty()) j["shard"] = m.shard;
  j["fine_fov"] = StatsJson(m.fine_stats);
  j["within_radius"] = StatsJson(m.radius_stats);
  j["within_radius"]["radius_deg"] = m.radius_deg;
  j["fov_at_accuracy"] = {{"threshold_deg", m.threshold_deg},
                          {"radius_deg", m.fov_at_accuracy_deg}};
  return j.dump(2);
}

std::string ErrorMapStatsJson(const ErrorMap& m, const Calibration& cal) {
  return ErrorMapStatsJson(m, AlgorithmName(cal.algorithm));
}

std::string ErrorMapPngTitle(const std::string& scenario_name, const std::string& algorithm) {
  return scenario_name + ": angle error, " + algorithm + " (fine FOV boundary in black)";
}

void WriteMapPng(const std::string& path, const ErrorMap& m, const std::string& field,
                 const std::string& title) {
  const auto& s = m.set;
  if (s.axis0_name != "alpha_x_deg" || s.axis1.empty())
    throw InputError("PNG maps need a grid attitude set (attitudes.kind = \"grid\")");
  const size_t nx = s.axis0.size(), ny = s.axis1.size();
  auto value = [&](size_t k) -> double {
    if (field == "error") return m.error_deg[k];
    static const char* ch = "ABCD";
    for (int i = 0; i < 4; ++i)
      if (field.size() == 1 && field[0] == ch[i]) return m.sweep.signals_V[k * 4 + i];
    Channels c;
    for (int i = 0; i < 4; ++i) c[i] = m.sweep.signals_V[k * 4 + i];
    const Ratios r = ComputeRatios(c, RatioFormulaOf(m.family));
    if (!r.valid) return NAN;
    return field == "x0" ? r.x0 : r.y0;
  };
  const std::string base = path + ".gp";
  {
    std::ofstream d(base + ".dat");
    d.precision(9);
    for (size_t j = 0; j < ny; ++j) {
      for (size_t i = 0; i < nx; ++i) {
        const double v = value(j * nx + i);
        d << s.axis0[i] << " " << s.axis1[j] << " "
          << (std::isnan(v) ? std::string("NaN") : std::to_string(v)) << "\n";
      }
      d << "\n";
    }
    // Fine-FOV boundary: grid edges between fine and non-fine points.
    std::ofstream b(base + ".fov");
    const double hx = nx > 1 ? 0.5 * (s.axis0[1] - s.axis0[0]) : 0.5,
                 hy = ny > 1 ? 0.5 * (s.axis1[1] - s.axis1[0]) : 0.5;
    for (size_t j = 0; j < ny; ++j)
      for (size_t i = 0; i < nx; ++i) {
        const bool f = m.fine[j * nx + i];
        if (i + 1 < nx && f != static_cast<bool>(m.fine[j * nx + i + 1]))
          b << s.axis0[i] + hx << " " << s.axis1[j] - hy << "\n"
            << s.axis0[i] + hx << " " << s.axis1[j] + hy << "\n\n";
        if (j + 1 < ny && f != static_cast<bool>(m.fine[(j + 1) * nx + i]))
          b << s.axis0[i] - hx << " " << s.axis1[j] + hy << "\n"
            << s.axis0[i] + hx << " " << s.axis1[j] + hy << "\n\n";
      }
    b << s.axis0[0] << " " << s.axis1[0] << "\n";  // never empty
  }
  const std::string unit = field == "error" ? "deg" : (field.size() == 1 ? "V" : "1");
  std::ostringstream g;
  g << "set terminal pngcairo size 900,760 noenhanced\n"
    << "set output '" << path << ".tmp'\n"
    << "set title '" << title << "'\n"
    << "set xlabel 'alpha_x [deg]'\nset ylabel 'alpha_y [deg]'\n"
    << "set cblabel '" << field << " [" << unit << "]'\n"
    << "set size ratio -1\nset view map\nset palette rgb 33,13,10\n"
    << "set xrange [" << s.axis0.front() << ":" << s.axis0.back() << "]\n"
    << "set yrange [" << s.axis1.front() << ":" << s.axis1.back() << "]\n"
    << "plot '" << base << ".dat' using 1:2:3 with image notitle, '" << base
    << ".fov' with lines lw 2 lc rgb 'black' title 'fine FOV boundary (3-4 elements lit)'\n";
  RunGnuplot(g.str(), path, {base + ".dat", base + ".fov"});
}

}  // namespace quadsun
