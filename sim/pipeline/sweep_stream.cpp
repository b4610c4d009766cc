#include "sim/pipeline/sweep_stream.h"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/pipeline/sweep_output.h"

namespace quadsun {
namespace {

// The sweep file's per-point datasets: created (a new file) or opened (a resumed one), written
// from a block's attitudes and results. The one list of them (WriteHdf5 writes through it too).
class SweepFileLayout {
 public:
  SweepFileLayout(H5::Group& root, const Scenario& sc, size_t rows, bool temperature, bool areas,
                  const Compression& c, bool open, Precision precision = Precision::kFloat64) {
    const H5::PredType& measured = MeasuredType(precision);
    using P = H5::PredType;
    auto add = [&](std::unique_ptr<StreamedDataset>& d, const char* name, const P& t, size_t cols,
                   const char* units, const char* columns = "") {
      d = open ? std::make_unique<StreamedDataset>(root, name, c)
               : std::make_unique<StreamedDataset>(root, name, t, rows, cols, units, columns, c);
    };
    add(sun_, "sun", P::NATIVE_DOUBLE, 3, "1", "sun_x,sun_y,sun_z");
    add(t_, "t", P::NATIVE_DOUBLE, 1, "s");
    if (temperature) add(temp_, "temp_C", P::NATIVE_DOUBLE, 1, "degC");
    add(ax_, "alpha_x", P::NATIVE_DOUBLE, 1, "deg");
    add(ay_, "alpha_y", P::NATIVE_DOUBLE, 1, "deg");
    if (areas)
      add(areas_, "areas", measured, kNumPieces, "mm^2",
          "A,B,C,D,gap_AB,gap_BC,gap_CD,gap_DA,gap_ABCD,outside");
    add(ideal_, "ideal", measured, 4, "V", "A,B,C,D");
    add(signals_, "signals", measured, 4, "V", "A,B,C,D");
    if (sc.sensor.electronics.adc.enabled)
      add(counts_, "counts", P::NATIVE_INT32, 4, "count", "A,B,C,D");
    add(spot_, "spot_centre", measured, 2, "mm", "x_D,y_D");
    add(status_, "status", P::NATIVE_UINT32, 1, "bits");
    add(lit_, "lit", P::NATIVE_INT32, 1, "elements");
  }

  // Rows [row0, row0 + b.Size()) of the file.
  void Write(size_t row0, const AttitudeSet& b, const SweepResults& r, int nt) {
    const size_t m = b.Size();
    col_.resize(m * 3);
    for (size_t k = 0; k < m; ++k)
      for (int i = 0; i < 3; ++i) col_[k * 3 + i] = b.sun[k][i];
    sun_->Write(row0, m, col_.data(), nt);
    t_->Write(row0, m, b.t_s.data(), nt);
    col_.resize(m);
    if (temp_) {
      for (size_t k = 0; k < m; ++k) col_[k] = b.At(k).T_C;
      temp_->Write(row0, m, col_.data(), nt);
    }
    std::vector<double> ay(m);
    for (size_t k = 0; k < m; ++k) PointAngles(b, k, col_[k], ay[k]);
    ax_->Write(row0, m, col_.data(), nt);
    ay_->Write(row0, m, ay.data(), nt);
    if (areas_) areas_->WriteDoubles(row0, m, r.areas_mm2.data(), nt);
    ideal_->WriteDoubles(row0, m, r.ideal_V.data(), nt);
    signals_->WriteDoubles(row0, m, r.signals_V.data(), nt);
    if (counts_) counts_->Write(row0, m, r.counts.data(), nt);
    spot_->WriteDoubles(row0, m, r.spot_mm.data(), nt);
    status_->Write(row0, m, r.status.data(), nt);
    lit_->Write(row0, m, r.lit.data(), nt);
  }

  const StreamedDataset& status() const { return *status_; }

 private:
  std::unique_ptr<StreamedDataset> sun_, t_, temp_, ax_, ay_, areas_, ideal_, signals_, counts_,
      spot_, status_, lit_;
  std::vector<double> col_;
};

void Count(const uint32_t* status, size_t n, size_t& fine, size_t& sat) {
  for (size_t k = 0; k < n; ++k) {
    fine += (status[k] & (kStatusCoarse | kStatusInvalidSun)) == 0;
    sat += (status[k] & kStatusSaturated) != 0;
  }
}

std::string RunName(const Scenario& sc, const StreamOptions& o) {
  return std::string("simulate areas=") + (o.store_areas ? "1" : "0") +
         " compression=" + o.compression.Name() +
         " adc=" + (sc.sensor.electronics.adc.enabled ? "1" : "0") +
         (o.precision == Precision::kFloat32 ? " precision=float32" : "") +
         (o.shard.empty() ? "" : " shard=" + o.shard);
}

}  // namespace

void WriteHdf5(const std::string& path, const Scenario& sc, const AttitudeSet& set,
               const SweepResults& r) {
  WriteHdf5File(path, [&](H5::H5File&, H5::Group& root) {
    WriteString(root, "config_toml", ScenarioToToml(sc));
    SweepFileLayout layout(root, sc, r.n, set.HasTemperature(), !r.areas_mm2.empty(), Compression{},
                           false);
    layout.Write(0, set, r, 0);
    WriteSweepAxes(root, set);
  });
}

StreamSummary StreamSimulate(const std::string& path, const Scenario& sc,
                             const StreamOptions& opt) {
  const AttitudeBlocks src(sc.attitudes);
  if (src.size() == 0) throw InputError(sc.source + ": the attitude set is empty");
  const bool h5 = IsHdf5Path(path);
  if (!h5 && (opt.resume || !opt.shard.empty()))
    throw InputError(path +
                     ": --shard and --resume need an HDF5 output (.h5): a CSV keeps no "
                     "record of the run it belongs to");
  StreamSummary sum;
  sum.shard = ShardRange(opt.shard, src.size());
  const size_t n = sum.shard.count, first = sum.shard.first;
  sum.points = n;
  // An empirical rate term differentiates along the whole set: one block, and no shards.
  const bool whole = EmpiricalUsesRate(sc.sensor.electronics.empirical);
  if (whole && n != src.size())
    throw InputError(sc.source +
                     ": effects.empirical has a rate term, whose rates are differences along the "
                     "whole time series: --shard cannot split it");
  const size_t block = whole ? std::max<size_t>(n, 1) : BlockRows(opt.block_points);
  const int nt = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  const AttitudeSet head = src.Block(first, std::min(block, n));  // axes, temperature
  const bool temperature = head.HasTemperature();
  // Blocks [from, n) of the file: rows k0 - first, simulated while the block before is written
  // (OverlapBlocks, sim/io/hdf5_stream.h).
  struct Block {
    AttitudeSet set;
    SweepResults results;
  };
  auto run =
      [&](size_t from,
          const std::function<void(size_t row0, const AttitudeSet&, const SweepResults&)>& write) {
        OverlapBlocks<Block>(
            from, n, block,
            [&](Block& d, size_t r0, size_t m) {
              d.set = r0 == 0 ? head : src.Block(first + r0, m);
              RunSweepInto(sc.sensor, d.set, sc.seed, nt, opt.store_areas, first + r0, d.results);
            },
            [&](const Block& d, size_t r0, size_t) { write(r0, d.set, d.results); },
            [&](const Block& d, size_t r0, size_t m) {
              Count(d.results.status.data(), m, sum.fine, sum.saturated);
              if (opt.on_block) opt.on_block(first + r0, d.set, d.results);
              if (opt.progress) opt.progress(r0 + m, n);
              StopIfRequested(opt.stop, r0 + m, n, path, /*resumable=*/h5);
            });
      };
  if (!h5) {
    WriteAtomically(path, [&](const std::string& tmp) {
      std::ofstream out(tmp);
      if (!out) throw InputError(path + ": cannot write");
      WriteCsvHeader(out, sc, head, opt.store_areas);
      run(0, [&](size_t, const AttitudeSet& b, const SweepResults& r) {
        WriteCsvRows(out, b, r);
        if (!out) throw InputError(path + ": write failed");
      });
      out.close();
      if (!out) throw InputError(path + ": write failed");
    });
    return sum;
  }
  const std::string config = ScenarioToToml(sc), run_name = RunName(sc, opt);
  auto check = [&](const H5::Group& root) { CheckSameRun(root, config, run_name, path + ".tmp"); };
  WriteResumableHdf5File(
      path, opt.resume, check,
      [&](H5::H5File& f, H5::Group& root, bool resumed) {
        if (!resumed) {
          WriteString(root, "config_toml", config);
          WriteRunAttribute(root, run_name);
          WriteShardInfo(root, sum.shard);
          WriteSweepAxes(root, head);
          WritePrecision(root, opt.precision);
        }
        SweepFileLayout layout(root, sc, n, temperature, opt.store_areas, opt.compression, resumed,
                               opt.precision);
        const size_t done = resumed ? std::min<size_t>(RowsDone(root), n) : 0;
        sum.resume.resumed_from = done;
        for (size_t r0 = 0; r0 < done; r0 += block) {  // the counts of the rows already written
          std::vector<uint32_t> st(std::min(block, done - r0));
          layout.status().Read(r0, st.size(), st.data());
          Count(st.data(), st.size(), sum.fine, sum.saturated);
        }
        run(done, [&](size_t r0, const AttitudeSet& b, const SweepResults& r) {
          layout.Write(r0, b, r, nt);
          MarkRowsDone(f, root, r0 + b.Size());
        });
        ClearRowsDone(root);
      },
      &sum.resume.restarted);
  return sum;
}

}  // namespace quadsun
