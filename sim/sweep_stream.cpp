#include "sim/sweep_stream.h"

#include <H5Cpp.h>
#include <libdeflate.h>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <memory>

#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/sweep.h"
#include "sim/sweep_output.h"

namespace quadsun {

Compression Compression::Parse(const std::string& text) {
  const std::string bad = "--compression '" + text +
                          "': expected none, gzip, gzip:N (N in 1-9), optionally followed by "
                          "',shuffle'";
  std::string t = text;
  Compression c;
  const size_t comma = t.find(',');
  if (comma != std::string::npos) {
    if (t.substr(comma) != ",shuffle") throw InputError(bad);
    c.shuffle = true;
    t = t.substr(0, comma);
  }
  if (t == "none") {
    if (c.shuffle) throw InputError(bad);
    c.level = 0;
    return c;
  }
  if (t == "gzip") return c;
  if (t.size() == 6 && t.rfind("gzip:", 0) == 0 && t[5] >= '1' && t[5] <= '9') {
    c.level = t[5] - '0';
    return c;
  }
  throw InputError(bad);
}

namespace {

constexpr size_t kChunkRows = 16384;

// One zlib-format stream of `in` (what HDF5's deflate filter reads), by libdeflate: the same
// format as zlib's compress2, 1.7x faster here at level 1 (docs/output.md).
bool Deflate(const unsigned char* in, size_t n, unsigned char* out, size_t cap, int level,
             size_t* size) {
  libdeflate_compressor* d = libdeflate_alloc_compressor(level);
  if (!d) return false;
  *size = libdeflate_zlib_compress(d, in, n, out, cap);
  libdeflate_free_compressor(d);
  return *size > 0;
}

// One HDF5 dataset written block by block: chunked datasets by direct chunk writes of chunks
// compressed in parallel; the small contiguous ones (<= 4096 values: a single block) at once.
class StreamedDataset {
 public:
  StreamedDataset(H5::Group& g, const std::string& name, const H5::PredType& type, size_t elem,
                  size_t rows, size_t cols, const std::string& units, const std::string& columns,
                  const Compression& c)
      : type_(type), elem_(elem), rows_(rows), cols_(cols), c_(c) {
    hsize_t dims[2] = {rows, cols};
    H5::DataSpace space(cols == 1 ? 1 : 2, dims);
    H5::DSetCreatPropList plist = NoTimesDataset();
    chunked_ = rows * cols > 4096;
    if (chunked_) {
      chunk_rows_ = std::min(rows, kChunkRows);
      hsize_t chunk[2] = {chunk_rows_, cols};
      plist.setChunk(cols == 1 ? 1 : 2, chunk);
      if (c.level > 0) {
        if (c.shuffle) plist.setShuffle();
        plist.setDeflate(c.level);
      }
    }
    ds_ = g.createDataSet(name, type, space, plist);
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    ds_.createAttribute("units", st, H5::DataSpace(H5S_SCALAR)).write(st, units);
    if (!columns.empty())
      ds_.createAttribute("columns", st, H5::DataSpace(H5S_SCALAR)).write(st, columns);
  }

  // Rows [row0, row0 + n) from `data` (n x cols values of the dataset's type). row0 is a multiple
  // of the chunk rows; n is too, except for the last block.
  void Write(size_t row0, size_t n, const void* data, int threads) {
    if (n == 0) return;
    if (!chunked_) {
      ds_.write(data, type_);  // a single block covers it
      return;
    }
    const size_t chunk_bytes = chunk_rows_ * cols_ * elem_;
    const size_t nchunks = (n + chunk_rows_ - 1) / chunk_rows_;
    std::vector<std::vector<unsigned char>> out(nchunks);
    const auto* src = static_cast<const unsigned char*>(data);
    bool failed = false;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long long ci = 0; ci < static_cast<long long>(nchunks); ++ci) {
      const size_t r0 = static_cast<size_t>(ci) * chunk_rows_;
      const size_t rows = std::min(chunk_rows_, n - r0);
      std::vector<unsigned char> raw(chunk_bytes, 0);  // an edge chunk is padded with zeros
      std::memcpy(raw.data(), src + r0 * cols_ * elem_, rows * cols_ * elem_);
      if (c_.level == 0) {
        out[ci] = std::move(raw);
        continue;
      }
      std::vector<unsigned char> in(chunk_bytes);
      if (c_.shuffle) {  // H5Z shuffle: byte j of element i goes to j * count + i
        const size_t count = chunk_bytes / elem_;
        for (size_t i = 0; i < count; ++i)
          for (size_t j = 0; j < elem_; ++j) in[j * count + i] = raw[i * elem_ + j];
      } else {
        in.swap(raw);
      }
      out[ci].resize(libdeflate_zlib_compress_bound(nullptr, chunk_bytes));
      size_t size = 0;
      if (!Deflate(in.data(), chunk_bytes, out[ci].data(), out[ci].size(), c_.level, &size)) {
#pragma omp atomic write
        failed = true;
      }
      out[ci].resize(size);
    }
    if (failed) throw InputError("libdeflate: compression failed");
    for (size_t ci = 0; ci < nchunks; ++ci) {  // in chunk order: the file is thread-independent
      hsize_t offset[2] = {row0 + ci * chunk_rows_, 0};
      if (H5Dwrite_chunk(ds_.getId(), H5P_DEFAULT, 0, offset, out[ci].size(), out[ci].data()) < 0)
        throw H5::DataSetIException("H5Dwrite_chunk", "direct chunk write failed");
    }
  }

 private:
  H5::DataSet ds_;
  const H5::PredType& type_;
  size_t elem_, rows_, cols_, chunk_rows_ = 0;
  bool chunked_ = false;
  Compression c_;
};

// The blocks of the sweep: generated one at a time, or sliced from the whole set.
struct BlockSource {
  const AttitudeSpec* spec;
  AttitudeSet whole;  // kinds generated whole
  size_t n = 0;
  explicit BlockSource(const AttitudeSpec& s) : spec(&s) {
    if (BlockwiseAttitudes(s)) {
      n = static_cast<size_t>(AttitudeCount(s));
    } else {
      whole = GenerateAttitudes(s);
      n = whole.Size();
    }
  }
  AttitudeSet Block(size_t k0, size_t m) const {
    return BlockwiseAttitudes(*spec) ? GenerateAttitudeBlock(*spec, k0, m)
                                     : SliceAttitudes(whole, k0, m);
  }
};

}  // namespace

size_t StreamSimulate(const std::string& path, const Scenario& sc, const StreamOptions& opt,
                      size_t* fine, size_t* saturated) {
  const BlockSource src(sc.attitudes);
  const size_t n = src.n;
  if (n == 0) throw InputError(sc.source + ": the attitude set is empty");
  const size_t block =
      std::max<size_t>(1, (opt.block_points + kChunkRows - 1) / kChunkRows) * kChunkRows;
  const int nt = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  size_t n_fine = 0, n_sat = 0;
  auto count = [&](const SweepResults& r) {
    for (size_t k = 0; k < r.n; ++k) {
      n_fine += (r.status[k] & (kStatusCoarse | kStatusInvalidSun)) == 0;
      n_sat += (r.status[k] & kStatusSaturated) != 0;
    }
  };
  const AttitudeSet first = src.Block(0, std::min(block, n));  // axes, temperature, first block
  const bool temperature = first.HasTemperature();
  if (!IsHdf5Path(path)) {
    WriteAtomically(path, [&](const std::string& tmp) {
      std::ofstream out(tmp);
      if (!out) throw InputError(path + ": cannot write");
      WriteCsvHeader(out, sc, first, opt.store_areas);
      for (size_t k0 = 0; k0 < n; k0 += block) {
        const size_t m = std::min(block, n - k0);
        const AttitudeSet b = k0 == 0 ? first : src.Block(k0, m);
        const SweepResults r = RunSweep(sc.sensor, b, sc.seed, nt, opt.store_areas, k0);
        WriteCsvRows(out, b, r);
        count(r);
        if (!out) throw InputError(path + ": write failed");
        if (opt.progress) opt.progress(k0 + m, n);
      }
      out.close();
      if (!out) throw InputError(path + ": write failed");
    });
  } else {
    WriteHdf5File(path, [&](H5::H5File&, H5::Group& root) {
      WriteString(root, "config_toml", ScenarioToToml(sc));
      const Compression& c = opt.compression;
      using P = H5::PredType;
      auto make = [&](const char* name, const P& t, size_t elem, size_t cols, const char* units,
                      const char* columns = "") {
        return std::make_unique<StreamedDataset>(root, name, t, elem, n, cols, units, columns, c);
      };
      auto sun = make("sun", P::NATIVE_DOUBLE, 8, 3, "1", "sun_x,sun_y,sun_z");
      auto t = make("t", P::NATIVE_DOUBLE, 8, 1, "s");
      auto temp = temperature ? make("temp_C", P::NATIVE_DOUBLE, 8, 1, "degC") : nullptr;
      auto ax = make("alpha_x", P::NATIVE_DOUBLE, 8, 1, "deg");
      auto ay = make("alpha_y", P::NATIVE_DOUBLE, 8, 1, "deg");
      auto areas = opt.store_areas ? make("areas", P::NATIVE_DOUBLE, 8, kNumPieces, "mm^2",
                                          "A,B,C,D,gap_AB,gap_BC,gap_CD,gap_DA,gap_ABCD,outside")
                                   : nullptr;
      auto ideal = make("ideal", P::NATIVE_DOUBLE, 8, 4, "V", "A,B,C,D");
      auto signals = make("signals", P::NATIVE_DOUBLE, 8, 4, "V", "A,B,C,D");
      auto counts = sc.sensor.electronics.adc.enabled
                        ? make("counts", P::NATIVE_INT32, 4, 4, "count", "A,B,C,D")
                        : nullptr;
      auto spot = make("spot_centre", P::NATIVE_DOUBLE, 8, 2, "mm", "x_D,y_D");
      auto status = make("status", P::NATIVE_UINT32, 4, 1, "bits");
      auto lit = make("lit", P::NATIVE_INT32, 4, 1, "elements");
      std::vector<double> col;
      for (size_t k0 = 0; k0 < n; k0 += block) {
        const size_t m = std::min(block, n - k0);
        const AttitudeSet b = k0 == 0 ? first : src.Block(k0, m);
        const SweepResults r = RunSweep(sc.sensor, b, sc.seed, nt, opt.store_areas, k0);
        col.resize(m * 3);
        for (size_t k = 0; k < m; ++k)
          for (int i = 0; i < 3; ++i) col[k * 3 + i] = b.sun[k][i];
        sun->Write(k0, m, col.data(), nt);
        t->Write(k0, m, b.t_s.data(), nt);
        if (temp) {
          col.resize(m);
          for (size_t k = 0; k < m; ++k) col[k] = b.At(k).T_C;
          temp->Write(k0, m, col.data(), nt);
        }
        col.resize(m);
        for (size_t k = 0; k < m; ++k) col[k] = AlphaX_deg(b.sun[k]);
        ax->Write(k0, m, col.data(), nt);
        for (size_t k = 0; k < m; ++k) col[k] = AlphaY_deg(b.sun[k]);
        ay->Write(k0, m, col.data(), nt);
        if (areas) areas->Write(k0, m, r.areas_mm2.data(), nt);
        ideal->Write(k0, m, r.ideal_V.data(), nt);
        signals->Write(k0, m, r.signals_V.data(), nt);
        if (counts) counts->Write(k0, m, r.counts.data(), nt);
        spot->Write(k0, m, r.spot_mm.data(), nt);
        status->Write(k0, m, r.status.data(), nt);
        lit->Write(k0, m, r.lit.data(), nt);
        count(r);
        if (opt.progress) opt.progress(k0 + m, n);
      }
      WriteSweepAxes(root, first);
    });
  }
  if (fine) *fine = n_fine;
  if (saturated) *saturated = n_sat;
  return n;
}

}  // namespace quadsun
