#include "sim/calibration/errormap_stream.h"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/calibration/streamed_stats.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/pipeline/sweep_output.h"
#include "sim/pipeline/sweep_stream.h"

namespace quadsun {
namespace {

// Block buffers of the fused pass.
struct MapBlock {
  std::vector<double> ax, ay, error, ex, ey, signals;
  std::vector<uint32_t> flags, status;
  std::vector<uint8_t> fine;
  void Resize(size_t m) {
    for (auto* v : {&ax, &ay, &error, &ex, &ey}) v->resize(m);
    signals.resize(4 * m);
    flags.resize(m);
    status.resize(m);
    fine.resize(m);
  }
  MapColumns Columns() {
    return {signals.data(), status.data(), error.data(), flags.data(),
            ex.data(),      ey.data(),     fine.data()};
  }
};

// The map file's per-point datasets (the one list of them).
struct MapFileLayout {
  std::unique_ptr<StreamedDataset> ax, ay, error, ex, ey, flags, status, fine;
  MapFileLayout(H5::Group& root, size_t rows, const Compression& c, bool open,
                Precision precision = Precision::kFloat64) {
    using P = H5::PredType;
    const P& measured = MeasuredType(precision);
    auto add = [&](std::unique_ptr<StreamedDataset>& d, const char* name, const P& t,
                   const char* units) {
      d = open ? std::make_unique<StreamedDataset>(root, name, c)
               : std::make_unique<StreamedDataset>(root, name, t, rows, 1, units, "", c);
    };
    add(ax, "alpha_x", P::NATIVE_DOUBLE, "deg");
    add(ay, "alpha_y", P::NATIVE_DOUBLE, "deg");
    add(error, "error", measured, "deg");
    add(ex, "estimate_alpha_x", measured, "deg");
    add(ey, "estimate_alpha_y", measured, "deg");
    add(flags, "flags", P::NATIVE_UINT32, "bits");
    add(status, "status", P::NATIVE_UINT32, "bits");
    add(fine, "fine", P::NATIVE_UINT8, "1");
  }
  void Write(size_t row0, size_t m, const MapBlock& b, int nt) {
    ax->Write(row0, m, b.ax.data(), nt);
    ay->Write(row0, m, b.ay.data(), nt);
    error->WriteDoubles(row0, m, b.error.data(), nt);
    ex->WriteDoubles(row0, m, b.ex.data(), nt);
    ey->WriteDoubles(row0, m, b.ey.data(), nt);
    flags->Write(row0, m, b.flags.data(), nt);
    status->Write(row0, m, b.status.data(), nt);
    fine->Write(row0, m, b.fine.data(), nt);
  }
};

// The kept grid points of the PNG preview.
struct Preview {
  bool on = false;
  size_t nx = 0, sx = 1, sy = 1, pnx = 0;
  bool Kept(size_t k, size_t* p) const {
    const size_t i = k % nx, j = k / nx;
    if (i % sx || j % sy) return false;
    *p = (j / sy) * pnx + i / sx;
    return true;
  }
};

// The preview of a grid of `total` points whose axes `head` carries, set up in m (off for other
// kinds or preview_max 0).
Preview StartPreview(const AttitudeSet& head, size_t total, size_t preview_max, ErrorMap& m) {
  Preview pv;
  if (preview_max == 0 || head.axis0_name != "alpha_x_deg" ||
      head.axis0.size() * head.axis1.size() != total)
    return pv;  // PNG maps are of grids (WriteMapPng)
  pv.on = true;
  pv.nx = head.axis0.size();
  pv.sx = (head.axis0.size() + preview_max - 1) / preview_max;
  pv.sy = (head.axis1.size() + preview_max - 1) / preview_max;
  m.set.axis0_name = head.axis0_name;
  m.set.axis1_name = head.axis1_name;
  for (size_t i = 0; i < head.axis0.size(); i += pv.sx) m.set.axis0.push_back(head.axis0[i]);
  for (size_t j = 0; j < head.axis1.size(); j += pv.sy) m.set.axis1.push_back(head.axis1[j]);
  pv.pnx = m.set.axis0.size();
  const size_t np = m.set.axis0.size() * m.set.axis1.size();
  m.set.sun.resize(np);
  m.set.t_s.assign(np, 0.0);
  m.error_deg.resize(np);
  m.est_flags.resize(np);
  m.est_alpha_x.resize(np);
  m.est_alpha_y.resize(np);
  m.fine.resize(np);
  m.sweep.n = np;
  m.sweep.status.resize(np);
  m.sweep.signals_V.assign(np * 4, 0.0);
  return pv;
}

void Store(ErrorMap& m, size_t p, const Eigen::Vector3d& sun, const MapBlock& b, size_t j) {
  m.set.sun[p] = sun;
  m.error_deg[p] = b.error[j];
  m.est_flags[p] = b.flags[j];
  m.est_alpha_x[p] = b.ex[j];
  m.est_alpha_y[p] = b.ey[j];
  m.fine[p] = b.fine[j];
  m.sweep.status[p] = b.status[j];
  for (int i = 0; i < 4; ++i) m.sweep.signals_V[p * 4 + i] = b.signals[j * 4 + i];
}

std::string RunName(const ErrorMapStreamOptions& o) {
  std::ostringstream s;
  s.precision(17);
  s << "errormap compression=" << o.compression.Name() << " radius_deg=" << o.radius_deg
    << " threshold_deg=" << o.threshold_deg
    << (o.precision == Precision::kFloat32 ? " precision=float32" : "")
    << (o.shard.empty() ? "" : " shard=" + o.shard);
  return s.str();
}

void WriteAttr(H5::Group& root, const char* name, double v) {
  root.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_DOUBLE, &v);
}

}  // namespace

MapStats MapFileStats(const H5::Group& root, const AttitudeSpec& spec, const ShardInfo& shard,
                      double radius_deg, double threshold_deg, int* passes) {
  const AttitudeBlocks src(spec);
  const StreamedDataset error(root, "error", Compression{}), fine(root, "fine", Compression{});
  const size_t n = error.rows();
  if (fine.rows() != n || shard.first + n > src.size())
    throw InputError("map file: the error and fine columns do not match the attitude set");
  std::vector<double> e, theta;
  std::vector<uint8_t> f;
  auto pass = [&](const MapBlockVisitor& visit) {
    for (size_t k = 0; k < n; k += kReadRows) {
      const size_t m = std::min(kReadRows, n - k);
      e.resize(m);
      f.resize(m);
      theta.resize(m);
      error.ReadDoubles(k, m, e.data());
      fine.Read(k, m, f.data());
      const AttitudeSet b = src.Block(shard.first + k, m);
      for (size_t j = 0; j < m; ++j) theta[j] = OffAxis_deg(b.sun[j]);
      visit(e.data(), f.data(), theta.data(), m);
    }
  };
  return StatsByPasses(pass, radius_deg, threshold_deg, passes);
}

ErrorMap StreamErrorMap(const std::string& path, const Scenario& sc, const Calibration& cal,
                        const ErrorMapStreamOptions& o, ResumeInfo* resume) {
  ResumeInfo info;
  if (!IsHdf5Path(path)) throw InputError("--out '" + path + "': an error map is HDF5 (.h5)");
  const AttitudeBlocks src(sc.attitudes);
  if (src.size() == 0) throw InputError(sc.source + ": the attitude set is empty");
  const ShardInfo shard = ShardRange(o.shard, src.size());
  const size_t n = shard.count, first = shard.first;
  const size_t block = BlockRows(o.block_points);
  const int nt = o.threads > 0 ? o.threads : omp_get_max_threads();
  const AttitudeSet head = src.Block(first, std::min(block, n));

  ErrorMap m;  // statistics and the preview
  m.radius_deg = o.radius_deg;
  m.threshold_deg = o.threshold_deg;
  m.points = n;
  m.shard = shard.Sharded() ? o.shard : "";
  m.source_attitudes = sc.attitudes;
  const Preview pv = shard.Sharded() ? Preview{} : StartPreview(head, src.size(), o.preview_max, m);
  const std::string config = ScenarioToToml(sc), cal_toml = CalibrationToToml(cal),
                    run_name = RunName(o);
  auto check = [&](const H5::Group& root) {
    CheckSameRun(root, config, run_name, path + ".tmp");
    if (ReadStringDataset(root, "calibration_toml") != cal_toml)
      throw InputError(path +
                       ".tmp: cannot resume: it was started with another calibration "
                       "(remove it to start again)");
  };
  WriteResumableHdf5File(
      path, o.resume, check,
      [&](H5::H5File& f, H5::Group& root, bool resumed) {
        if (!resumed) {
          WriteString(root, "config_toml", config);
          WriteString(root, "calibration_toml", cal_toml);
          WriteRunAttribute(root, run_name);
          WriteShardInfo(root, shard);
          WriteAttr(root, "radius_deg", o.radius_deg);
          WriteAttr(root, "threshold_deg", o.threshold_deg);
          WriteGridShape(root, head);
          WritePrecision(root, o.precision);
        }
        MapFileLayout file(root, n, o.compression, resumed, o.precision);
        const size_t done = resumed ? std::min<size_t>(RowsDone(root), n) : 0;
        info.resumed_from = done;
        MapBlock b;
        if (pv.on && done > 0) {  // the preview points of the rows written before: computed again
          b.Resize(1);
          for (size_t k = 0; k < done; ++k) {
            size_t p;
            if (!pv.Kept(k, &p)) continue;
            const AttitudeSet one = GenerateAttitudeBlock(sc.attitudes, k, 1);
            MapPoints(sc, cal, one.sun.data(), 1, k, 1, b.Columns());
            Store(m, p, one.sun[0], b, 0);
          }
        }
        // Each block mapped while the one before is written (OverlapBlocks,
        // sim/io/hdf5_stream.h); its preview points, progress and stop check after its write.
        struct Slot {
          AttitudeSet set;
          MapBlock b;
        };
        OverlapBlocks<Slot>(
            done, n, block,
            [&](Slot& d, size_t r0, size_t mm) {
              d.set = r0 == 0 ? head : src.Block(first + r0, mm);
              d.b.Resize(mm);
              MapPoints(sc, cal, d.set.sun.data(), mm, first + r0, nt, d.b.Columns());
              for (size_t j = 0; j < mm; ++j) PointAngles(d.set, j, d.b.ax[j], d.b.ay[j]);
            },
            [&](const Slot& d, size_t r0, size_t mm) {
              file.Write(r0, mm, d.b, nt);
              MarkRowsDone(f, root, r0 + mm);
            },
            [&](const Slot& d, size_t r0, size_t mm) {
              if (pv.on)
                for (size_t j = 0; j < mm; ++j) {
                  size_t p;
                  if (pv.Kept(r0 + j, &p)) Store(m, p, d.set.sun[j], d.b, j);
                }
              if (o.progress) o.progress("map", r0 + mm, n);
              StopIfRequested(o.stop, r0 + mm, n, path, /*resumable=*/true);
            });
        if (o.progress) o.progress("statistics", 0, n);
        const MapStats st = MapFileStats(root, sc.attitudes, shard, o.radius_deg, o.threshold_deg);
        m.fine_stats = st.fine;
        m.radius_stats = st.radius;
        m.fov_at_accuracy_deg = st.fov_at_accuracy_deg;
        WriteString(root, "stats_json", ErrorMapStatsJson(m, cal));
        ClearRowsDone(root);
      },
      &info.restarted);
  if (resume) *resume = info;
  return m;
}

void ReadMapPreview(const H5::Group& root, const AttitudeSpec& spec, size_t preview_max,
                    ErrorMap& m) {
  if (!spec.As<GridAttitudes>()) return;
  const StreamedDataset error(root, "error", Compression{}), fine(root, "fine", Compression{}),
      flags(root, "flags", Compression{}), status(root, "status", Compression{}),
      ex(root, "estimate_alpha_x", Compression{}), ey(root, "estimate_alpha_y", Compression{});
  const size_t n = error.rows();
  const Preview pv = StartPreview(GenerateAttitudeBlock(spec, 0, 1), n, preview_max, m);
  if (!pv.on) return;
  MapBlock b;
  for (size_t k = 0; k < n; k += kReadRows) {
    const size_t mm = std::min(kReadRows, n - k);
    b.Resize(mm);
    error.ReadDoubles(k, mm, b.error.data());
    fine.Read(k, mm, b.fine.data());
    flags.Read(k, mm, b.flags.data());
    status.Read(k, mm, b.status.data());
    ex.ReadDoubles(k, mm, b.ex.data());
    ey.ReadDoubles(k, mm, b.ey.data());
    std::fill(b.signals.begin(), b.signals.end(), 0.0);  // not in the file
    const AttitudeSet s = GenerateAttitudeBlock(spec, k, mm);
    for (size_t j = 0; j < mm; ++j) {
      size_t p;
      if (pv.Kept(k + j, &p)) Store(m, p, s.sun[j], b, j);
    }
  }
}

ErrorMap MergeErrorMapShards(const std::vector<std::string>& inputs, const std::string& out,
                             int threads, const Compression& c, const std::string& png) {
  ErrorMap m;
  std::string algorithm, name;
  if (!png.empty()) {  // a grid, checked before merging
    H5::H5File f(inputs.at(0), H5F_ACC_RDONLY);
    const Scenario sc =
        ParseScenario(ReadStringDataset(f.openGroup("/"), "config_toml"), inputs[0]);
    if (!sc.attitudes.As<GridAttitudes>())
      throw InputError(
          std::string("--png: the map's attitude set is not a grid (attitudes.kind = \"") +
          sc.attitudes.Kind() + "\")");
  }
  MergeSweepShards(
      inputs, out, threads, c, {"stats_json"},
      [&](H5::H5File&, H5::Group& root, const Scenario& sc) {
        root.openAttribute("radius_deg").read(H5::PredType::NATIVE_DOUBLE, &m.radius_deg);
        root.openAttribute("threshold_deg").read(H5::PredType::NATIVE_DOUBLE, &m.threshold_deg);
        ShardInfo whole;
        m.points = StreamedDataset(root, "error", c).rows();
        const MapStats st = MapFileStats(root, sc.attitudes, whole, m.radius_deg, m.threshold_deg);
        m.fine_stats = st.fine;
        m.radius_stats = st.radius;
        m.fov_at_accuracy_deg = st.fov_at_accuracy_deg;
        // The algorithm's name from a shard's statistics (the calibration is the
        // same in every shard: MergeSweepShards checked).
        H5::H5File s0(inputs[0], H5F_ACC_RDONLY);
        const auto j = nlohmann::json::parse(ReadStringDataset(s0.openGroup("/"), "stats_json"));
        algorithm = j.value("algorithm", "");
        name = sc.name;
        WriteString(root, "stats_json", ErrorMapStatsJson(m, algorithm));
        if (!png.empty()) ReadMapPreview(root, sc.attitudes, kPreviewMaxPerAxis, m);
      });
  if (!png.empty()) WriteMapPng(png, m, "error", ErrorMapPngTitle(name, algorithm));
  return m;
}

}  // namespace quadsun
