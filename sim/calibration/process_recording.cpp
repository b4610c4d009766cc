#include "sim/calibration/process_recording.h"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/calibration/stats_json.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/pipeline/attitudes.h"

namespace quadsun {

ProcessedRecording ProcessRecording(const Calibration& cal, const Recording& rec, double radius_deg,
                                    double threshold_deg, int threads) {
  if (!(radius_deg > 0) || !(threshold_deg > 0))
    throw InputError("--radius and --threshold must be > 0");
  if (rec.signals.empty()) throw InputError(rec.path + ": the recording has no signals");
  const size_t n = rec.signals.size();
  ProcessedRecording p;
  p.has_truth = rec.has_sun;
  p.radius_deg = radius_deg;
  p.threshold_deg = threshold_deg;
  p.estimates.resize(n);
  p.error_deg.assign(n, NAN);
  p.fine.resize(n);
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static, 256) num_threads(nt)
  for (long long kk = 0; kk < static_cast<long long>(n); ++kk) {
    const size_t k = static_cast<size_t>(kk);
    const Estimate e = Process(cal, rec.signals[k]);
    p.estimates[k] = e;
    int lit = 0;
    for (double v : rec.signals[k]) lit += v > cal.lit_threshold_V;
    p.fine[k] = lit >= 3;
    if (e.valid && rec.has_sun) p.error_deg[k] = AngleBetween_deg(e.sun, rec.sun[k]);
  }
  if (!rec.has_sun) return p;
  std::vector<double> fine_e, rad_e;
  size_t fine_fail = 0, rad_fail = 0;
  double bad_theta = INFINITY, max_theta = 0;
  for (size_t k = 0; k < n; ++k) {
    const bool ok = !std::isnan(p.error_deg[k]);
    const double theta = OffAxis_deg(rec.sun[k]);
    if (p.fine[k]) (ok ? fine_e.push_back(p.error_deg[k]) : void(++fine_fail));
    if (theta <= radius_deg) (ok ? rad_e.push_back(p.error_deg[k]) : void(++rad_fail));
    max_theta = std::max(max_theta, theta);
    if (!ok || p.error_deg[k] >= threshold_deg) bad_theta = std::min(bad_theta, theta);
  }
  p.fine_stats = ComputeStats(fine_e, fine_fail);
  p.radius_stats = ComputeStats(rad_e, rad_fail);
  p.fov_at_accuracy_deg = std::isfinite(bad_theta) ? bad_theta : max_theta;
  return p;
}

std::string ProcessedStatsJson(const ProcessedRecording& p, const Calibration& cal,
                               const Recording& rec) {
  nlohmann::ordered_json j;
  size_t valid = 0;
  for (const Estimate& e : p.estimates) valid += e.valid;
  j["algorithm"] = AlgorithmName(cal.algorithm);
  j["recording"] = rec.path;
  j["samples"] = p.estimates.size();
  j["with_angle"] = valid;
  j["has_truth"] = p.has_truth;
  if (p.has_truth) {
    j["fine_fov"] = StatsJson(p.fine_stats);
    j["within_radius"] = StatsJson(p.radius_stats);
    j["within_radius"]["radius_deg"] = p.radius_deg;
    j["fov_at_accuracy"] = {{"threshold_deg", p.threshold_deg},
                            {"radius_deg", p.fov_at_accuracy_deg}};
  }
  return j.dump(2);
}

namespace {

struct Column {
  std::string name, units;
  std::vector<double> v;
};

std::vector<Column> Table(const ProcessedRecording& p, const Recording& rec) {
  const size_t n = p.estimates.size();
  std::vector<Column> c;
  auto add = [&](const std::string& name, const std::string& units, auto f) {
    Column col{name, units, std::vector<double>(n)};
    for (size_t k = 0; k < n; ++k) col.v[k] = f(k);
    c.push_back(std::move(col));
  };
  auto est = [&](size_t k, auto f) { return p.estimates[k].valid ? f(p.estimates[k]) : NAN; };
  add("line", "1", [&](size_t k) { return k < rec.line.size() ? rec.line[k] : double(k); });
  if (!rec.t_s.empty()) add("t", "s", [&](size_t k) { return rec.t_s[k]; });
  add("est_sun_x", "1", [&](size_t k) { return est(k, [](auto& e) { return e.sun.x(); }); });
  add("est_sun_y", "1", [&](size_t k) { return est(k, [](auto& e) { return e.sun.y(); }); });
  add("est_sun_z", "1", [&](size_t k) { return est(k, [](auto& e) { return e.sun.z(); }); });
  add("est_alpha_x_deg", "deg",
      [&](size_t k) { return est(k, [](auto& e) { return AlphaX_deg(e.sun); }); });
  add("est_alpha_y_deg", "deg",
      [&](size_t k) { return est(k, [](auto& e) { return AlphaY_deg(e.sun); }); });
  add("lit", "1", [&](size_t k) { return p.estimates[k].lit; });
  add("flags", "bits", [&](size_t k) { return p.estimates[k].flags; });
  if (p.has_truth) {
    add("sun_x", "1", [&](size_t k) { return rec.sun[k].x(); });
    add("sun_y", "1", [&](size_t k) { return rec.sun[k].y(); });
    add("sun_z", "1", [&](size_t k) { return rec.sun[k].z(); });
    add("alpha_x_deg", "deg", [&](size_t k) { return AlphaX_deg(rec.sun[k]); });
    add("alpha_y_deg", "deg", [&](size_t k) { return AlphaY_deg(rec.sun[k]); });
    add("error_deg", "deg", [&](size_t k) { return p.error_deg[k]; });
  }
  return c;
}

}  // namespace

void WriteProcessed(const std::string& path, const ProcessedRecording& p, const Calibration& cal,
                    const Recording& rec) {
  const std::vector<Column> cols = Table(p, rec);
  const size_t n = p.estimates.size();
  if (IsHdf5Path(path)) {
    WriteHdf5File(path, [&](H5::H5File&, H5::Group& root) {
      H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
      WriteString(root, "calibration_toml", CalibrationToToml(cal));
      WriteString(root, "stats_json", ProcessedStatsJson(p, cal, rec));
      const hsize_t dim = n;
      for (const Column& c : cols) {
        const bool integral = c.name == "line" || c.name == "lit" || c.name == "flags";
        const H5::PredType& t = integral ? H5::PredType::NATIVE_INT64 : H5::PredType::NATIVE_DOUBLE;
        H5::DataSet ds = root.createDataSet(c.name, t, H5::DataSpace(1, &dim), NoTimesDataset());
        if (integral) {
          std::vector<int64_t> iv(c.v.begin(), c.v.end());
          ds.write(iv.data(), t);
        } else {
          ds.write(c.v.data(), t);
        }
        ds.createAttribute("units", st, H5::DataSpace(H5S_SCALAR)).write(st, c.units);
      }
    });
    return;
  }
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f.precision(17);
    for (size_t i = 0; i < cols.size(); ++i) f << (i ? "," : "") << cols[i].name;
    f << "\n";
    for (size_t k = 0; k < n; ++k) {
      for (size_t i = 0; i < cols.size(); ++i) {
        if (i) f << ",";
        if (!std::isnan(cols[i].v[k])) f << cols[i].v[k];  // no angle: an empty field
      }
      f << "\n";
    }
    if (!f) throw InputError(path + ": cannot write");
  });
}

void WriteProcessedPng(const std::string& path, const ProcessedRecording& p, const Recording& rec,
                       const std::string& title) {
  if (!p.has_truth)
    throw InputError(path + ": an error PNG needs sun vectors in the recording (--png none)");
  const size_t n = p.estimates.size();
  std::set<long long> xs, ys;  // distinct angles at 1e-6 deg
  for (size_t k = 0; k < n; ++k) {
    xs.insert(std::llround(AlphaX_deg(rec.sun[k]) * 1e6));
    ys.insert(std::llround(AlphaY_deg(rec.sun[k]) * 1e6));
  }
  const bool line_x = ys.size() == 1, line_y = xs.size() == 1 && !line_x;
  const std::string dat = path + ".gp.dat";
  {
    std::ofstream d(dat);
    d.precision(9);
    for (size_t k = 0; k < n; ++k) {
      if (std::isnan(p.error_deg[k])) continue;
      d << AlphaX_deg(rec.sun[k]) << " " << AlphaY_deg(rec.sun[k]) << " " << p.error_deg[k] << "\n";
    }
    d << "NaN NaN NaN\n";  // never empty
  }
  std::ostringstream g;
  g << "set terminal pngcairo size 900,760 noenhanced\n"
    << "set output '" << path << ".tmp'\nset title '" << title << "'\nset grid\n";
  if (line_x || line_y) {
    g << "set xlabel '" << (line_x ? "alpha_x" : "alpha_y") << " [deg]'\n"
      << "set ylabel 'angle error [deg]'\n"
      << "plot '" << dat << "' using " << (line_x ? 1 : 2)
      << ":3 with points pt 7 ps 0.5 title 'samples with an angle'\n";
  } else {
    g << "set xlabel 'alpha_x [deg]'\nset ylabel 'alpha_y [deg]'\n"
      << "set cblabel 'angle error [deg]'\nset size ratio -1\nset palette rgb 33,13,10\n"
      << "plot '" << dat << "' using 1:2:3 with points pt 5 ps 0.6 palette notitle\n";
  }
  RunGnuplot(g.str(), path, {dat});
}

}  // namespace quadsun
