#include "sim/studies/trade.h"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <numbers>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/sweep.h"

namespace quadsun {
namespace {

void Apply(Scenario& sc, const std::string& axis, double v) {
  auto& S = sc.sensor;
  if (axis == "diameter_mm")
    S.optics.pinhole.diameter_mm = v;
  else if (axis == "height_mm")
    S.optics.pinhole.height_mm = v;
  else if (axis == "gap_mm")
    S.layout.gap_mm = v;
  else if (axis == "element_size_mm")
    S.layout.element_size_mm = v;
  else if (axis == "usat_fraction") {
    S.electronics.saturation.enabled = v > 0;
    if (v > 0) S.electronics.saturation.U_sat_V = v * S.irradiance.G_V;
  } else if (axis == "noise_V") {
    S.electronics.noise.enabled = v > 0;
    if (v > 0) S.electronics.noise.sigma_V = v;
  }
}

DesignResult RunDesign(const Scenario& base, const TradeSpec& spec, size_t q, ErrorMap& m) {
  DesignResult d;
  d.index = q;
  d.metrics.assign(TradeMetricNames().size(), NAN);
  Scenario sc = base;
  const std::vector<double> v = spec.DesignValues(q);
  for (size_t a = 0; a < spec.axes.size(); ++a) Apply(sc, spec.axes[a].name, v[a]);
  if (std::string why = sc.sensor.Validate(); !why.empty()) {
    d.reason = why;
    return d;
  }
  if (m.set.Size() == 0 || !(m.source_attitudes == sc.attitudes)) {
    m.set = GenerateAttitudes(sc.attitudes);
    m.source_attitudes = sc.attitudes;
  }
  const SweepResults cr = RunSweep(sc.sensor, m.set, sc.seed + 1, 1, false);
  CalibrationSet cs;
  cs.source = "design " + std::to_string(q);
  cs.sun.assign(m.set.sun.begin(), m.set.sun.end());
  cs.signals.resize(cr.n);
  double peak = 0;
  for (size_t k = 0; k < cr.n; ++k) {
    for (int i = 0; i < 4; ++i) {
      cs.signals[k][i] = cr.signals_V[4 * k + i];
      peak = std::max(peak, cr.ideal_V[4 * k + i]);
    }
  }
  CalibrationOptions co;
  co.algorithm = spec.algorithm;
  Calibration cal;
  try {
    cal = Calibrate(cs, Design::Of(sc.sensor), co);
  } catch (const InputError& e) {
    d.reason = std::string("calibration failed: ") + e.what();
    return d;
  }
  ComputeErrorMapInto(sc, cal, 5.0, spec.target_accuracy_deg, 1, m);
  double fine_fov = INFINITY, total_fov = INFINITY, max_theta = 0;
  for (size_t k = 0; k < m.set.Size(); ++k) {
    const double th = OffAxis_deg(m.set.sun[k]);
    max_theta = std::max(max_theta, th);
    if (!m.fine[k]) fine_fov = std::min(fine_fov, th);
    if (m.sweep.status[k] & kStatusSpotOff) total_fov = std::min(total_fov, th);
  }
  const double au = sc.sensor.irradiance.sun_distance_au;
  const double peak_1au = peak * au * au, usat = sc.sensor.electronics.saturation.U_sat_V;
  const auto& st = m.fine_stats;
  d.metrics = {
      std::isfinite(fine_fov) ? fine_fov : max_theta,
      std::isfinite(total_fov) ? total_fov : max_theta,
      st.mean,
      st.rms,
      st.max,
      st.p997,
      m.fov_at_accuracy_deg,
      usat / peak_1au - 1,
      usat / (peak_1au / (0.983 * 0.983)) - 1,
      sc.sensor.electronics.noise.enabled ? peak_1au / sc.sensor.electronics.noise.sigma_V : NAN,
      NAN};
  if (spec.gap_gain) {
    double mean[2] = {NAN, NAN};
    const Algorithm algs[2] = {Algorithm::kPoly, Algorithm::kPolyGap};
    for (int a = 0; a < 2; ++a) {
      CalibrationOptions ga;
      ga.algorithm = algs[a];
      try {
        const Calibration c =
            algs[a] == spec.algorithm ? cal : Calibrate(cs, Design::Of(sc.sensor), ga);
        ErrorMap g;
        g.set = m.set;
        g.source_attitudes = m.source_attitudes;
        ComputeErrorMapInto(sc, c, 5.0, spec.target_accuracy_deg, 1, g);
        mean[a] = g.fine_stats.mean;
      } catch (const InputError&) {
      }
    }
    d.metrics.back() = 1 - mean[1] / mean[0];
  }
  d.valid = true;
  return d;
}

std::string Join(const std::vector<std::string>& v, char sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? std::string(1, sep) : "") + v[i];
  return s;
}

}  // namespace

TradeAxis ParseTradeAxis(const std::string& name, const std::string& spec,
                         const std::string& option_in) {
  TradeAxis a;
  a.name = name;
  const std::string opt = option_in.empty() ? "--" + name : option_in;
  auto num = [&](const std::string& t) {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v))
      throw InputError(opt + " '" + spec + "': '" + t + "' is not a number");
    return v;
  };
  if (std::count(spec.begin(), spec.end(), ':') == 2) {
    const auto p1 = spec.find(':'), p2 = spec.find(':', p1 + 1);
    const double lo = num(spec.substr(0, p1)), hi = num(spec.substr(p1 + 1, p2 - p1 - 1));
    const std::string ns = spec.substr(p2 + 1);
    char* end = nullptr;
    const long n = std::strtol(ns.c_str(), &end, 10);
    if (ns.empty() || end != ns.c_str() + ns.size() || n < 1 || n > 100000)
      throw InputError(opt + " '" + spec + "': the count must be an integer in [1, 100000]");
    if (!(lo <= hi)) throw InputError(opt + " '" + spec + "': min must not exceed max");
    for (long i = 0; i < n; ++i) a.values.push_back(n == 1 ? lo : lo + (hi - lo) * i / (n - 1));
  } else {
    std::stringstream ss(spec);
    for (std::string t; std::getline(ss, t, ',');) a.values.push_back(num(t));
    if (a.values.empty())
      throw InputError(opt + " '" + spec + "': expected min:max:n or v1,v2,...");
  }
  return a;
}

void ParseShard(const std::string& s, int& shard, int& shards) {
  const auto p = s.find('/');
  char* e1 = nullptr;
  char* e2 = nullptr;
  const std::string a = p == std::string::npos ? "" : s.substr(0, p),
                    b = p == std::string::npos ? "" : s.substr(p + 1);
  const long i = std::strtol(a.c_str(), &e1, 10), n = std::strtol(b.c_str(), &e2, 10);
  if (a.empty() || b.empty() || *e1 || *e2 || n < 1 || i < 0 || i >= n)
    throw InputError("--shard '" + s + "': expected i/N with 0 <= i < N");
  shard = static_cast<int>(i);
  shards = static_cast<int>(n);
}

size_t TradeSpec::NumDesigns() const {
  size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

std::vector<double> TradeSpec::DesignValues(size_t q) const {
  std::vector<double> v(axes.size());
  for (size_t a = axes.size(); a-- > 0;) {
    v[a] = axes[a].values[q % axes[a].values.size()];
    q /= axes[a].values.size();
  }
  return v;
}

TradeResult RunTrade(const Scenario& base, const TradeSpec& spec, int threads,
                     const std::vector<DesignResult>& done,
                     const std::function<void(size_t, size_t)>& progress,
                     const std::function<void(const DesignResult&)>& on_design,
                     const std::atomic<bool>& stop) {
  TradeResult r;
  r.spec = spec;
  std::map<size_t, DesignResult> have;
  for (const auto& d : done) have[d.index] = d;
  std::vector<size_t> todo;
  for (size_t q = spec.shard; q < spec.NumDesigns(); q += spec.shards)
    if (!have.count(q)) todo.push_back(q);
  const size_t total = todo.size() + have.size();
  size_t finished = have.size();
  std::mutex mu;
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel num_threads(nt)
  {
    ErrorMap m;  // per-thread buffers, reused across designs
#pragma omp for schedule(dynamic)
    for (long long t = 0; t < static_cast<long long>(todo.size()); ++t) {
      if (stop.load()) continue;
      DesignResult d = RunDesign(base, spec, todo[t], m);
      std::lock_guard<std::mutex> lock(mu);
      have[d.index] = d;
      ++finished;
      if (on_design) on_design(d);
      if (progress) progress(finished, total);
    }
  }
  for (auto& [q, d] : have) r.designs.push_back(d);
  return r;
}

std::string DesignToLine(const DesignResult& d) {
  std::ostringstream s;
  s.precision(17);
  s << d.index << "," << (d.valid ? 1 : 0);
  for (double v : d.metrics) s << "," << v;
  std::string reason = d.reason;
  std::replace(reason.begin(), reason.end(), '\n', ' ');
  s << "," << reason << "\n";
  return s.str();
}

std::vector<DesignResult> ReadCheckpoint(const std::string& path) {
  std::vector<DesignResult> out;
  std::ifstream in(path);
  const size_t nm = TradeMetricNames().size();
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string t; f.size() < 2 + nm && std::getline(ss, t, ',');) f.push_back(t);
    std::string reason;
    std::getline(ss, reason);
    if (f.size() != 2 + nm || in.eof()) continue;  // a line cut by a kill is ignored
    DesignResult d;
    try {
      d.index = std::stoull(f[0]);
      d.valid = f[1] == "1";
      for (size_t i = 0; i < nm; ++i) d.metrics.push_back(std::stod(f[2 + i]));
    } catch (const std::exception&) {
      continue;
    }
    d.reason = reason;
    out.push_back(d);
  }
  return out;
}

void WriteTradeHdf5(const std::string& path, const Scenario& base, const TradeResult& r) {
  WriteHdf5File(path, [&](H5::H5File& f, H5::Group& root) {
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    auto attr_i = [&](const std::string& name, int v) {
      root.createAttribute(name, H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &v);
    };
    WriteString(root, "config_toml", ScenarioToToml(base));
    std::vector<std::string> names;
    for (const auto& a : r.spec.axes) names.push_back(a.name);
    WriteString(root, "axis_names", Join(names, ','));
    WriteString(root, "algorithm", AlgorithmName(r.spec.algorithm));
    attr_i("grid_n", r.spec.grid_n);
    attr_i("shard", r.spec.shard);
    attr_i("shards", r.spec.shards);
    const double acc = r.spec.target_accuracy_deg;
    root.createAttribute("target_accuracy_deg", H5::PredType::NATIVE_DOUBLE,
                         H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_DOUBLE, &acc);
    H5::Group axes = CreateGroupNoTimes(root, "axes");
    for (const auto& a : r.spec.axes) {
      const hsize_t n = a.values.size();
      axes.createDataSet(a.name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n),
                         NoTimesDataset())
          .write(a.values.data(), H5::PredType::NATIVE_DOUBLE);
    }
    const hsize_t nd = r.designs.size();
    std::vector<uint64_t> idx;
    std::vector<uint8_t> valid;
    std::vector<std::string> reasons;
    for (const auto& d : r.designs) {
      idx.push_back(d.index);
      valid.push_back(d.valid);
      reasons.push_back(d.reason);
    }
    H5::DataSpace sp(1, &nd);
    root.createDataSet("design_index", H5::PredType::NATIVE_UINT64, sp, NoTimesDataset())
        .write(idx.data(), H5::PredType::NATIVE_UINT64);
    root.createDataSet("valid", H5::PredType::NATIVE_UINT8, sp, NoTimesDataset())
        .write(valid.data(), H5::PredType::NATIVE_UINT8);
    WriteString(root, "reasons", Join(reasons, '\n'));
    H5::Group mg = CreateGroupNoTimes(root, "metrics");
    for (size_t k = 0; k < TradeMetricNames().size(); ++k) {
      std::vector<double> col;
      for (const auto& d : r.designs) col.push_back(d.metrics[k]);
      mg.createDataSet(TradeMetricNames()[k], H5::PredType::NATIVE_DOUBLE, sp, NoTimesDataset())
          .write(col.data(), H5::PredType::NATIVE_DOUBLE);
    }
  });
}

void WriteTradeCsv(const std::string& path, const TradeResult& r) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << "# quadsun trade: one row per design; NaN metrics for invalid designs (reason in the "
           "last column)\n";
    out << "design";
    for (const auto& a : r.spec.axes) out << "," << a.name;
    out << ",valid";
    for (const auto& m : TradeMetricNames()) out << "," << m;
    out << ",reason\n";
    out.precision(10);
    for (const auto& d : r.designs) {
      out << d.index;
      for (double v : r.spec.DesignValues(d.index)) out << "," << v;
      out << "," << (d.valid ? 1 : 0);
      for (double v : d.metrics) out << "," << v;
      std::string reason = d.reason;
      std::replace(reason.begin(), reason.end(), ',', ';');
      out << ",\"" << reason << "\"\n";
    }
    if (!out) throw InputError(path + ": write failed");
  });
}

void WriteTradePlots(const std::string& dir, const TradeResult& r) {
  std::vector<int> multi;
  for (size_t a = 0; a < r.spec.axes.size(); ++a)
    if (r.spec.axes[a].values.size() > 1) multi.push_back(static_cast<int>(a));
  std::filesystem::create_directories(dir);
  std::map<size_t, const DesignResult*> by;
  for (const auto& d : r.designs) by[d.index] = &d;
  if (multi.size() >= 2) {
    const int ax = multi[0], ay = multi[1];
    for (size_t k = 0; k < TradeMetricNames().size(); ++k) {
      const std::string& name = TradeMetricNames()[k];
      const std::string dat = dir + "/" + name + ".dat";
      size_t finite = 0;
      {
        std::ofstream d(dat);
        d.precision(10);
        for (size_t q = 0; q < r.spec.NumDesigns(); ++q) {
          const auto v = r.spec.DesignValues(q);
          bool first_others = true;
          for (size_t a = 0; a < v.size(); ++a)
            if (static_cast<int>(a) != ax && static_cast<int>(a) != ay &&
                v[a] != r.spec.axes[a].values[0])
              first_others = false;
          if (!first_others) continue;
          const double m = by.count(q) ? by[q]->metrics[k] : NAN;
          finite += std::isfinite(m);
          d << v[ax] << " " << v[ay] << " " << (std::isfinite(m) ? std::to_string(m) : "NaN")
            << "\n";
          if (v[ay] == r.spec.axes[ay].values.back()) d << "\n";
        }
      }
      if (finite == 0) {  // a metric not computed (gap_gain without --gap-gain): no map
        std::filesystem::remove(dat);
        continue;
      }
      std::ostringstream g;
      g << "set terminal pngcairo size 800,640 noenhanced\nset output '" << dir << "/" << name
        << ".png.tmp'\n"
        << "set title '" << name << " over " << r.spec.axes[ax].name << " x "
        << r.spec.axes[ay].name << "'\n"
        << "set xlabel '" << r.spec.axes[ax].name << "'\nset ylabel '" << r.spec.axes[ay].name
        << "'\n"
        << "set view map\nset pm3d at b\nset contour base\nset cntrparam levels auto 8\nunset "
           "surface\n"
        << "set palette rgb 33,13,10\nset cblabel '" << name << "'\n"
        << "splot '" << dat << "' using 1:2:3 with lines lc rgb 'black' notitle\n";
      RunGnuplot(g.str(), dir + "/" + name + ".png");
      std::filesystem::remove(dat);
    }
  }
  // Pareto front: mean error (lower is better) against fine FOV (higher is better).
  const std::string dat = dir + "/pareto.dat", front = dir + "/front.dat";
  std::vector<std::pair<double, double>> pts;
  for (const auto& d : r.designs)
    if (d.valid && std::isfinite(d.metrics[2])) pts.push_back({d.metrics[0], d.metrics[2]});
  {
    std::ofstream a(dat), b(front);
    for (const auto& p : pts) a << p.first << " " << p.second << "\n";
    std::sort(pts.begin(), pts.end(), [](auto& x, auto& y) {
      return x.first > y.first || (x.first == y.first && x.second < y.second);
    });
    double best = INFINITY;
    for (const auto& p : pts)
      if (p.second < best) {
        best = p.second;
        b << p.first << " " << p.second << "\n";
      }
    if (pts.empty()) a << "0 0\n", b << "0 0\n";
  }
  std::ostringstream g;
  g << "set terminal pngcairo size 800,600 noenhanced\nset output '" << dir << "/pareto.png.tmp'\n"
    << "set title 'designs: mean angle error against fine FOV (Pareto front)'\n"
    << "set xlabel 'fine FOV radius [deg]'\nset ylabel 'mean error over the fine FOV [deg]'\n"
    << "plot '" << dat << "' with points pt 7 ps 0.5 title 'designs', '" << front
    << "' with linespoints lw 2 title 'Pareto front'\n";
  RunGnuplot(g.str(), dir + "/pareto.png");
  std::filesystem::remove(dat);
  std::filesystem::remove(front);
}

void MergeTradeFiles(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw InputError("merge: no input files");
  std::string config, axis_names, algorithm;
  TradeResult all;
  std::map<size_t, DesignResult> designs;
  int shards = 0;
  for (const auto& path : inputs) {
    try {
      H5::Exception::dontPrint();
      if (!H5::H5File::isHdf5(path)) throw InputError(path + ": not an HDF5 file");
      H5::H5File f(path, H5F_ACC_RDONLY);
      H5::Group root = f.openGroup("/");
      if (!root.attrExists("complete"))
        throw InputError(path + ": incomplete trade file (no 'complete' attribute)");
      H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
      auto str = [&](const std::string& name) {
        std::string s;
        f.openDataSet(name).read(s, st);
        return s;
      };
      const std::string c = str("config_toml"), an = str("axis_names"), al = str("algorithm");
      int n_sh = 0, grid = 0;
      root.openAttribute("shards").read(H5::PredType::NATIVE_INT32, &n_sh);
      root.openAttribute("grid_n").read(H5::PredType::NATIVE_INT32, &grid);
      if (config.empty()) {
        config = c;
        axis_names = an;
        algorithm = al;
        shards = n_sh;
        all.spec.grid_n = grid;
        all.spec.algorithm = ParseAlgorithm(al);
        root.openAttribute("target_accuracy_deg")
            .read(H5::PredType::NATIVE_DOUBLE, &all.spec.target_accuracy_deg);
        std::stringstream ss(an);
        for (std::string name; std::getline(ss, name, ',');) {
          H5::DataSet ds = f.openDataSet("axes/" + name);
          hsize_t n;
          ds.getSpace().getSimpleExtentDims(&n);
          TradeAxis a{name, std::vector<double>(n)};
          ds.read(a.values.data(), H5::PredType::NATIVE_DOUBLE);
          all.spec.axes.push_back(a);
        }
      } else if (c != config || an != axis_names || al != algorithm || n_sh != shards) {
        throw InputError(path +
                         ": a shard of a different trade study (scenario, axes, algorithm or shard "
                         "count differ)");
      }
      H5::DataSet di = f.openDataSet("design_index");
      hsize_t nd;
      di.getSpace().getSimpleExtentDims(&nd);
      std::vector<uint64_t> idx(nd);
      std::vector<uint8_t> valid(nd);
      if (nd) {
        di.read(idx.data(), H5::PredType::NATIVE_UINT64);
        f.openDataSet("valid").read(valid.data(), H5::PredType::NATIVE_UINT8);
      }
      std::vector<std::string> reasons;
      std::stringstream rs(str("reasons"));
      for (std::string t; std::getline(rs, t, '\n');) reasons.push_back(t);
      std::vector<std::vector<double>> cols;
      for (const auto& m : TradeMetricNames()) {
        std::vector<double> col(nd);
        if (nd) f.openDataSet("metrics/" + m).read(col.data(), H5::PredType::NATIVE_DOUBLE);
        cols.push_back(col);
      }
      for (size_t k = 0; k < nd; ++k) {
        DesignResult d;
        d.index = idx[k];
        d.valid = valid[k];
        d.reason = k < reasons.size() ? reasons[k] : "";
        for (const auto& col : cols) d.metrics.push_back(col[k]);
        designs[d.index] = d;
      }
    } catch (const H5::Exception& e) {
      throw InputError(path + ": cannot read trade file (" + e.getDetailMsg() + ")");
    }
  }
  const size_t total = all.spec.NumDesigns();
  if (designs.size() != total)
    throw InputError("merge: the shards cover " + std::to_string(designs.size()) + " of " +
                     std::to_string(total) + " designs");
  for (auto& [q, d] : designs) all.designs.push_back(d);
  // Write with the original scenario text.
  WriteTradeHdf5(out, ParseScenario(config, out + " (stored scenario)"), all);
}

}  // namespace quadsun
