// The compiled part of the Python package, quadsun._quadsun (Debian's /usr/bin/python3, pybind11,
// numpy). Every function is the library call the CLI makes, with numpy arrays in and out; the GIL
// is released around the C++ work (OpenMP threads as in the CLI: `threads` = 0 is OpenMP's
// default), which long calls run on a worker thread so that Ctrl-C is honoured (Interruptible); an
// InputError becomes _quadsun.Error with the CLI's one-line message and its data as attributes
// (kind: "bad_value" | "bad_type" | "unknown_key" | "missing_file", file, line, key), which the package
// (python/quadsun/_api.py: signatures, numpydoc, exceptions by kind, result types) wraps.
// Reference: docs/python.md.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <future>
#include <iterator>
#include <sstream>
#include <thread>

#include "geometry/disc_area.h"
#include "geometry/disc_area_batch.h"
#include "models/effects.h"
#include "models/processing/ratios.h"
#include "quadsun/version.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/calibration/process_recording.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/io/errors.h"
#include "sim/io/format.h"
#include "sim/io/recording.h"
#include "sim/io/row_filter.h"
#include "sim/pipeline/cancel.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace py = pybind11;

namespace quadsun {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

template <class T>
py::array_t<T> NewArray(std::vector<py::ssize_t> shape, const T* data) {
  py::array_t<T> a(shape);
  size_t n = 1;
  for (auto s : shape) n *= static_cast<size_t>(s);
  std::copy(data, data + n, a.mutable_data());
  return a;
}

// A 1-D array of n values, or a scalar broadcast to n.
std::vector<double> Broadcast(const Array& a, size_t n, const char* what) {
  if (a.ndim() == 0 || a.size() == 1) return std::vector<double>(n, *a.data());
  if (a.ndim() != 1 || static_cast<size_t>(a.size()) != n) {
    std::string shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      if (i) shape += ", ";
      shape += std::to_string(a.shape(i));
    }
    throw InputError(std::string(what) + ": expected a scalar or " + std::to_string(n) +
                     " values, got shape (" + shape + ")");
  }
  return std::vector<double>(a.data(), a.data() + n);
}

// An n x m array (n x m or, for m = 1, n).
void CheckShape(const Array& a, py::ssize_t m, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != m)
    throw InputError(std::string(what) + ": expected an array of shape (n, " + std::to_string(m) +
                     ")");
}

// Runs f (C++ only: no Python object may be touched) with the GIL released. interruptible: on a
// worker thread, while this thread polls Python's signal handlers every 50 ms; a Ctrl-C (the
// handler raising KeyboardInterrupt) requests a cancel (sim/pipeline/cancel.h), waits for the worker to
// stop at its next checkpoint, and raises the KeyboardInterrupt here. f's exceptions are rethrown
// here either way. (A worker thread costs ~50 us: short calls run directly.)
void Released(bool interruptible, const std::function<void()>& f) {
  if (!interruptible) {
    py::gil_scoped_release release;
    f();
    return;
  }
  std::exception_ptr error;
  std::promise<void> finished;
  std::future<void> done = finished.get_future();
  bool interrupted = false;
  std::thread worker([&] {
    try {
      f();
    } catch (...) {
      error = std::current_exception();
    }
    finished.set_value();
  });
  {
    py::gil_scoped_release release;
    while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      if (interrupted) continue;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        RequestCancel();
      }
    }
  }
  worker.join();
  if (interrupted) {
    ClearCancel();
    throw py::error_already_set();
  }
  if (error) std::rethrow_exception(error);
}

// A path argument: str or any os.PathLike (pathlib.Path ...), through os.fspath.
std::string FsPath(const py::object& p) {
  const py::object s = py::module_::import("os").attr("fspath")(p);
  if (!py::isinstance<py::str>(s))
    throw py::type_error("path: expected str or os.PathLike of str, got " +
                         py::str(p.get_type()).cast<std::string>());
  return s.cast<std::string>();
}

// ---------------------------------------------------------------------------------------------
// Scenarios: the TOML (a file or text) and the --set overrides; every set() reloads and validates.
class PyScenario {
 public:
  static PyScenario Load(const py::object& path, const std::vector<std::string>& sets) {
    PyScenario s;
    s.path_ = FsPath(path);
    s.sets_ = sets;
    s.Reload();
    return s;
  }
  static PyScenario FromToml(const std::string& text, const std::string& name,
                             const std::vector<std::string>& sets) {
    PyScenario s;
    s.text_ = text;
    s.name_ = name;
    s.sets_ = sets;
    s.Reload();
    return s;
  }
  PyScenario& Set(const std::string& key, const py::object& value) {
    sets_.push_back(key + "=" + TomlLiteral(value));
    try {
      Reload();
    } catch (...) {
      sets_.pop_back();
      Reload();
      throw;
    }
    return *this;
  }
  const Scenario& Get() const { return sc_; }
  // What rebuilds it (pickle, copy): the file or the text, and the overrides in order.
  py::tuple State() const { return py::make_tuple(path_, text_, name_, sets_); }
  static PyScenario FromState(const py::tuple& t) {
    if (t.size() != 4) throw InputError("Scenario state: expected (path, text, name, sets)");
    PyScenario s;
    s.path_ = t[0].cast<std::string>();
    s.text_ = t[1].cast<std::string>();
    s.name_ = t[2].cast<std::string>();
    s.sets_ = t[3].cast<std::vector<std::string>>();
    s.Reload();
    return s;
  }

 private:
  void Reload() {
    sc_ = path_.empty() ? ParseScenario(text_, name_, sets_) : LoadScenario(path_, sets_);
  }
  static std::string TomlLiteral(const py::object& v) {
    // numpy scalars and arrays (np.int64, np.float32, np.bool_, ndarray): their Python values.
    if (py::hasattr(v, "dtype") && py::hasattr(v, "tolist")) return TomlLiteral(v.attr("tolist")());
    if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
    if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
    if (py::isinstance<py::float_>(v)) return py::repr(v).cast<std::string>();
    if (py::isinstance<py::str>(v)) {
      std::string s = "\"";
      for (char c : v.cast<std::string>()) {
        if (c == '"' || c == '\\') s += '\\';
        s += c;
      }
      return s + "\"";
    }
    if (py::isinstance<py::sequence>(v)) {
      std::string s = "[";
      for (const auto& e : v.cast<py::sequence>())
        s += (s.size() > 1 ? ", " : "") + TomlLiteral(py::reinterpret_borrow<py::object>(e));
      return s + "]";
    }
    throw InputError("Scenario.set: a value must be a bool, number, string or list, got " +
                     py::str(v.get_type()).cast<std::string>());
  }
  std::string path_, text_, name_;
  std::vector<std::string> sets_;
  Scenario sc_;
};

// ---------------------------------------------------------------------------------------------
py::array_t<double> Areas(const Array& cx, const Array& cy, double diameter, double element_size,
                          double gap) {
  const size_t n = static_cast<size_t>(std::max(cx.size(), cy.size()));
  const std::vector<double> x = Broadcast(cx, n, "cx"), y = Broadcast(cy, n, "cy");
  DetectorLayout L;
  L.element_size_mm = element_size;
  L.gap_mm = gap;
  if (!(diameter >= 0) || !std::isfinite(diameter))
    throw InputError("diameter: must be finite and >= 0 (got " + FormatShortest(diameter) + ")");
  if (const std::string m = L.Validate(); !m.empty()) throw InputError(m);
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(x[k]) || !std::isfinite(y[k]))
      throw InputError("spot " + std::to_string(k) + ": centre not finite");
  py::array_t<double> out({static_cast<py::ssize_t>(n), py::ssize_t{10}});
  double* o = out.mutable_data();
  Released(n > 1000000, [&] { DiscPiecesBatch(n, x.data(), y.data(), 0.5 * diameter, L, o); });
  return out;
}

// The set's axes as (dimension, values [deg]) pairs, slow axis first ("alpha_y", "alpha_x" of a
// grid; "theta", "phi" of a cone; "rotation" of a ground test); empty for other sets.
py::list AxesOf(const AttitudeSet& set) {
  py::list axes;
  auto dim = [](const std::string& name) {
    return name.size() > 4 && name.compare(name.size() - 4, 4, "_deg") == 0
               ? name.substr(0, name.size() - 4)
               : name;
  };
  const size_t n1 = set.axis1.empty() ? 1 : set.axis1.size();
  if (set.axis0.empty() || set.axis0.size() * n1 != set.Size()) return axes;
  if (!set.axis1.empty())
    axes.append(py::make_tuple(
        dim(set.axis1_name),
        NewArray<double>({static_cast<py::ssize_t>(set.axis1.size())}, set.axis1.data())));
  axes.append(py::make_tuple(
      dim(set.axis0_name),
      NewArray<double>({static_cast<py::ssize_t>(set.axis0.size())}, set.axis0.data())));
  return axes;
}

// alpha_x, alpha_y [deg] of each point, as the CLI's files have them (PointAngles: of a grid, its
// axis values exactly).
void SetAngles(const AttitudeSet& set, std::vector<double>& ax, std::vector<double>& ay) {
  ax.resize(set.Size());
  ay.resize(set.Size());
  for (size_t k = 0; k < set.Size(); ++k) PointAngles(set, k, ax[k], ay[k]);
}

py::dict SweepDict(const AttitudeSet& set, const SweepResults& r, bool areas,
                   DetectorFamily family) {
  const auto n = static_cast<py::ssize_t>(r.n);
  py::dict d;
  std::vector<double> sun(r.n * 3), ax, ay, x0(r.n), y0(r.n);
  SetAngles(set, ax, ay);
  for (size_t k = 0; k < r.n; ++k) {
    for (int i = 0; i < 3; ++i) sun[k * 3 + i] = set.sun[k][i];
    const Ratios q = ComputeRatios({r.signals_V[k * 4], r.signals_V[k * 4 + 1],
                                    r.signals_V[k * 4 + 2], r.signals_V[k * 4 + 3]},
                                   RatioFormulaOf(family));
    x0[k] = q.valid ? q.x0 : NAN;
    y0[k] = q.valid ? q.y0 : NAN;
  }
  d["sun"] = NewArray<double>({n, 3}, sun.data());
  d["t"] = NewArray<double>({n}, set.t_s.data());
  if (set.HasTemperature()) {
    std::vector<double> T(r.n);
    for (size_t k = 0; k < r.n; ++k) T[k] = set.At(k).T_C;
    d["temp_C"] = NewArray<double>({n}, T.data());
  }
  d["alpha_x"] = NewArray<double>({n}, ax.data());
  d["alpha_y"] = NewArray<double>({n}, ay.data());
  d["signals"] = NewArray<double>({n, 4}, r.signals_V.data());
  d["ideal"] = NewArray<double>({n, 4}, r.ideal_V.data());
  if (r.counts.size() == r.n * 4) d["counts"] = NewArray<int32_t>({n, 4}, r.counts.data());
  if (areas && r.areas_mm2.size() == r.n * 10)
    d["areas"] = NewArray<double>({n, 10}, r.areas_mm2.data());
  d["spot_centre"] = NewArray<double>({n, 2}, r.spot_mm.data());
  d["x0"] = NewArray<double>({n}, x0.data());
  d["y0"] = NewArray<double>({n}, y0.data());
  d["lit"] = NewArray<int32_t>({n}, r.lit.data());
  d["status"] = NewArray<uint32_t>({n}, r.status.data());
  d["axes"] = AxesOf(set);
  d["time_series"] = set.axis0.empty() && r.n > 1 && set.t_s[r.n - 1] > set.t_s[0];
  return d;
}

AttitudeSet SetFromSun(const Scenario& sc, const Array& sun) {
  CheckShape(sun, 3, "sun");
  AttitudeSet set;
  set.temperature = sc.attitudes.temperature;
  const size_t n = static_cast<size_t>(sun.shape(0));
  set.sun.resize(n);
  set.t_s.assign(n, 0.0);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d s(sun.at(k, 0), sun.at(k, 1), sun.at(k, 2));
    if (!s.allFinite() || std::abs(s.norm() - 1) > 1e-6)
      throw InputError("sun row " + std::to_string(k) + ": not a unit vector");
    set.sun[k] = s;
  }
  return set;
}

py::dict SimulatePy(const PyScenario& ps, const std::optional<Array>& sun, int threads,
                    bool areas) {
  const Scenario& sc = ps.Get();
  const AttitudeSet set = sun ? SetFromSun(sc, *sun) : GenerateAttitudes(sc.attitudes);
  if (set.Size() == 0 && !sun) throw InputError(sc.source + ": the attitude set is empty");
  SweepResults r;
  Released(true, [&] { r = RunSweep(sc.sensor, set, sc.seed, threads, areas); });
  return SweepDict(set, r, areas, sc.sensor.detector.family);
}

// A recording from a path (with the CLI's channel and row options) or from arrays.
Recording RecordingOf(const py::object& rec, const std::string& channels, bool invert,
                      double reference_V, const RowSelection& rows, SplitRole role,
                      bool require_sun, bool skip_nan_rows) {
  Recording r;
  if (py::isinstance<py::str>(rec) || py::hasattr(rec, "__fspath__")) {
    ChannelMap map = channels.empty() ? ChannelMap{} : ParseChannelMap(channels);
    map.invert = invert;
    map.reference_V = reference_V;
    r = ReadRecording(FsPath(rec),
                      {.map = map, .skip_nan_rows = skip_nan_rows, .require_sun = require_sun});
  } else if (py::isinstance<py::dict>(rec)) {
    const py::dict d = rec.cast<py::dict>();
    if (!d.contains("signals")) throw InputError("recording: the dict needs 'signals' (n, 4)");
    const Array s = d["signals"].cast<Array>();
    CheckShape(s, 4, "recording['signals']");
    const size_t n = static_cast<size_t>(s.shape(0));
    ChannelMap polarity;
    polarity.invert = invert;
    polarity.reference_V = reference_V;
    CheckChannelMap(polarity);
    r.path = "<arrays>";
    for (size_t k = 0; k < n; ++k) {
      Channels c{s.at(k, 0), s.at(k, 1), s.at(k, 2), s.at(k, 3)};
      for (double& v : c) {
        if (!std::isfinite(v))
          throw InputError("recording['signals'] row " + std::to_string(k) + ": not finite");
        if (invert) v = reference_V - v;
      }
      r.signals.push_back(c);
      r.line.push_back(static_cast<int>(k));
    }
    r.has_sun = d.contains("sun");
    if (r.has_sun) {
      const Array sun = d["sun"].cast<Array>();
      CheckShape(sun, 3, "recording['sun']");
      if (static_cast<size_t>(sun.shape(0)) != n)
        throw InputError("recording: 'sun' and 'signals' differ in length");
      for (size_t k = 0; k < n; ++k) {
        const Eigen::Vector3d v(sun.at(k, 0), sun.at(k, 1), sun.at(k, 2));
        if (!v.allFinite() || std::abs(v.norm() - 1) > 1e-6 || !(v.z() > 0))
          throw InputError("recording['sun'] row " + std::to_string(k) +
                           ": not a unit vector with sz > 0");
        r.sun.push_back(v);
      }
    } else {
      if (require_sun) throw InputError("recording: the dict needs 'sun' (n, 3), the truth");
      r.sun.assign(n, Eigen::Vector3d::UnitZ());
    }
    for (const auto& [key, val] : d) {
      const std::string k = py::str(key).cast<std::string>();
      if (k == "signals" || k == "sun") continue;
      const Array a = val.cast<Array>();
      if (a.ndim() == 2 && static_cast<size_t>(a.shape(0)) == n) {
        // A column block, as Scenario.simulate returns them (ideal, areas, spot_centre ...):
        // columns key_A..key_D for four, else key_0, key_1 ... (the CSV writer's names for four).
        for (py::ssize_t j = 0; j < a.shape(1); ++j) {
          std::vector<double> col(n);
          for (size_t q = 0; q < n; ++q) col[q] = a.at(q, j);
          r.aux[k + "_" + (a.shape(1) == 4 ? std::string(1, char('A' + j)) : std::to_string(j))] =
              col;
        }
        continue;
      }
      const std::vector<double> v = Broadcast(a, n, k.c_str());
      if (k == "t")
        r.t_s = v;
      else
        r.aux[k] = v;
    }
  } else {
    throw InputError("recording: expected a path or a dict of arrays (signals, sun, t ...)");
  }
  SelectRows(r, rows, role);
  return r;
}

Calibration CalibrateFrom(const PyScenario& ps, const py::object& recording,
                          const std::string& algorithm, int order, int order_2d, bool compensate,
                          bool gap_aware_sum, double saturation_level, double k, double k_G,
                          const std::string& channels, bool invert, double reference_V,
                          const RowSelection& rows, int threads) {
  const Scenario& sc = ps.Get();
  CalibrationOptions o;
  o.algorithm = AlgorithmNamed(algorithm, "");
  o.order = order;
  o.order_2d = order_2d;
  o.compensate = compensate;
  o.gap_aware_sum = gap_aware_sum;
  o.saturation_level_V = saturation_level;
  o.k = k;
  o.k_G = k_G;
  CalibrationSet set;
  if (!recording.is_none()) {
    const Recording rec =
        RecordingOf(recording, channels, invert, reference_V, rows, SplitRole::kTrain, true, false);
    set = {rec.sun, rec.signals, rec.path};
  }
  Calibration cal;
  Released(true, [&] {
    if (recording.is_none()) set = SimulateCalibrationSet(sc, sc.seed, threads);
    cal = Calibrate(set, Design::Of(sc.sensor), o);
  });
  return cal;
}

py::dict EstimatesDict(const std::vector<Estimate>& est) {
  const auto n = static_cast<py::ssize_t>(est.size());
  std::vector<double> sun(est.size() * 3), ax(est.size()), ay(est.size()), x(est.size() * 2);
  std::vector<uint8_t> valid(est.size());
  std::vector<uint32_t> flags(est.size());
  std::vector<int32_t> lit(est.size());
  for (size_t k = 0; k < est.size(); ++k) {
    const Estimate& e = est[k];
    valid[k] = e.valid;
    flags[k] = e.flags;
    lit[k] = e.lit;
    for (int i = 0; i < 3; ++i) sun[k * 3 + i] = e.valid ? e.sun[i] : NAN;
    ax[k] = e.valid ? AlphaX_deg(e.sun) : NAN;
    ay[k] = e.valid ? AlphaY_deg(e.sun) : NAN;
    x[k * 2] = e.valid ? e.x_mm : NAN;
    x[k * 2 + 1] = e.valid ? e.y_mm : NAN;
  }
  py::dict d;
  d["sun"] = NewArray<double>({n, 3}, sun.data());
  d["alpha_x"] = NewArray<double>({n}, ax.data());
  d["alpha_y"] = NewArray<double>({n}, ay.data());
  d["spot_centre"] = NewArray<double>({n, 2}, x.data());
  d["valid"] = NewArray<uint8_t>({n}, valid.data()).attr("astype")("bool");
  d["flags"] = NewArray<uint32_t>({n}, flags.data());
  d["lit"] = NewArray<int32_t>({n}, lit.data());
  return d;
}

// One sample may be given as shape (4,): its results then come without the sample axis.
py::dict ProcessSignals(const Calibration& cal, const Array& given, int threads) {
  const bool single = given.ndim() == 1 && given.shape(0) == 4;
  const Array signals = single ? Array(Array(given).reshape({1, 4})) : given;
  CheckShape(signals, 4, "signals");
  Recording rec;
  rec.path = "<arrays>";
  rec.has_sun = false;
  const size_t n = static_cast<size_t>(signals.shape(0));
  for (size_t k = 0; k < n; ++k) {
    const Channels c{signals.at(k, 0), signals.at(k, 1), signals.at(k, 2), signals.at(k, 3)};
    for (int i = 0; i < 4; ++i)
      if (!std::isfinite(c[i]))
        throw InputError("signals row " + std::to_string(k) + " column " + std::to_string(i) +
                         ": not finite (" + FormatShortest(c[i]) + ")");
    rec.signals.push_back(c);
  }
  rec.sun.assign(n, Eigen::Vector3d::UnitZ());
  if (n == 0) return EstimatesDict({});  // empty in, empty out
  ProcessedRecording p;
  Released(n > 100000, [&] { p = ProcessRecording(cal, rec, 5.0, 0.1, threads); });
  py::dict out = EstimatesDict(p.estimates);
  if (single)
    for (const auto& [key, val] : out) out[key] = val[py::int_(0)];
  return out;
}

py::object Json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

py::dict ProcessRecordingPy(const Calibration& cal, const py::object& recording, double radius,
                            double threshold, const std::string& channels, bool invert,
                            double reference_V, const RowSelection& rows, int threads) {
  const Recording rec =
      RecordingOf(recording, channels, invert, reference_V, rows, SplitRole::kTest, false, false);
  ProcessedRecording p;
  Released(true, [&] { p = ProcessRecording(cal, rec, radius, threshold, threads); });
  py::dict d = EstimatesDict(p.estimates);
  const auto n = static_cast<py::ssize_t>(p.error_deg.size());
  d["error"] = NewArray<double>({n}, p.error_deg.data());
  d["stats"] = Json(ProcessedStatsJson(p, cal, rec));
  return d;
}

py::dict ErrorMapPy(const PyScenario& ps, const std::optional<Calibration>& given,
                    const std::string& algorithm, double radius, double threshold, int threads) {
  const Scenario& sc = ps.Get();
  CheckMapLimits(radius, threshold, "");
  Calibration cal;
  ErrorMap m;
  Released(true, [&] {
    CalibrationOptions o;
    if (!given) o.algorithm = AlgorithmNamed(algorithm, "");
    cal = MapCalibration(sc, given ? &*given : nullptr, "calibration", o, threads);
    m = ComputeErrorMap(sc, cal, radius, threshold, threads);
  });
  const auto n = static_cast<py::ssize_t>(m.set.Size());
  std::vector<double> ax, ay;
  SetAngles(m.set, ax, ay);
  py::dict d;
  d["alpha_x"] = NewArray<double>({n}, ax.data());
  d["alpha_y"] = NewArray<double>({n}, ay.data());
  d["error"] = NewArray<double>({n}, m.error_deg.data());
  d["estimate_alpha_x"] = NewArray<double>({n}, m.est_alpha_x.data());
  d["estimate_alpha_y"] = NewArray<double>({n}, m.est_alpha_y.data());
  d["flags"] = NewArray<uint32_t>({n}, m.est_flags.data());
  d["status"] = NewArray<uint32_t>({n}, m.sweep.status.data());
  d["fine"] = NewArray<uint8_t>({n}, m.fine.data()).attr("astype")("bool");
  d["signals"] = NewArray<double>({n, 4}, m.sweep.signals_V.data());
  d["axes"] = AxesOf(m.set);
  d["time_series"] = false;
  d["stats"] = Json(ErrorMapStatsJson(m, cal));
  d["calibration"] = py::cast(cal);
  return d;
}

py::object DiagnosePy(const PyScenario& ps, const py::object& recording, bool truthless,
                      bool fit_intensity, const std::vector<std::string>& effects, double noise,
                      int max_effects, double significance, const std::string& channels,
                      bool invert, double reference_V, const RowSelection& rows,
                      const std::string& report, int threads) {
  PyScenario nominal = ps;  // truthless: the nominal attitude set is not used (as the CLI does)
  if (truthless) nominal.Set("attitudes.kind", py::str("grid"));
  const Scenario& sc = nominal.Get();
  DiagnosisOptions o;
  o.truthless = truthless;
  o.fit_intensity = fit_intensity;
  o.library = effects;
  o.noise_sigma_V = noise;
  o.max_effects = max_effects;
  o.significance_bic = significance;
  o.inverted_given = invert;
  o.selection = rows.Describe();
  o.threads = threads;
  const Recording rec = RecordingOf(recording, channels, invert, reference_V, rows,
                                    SplitRole::kTrain, !truthless, true);
  const bool in_memory =
      !(py::isinstance<py::str>(recording) || py::hasattr(recording, "__fspath__"));
  std::string json, fitted, markdown;
  Released(true, [&] {
    Diagnosis d = Diagnose(sc, rec, o);
    const ReportFigures figures =
        report.empty() ? ReportFigures{} : WriteDiagnosisReport(report, d);
    json = DiagnosisJson(d, figures);
    markdown = DiagnosisMarkdown(d, figures);
    // A recording in memory has no file for the fitted model's attitude set to name: the fitted
    // scenario keeps the nominal's (simulate(sun) runs it at the recording's directions).
    if (in_memory) d.fitted.attitudes = ps.Get().attitudes;
    fitted = ScenarioToToml(d.fitted);
  });
  py::dict out;
  out["report"] = Json(json);
  out["fitted_toml"] = fitted;
  out["markdown"] = markdown;
  return out;
}

RowSelection Rows(const std::string& where, const std::string& split, bool average_repeats) {
  RowSelection r;
  r.where = where;
  r.split = split;
  r.average_repeats = average_repeats;
  return r;
}

}  // namespace
}  // namespace quadsun

// The bindings are positional and undocumented on purpose: the package's Python layer
// (python/quadsun/_api.py) is the API, with its signatures, defaults and numpydoc docstrings.
PYBIND11_MODULE(_quadsun, m) {
  using namespace quadsun;
  // numpy's C API set up once, here, under the import's GIL: pybind11 2.10 does it lazily in a
  // function-local static on the first array, which deadlocks when two threads reach it at once
  // with numpy not yet imported (one waits on the static's guard holding the GIL, the other
  // imports numpy and needs the GIL).
  py::module_::import("numpy");
  py::detail::npy_api::get();
  m.doc() = "quadsun's compiled core; the API is the package quadsun (docs/python.md).";
  static py::exception<InputError> error(m, "Error", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      // The exception object made here, its attributes set, so Python chooses its class from
      // `kind` (python/quadsun/_api.py, _call) instead of reading the message.
      py::object err = py::reinterpret_borrow<py::object>(error.ptr())(e.what());
      err.attr("kind") = InputErrorKindName(e.kind());
      err.attr("file") = e.where().file;
      err.attr("line") = e.where().line;
      err.attr("key") = e.where().key;
      PyErr_SetObject(error.ptr(), err.ptr());
    } catch (const Cancelled&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);  // another thread's Ctrl-C (sim/pipeline/cancel.h)
    }
  });
  m.attr("__version__") = kVersion;
  py::list pieces;
  for (int i = 0; i < 10; ++i) pieces.append(PieceName(Piece(i)));
  m.attr("PIECES") = py::tuple(pieces);
  // The bits of `status` (models/sensor_model.h) and `flags` (models/processing/processor.h).
  py::dict status, flags;
  status["INVALID_SUN"] = uint32_t{kStatusInvalidSun};
  status["SPOT_OFF"] = uint32_t{kStatusSpotOff};
  status["COARSE"] = uint32_t{kStatusCoarse};
  status["SATURATED"] = uint32_t{kStatusSaturated};
  status["ADC_CLIPPED"] = uint32_t{kStatusAdcClipped};
  flags["DARK"] = uint32_t{kEstDark};
  flags["COARSE"] = uint32_t{kEstCoarse};
  flags["SATURATED"] = uint32_t{kEstSaturated};
  flags["COMPENSATED"] = uint32_t{kEstCompensated};
  flags["COMPENSATION_FAILED"] = uint32_t{kEstCompensationFailed};
  flags["NOT_CONVERGED"] = uint32_t{kEstNotConverged};
  m.attr("STATUS_BITS") = status;
  m.attr("FLAG_BITS") = flags;

  m.def("areas", &Areas);
  // The forward model's keys with their units and defaults: [(dotted key, unit, default)], the
  // design keys first, then every effect switch's in chain order (models/effects.h).
  m.def("sensor_fields", [] {
    py::list out;
    SensorConfig c;
    ForEachSensorField(c, [&](const std::string& key, auto& member, const char* unit) {
      using T = std::decay_t<decltype(member)>;
      py::object v;
      if constexpr (std::is_same_v<T, Channels>)
        v = py::cast(std::vector<double>(member.begin(), member.end()));
      else
        v = py::cast(member);
      out.append(py::make_tuple(key, unit, v));
    });
    return out;
  });
  m.def("diagnosis_library", [] { return EffectLibrary(); });

  py::class_<PyScenario>(m, "Scenario")
      .def_static("load", &PyScenario::Load)
      .def_static("from_toml", &PyScenario::FromToml)
      .def_static("from_state", &PyScenario::FromState)
      .def("state", &PyScenario::State)
      .def("set", &PyScenario::Set, py::return_value_policy::reference_internal)
      .def("to_toml", [](const PyScenario& s) { return ScenarioToToml(s.Get()); })
      .def("name", [](const PyScenario& s) { return s.Get().name; })
      .def("seed", [](const PyScenario& s) { return s.Get().seed; })
      .def("source", [](const PyScenario& s) { return s.Get().source; })
      .def("simulate", &SimulatePy);

  py::class_<Calibration>(m, "Calibration")
      .def_static("load", [](const py::object& path) { return ReadCalibration(FsPath(path)); })
      .def_static("from_toml", &ParseCalibration)
      .def("to_toml", &CalibrationToToml)
      .def("algorithm", [](const Calibration& c) { return AlgorithmName(c.algorithm); })
      .def("k_G", [](const Calibration& c) { return c.k_G; })
      .def("warnings", [](const Calibration& c) { return c.warnings; })
      .def("fit_rms_mm", [](const Calibration& c) { return c.fit.rms_mm; })
      .def("process", &ProcessSignals)
      .def("process_recording", &ProcessRecordingPy);

  py::class_<RowSelection>(m, "Rows").def(py::init(&Rows));
  m.def("calibrate", &CalibrateFrom);
  m.def("errormap", &ErrorMapPy);
  m.def("diagnose", &DiagnosePy);
}
