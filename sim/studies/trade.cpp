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
#include "sim/pipeline/sweep.h"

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
  else if (axis == "psd_length_mm")
    S.detector.psd.resistance_length_mm = v;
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

std::string TradeRunIdentity(const Scenario& base, const TradeSpec& spec) {
  // FNV-1a of the resolved scenario: a one-line digest of what the designs are made from.
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : ScenarioToToml(base)) h = (h ^ c) * 1099511628211ull;
  std::ostringstream s;
  s.precision(17);
  s << "trade scenario=" << std::hex << h << std::dec
    << " algorithm=" << AlgorithmName(spec.algorithm) << " grid=" << spec.grid_n
    << " target=" << spec.target_accuracy_deg << " gap_gain=" << spec.gap_gain
    << " shard=" << spec.shard << "/" << spec.shards;
  for (const TradeAxis& a : spec.axes) {
    s << " " << a.name << "=";
    for (size_t i = 0; i < a.values.size(); ++i) s << (i ? ";" : "") << a.values[i];
  }
  return s.str();
}

FILE* OpenCheckpoint(const std::string& path, const std::string& run, bool resume,
                     std::vector<DesignResult>& done) {
  done.clear();
  const std::string header = "# run " + run;
  bool fresh = true;
  if (resume) {
    std::ifstream in(path);
    std::string first;
    const bool whole_line = std::getline(in, first) && !in.eof();
    if (whole_line) {  // a first line a kill cut, or none: nothing was finished
      if (first != header)
        throw InputError(path + ": cannot resume: it was started as '" +
                         (first.rfind("# run ", 0) == 0 ? first.substr(6) : first) +
                         "', this run is '" + run + "' (remove it to start again)");
      done = ReadCheckpoint(path);
      fresh = false;
    }
  }
  FILE* f = std::fopen(path.c_str(), fresh ? "w" : "a");
  if (!f) throw InputError(path + ": cannot write the checkpoint");
  if (fresh) {
    std::fputs((header + "\n").c_str(), f);
    std::fflush(f);
  }
  return f;
}

std::vector<DesignResult> ReadCheckpoint(const std::string& path) {
  std::vector<DesignResult> out;
  std::ifstream in(path);
  const size_t nm = TradeMetricNames().size();
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("# ", 0) == 0) continue;  // the run line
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

}  // namespace quadsun
