#include "sim/io/hdf5_stream.h"

#include <libdeflate.h>
#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>
#include <vector>

#include "sim/io/errors.h"
#include "sim/io/hdf5_util.h"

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

std::string Compression::Name() const {
  if (level == 0) return "none";
  return "gzip:" + std::to_string(level) + (shuffle ? ",shuffle" : "");
}

namespace {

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

}  // namespace

StreamedDataset::StreamedDataset(H5::Group& g, const std::string& name, const H5::DataType& type,
                                 size_t rows, size_t cols, const std::string& units,
                                 const std::string& columns, const Compression& c)
    : type_(type), elem_(type.getSize()), rows_(rows), cols_(cols), c_(c) {
  hsize_t dims[2] = {rows, cols};
  H5::DataSpace space(cols == 1 ? 1 : 2, dims);
  H5::DSetCreatPropList plist = NoTimesDataset();
  if (rows * cols > 4096) {
    hsize_t chunk[2] = {std::min(rows, kChunkRows), cols};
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
  Init();
}

StreamedDataset::StreamedDataset(const H5::Group& g, const std::string& name, const Compression& c)
    : c_(c) {
  ds_ = g.openDataSet(name);
  type_ = ds_.getDataType();
  elem_ = type_.getSize();
  hsize_t dims[2] = {0, 1};
  const int rank = ds_.getSpace().getSimpleExtentNdims();
  if (rank < 1 || rank > 2) throw InputError(name + ": not a table of rows");
  ds_.getSpace().getSimpleExtentDims(dims);
  rows_ = dims[0];
  cols_ = rank == 2 ? dims[1] : 1;
  Init();
}

void StreamedDataset::Init() {
  const H5::DSetCreatPropList p = ds_.getCreatePlist();
  chunked_ = p.getLayout() == H5D_CHUNKED;
  if (chunked_) {
    hsize_t chunk[2] = {0, 0};
    p.getChunk(2, chunk);
    chunk_rows_ = chunk[0];
  }
}

void StreamedDataset::Write(size_t row0, size_t n, const void* data, int threads) {
  if (n == 0) return;
  if (!chunked_) {
    ds_.write(data, type_);  // <= 4096 values: a single block covers it
    return;
  }
  const size_t chunk_bytes = chunk_rows_ * cols_ * elem_;
  const size_t nchunks = (n + chunk_rows_ - 1) / chunk_rows_;
  const auto* src = static_cast<const unsigned char*>(data);
  if (c_.level == 0) {  // uncompressed: whole chunks straight from the rows, the edge one padded
    std::vector<unsigned char> edge;
    for (size_t ci = 0; ci < nchunks; ++ci) {
      const size_t r0 = ci * chunk_rows_, rows = std::min(chunk_rows_, n - r0);
      const unsigned char* chunk = src + r0 * cols_ * elem_;
      if (rows < chunk_rows_) {
        edge.assign(chunk_bytes, 0);
        std::memcpy(edge.data(), chunk, rows * cols_ * elem_);
        chunk = edge.data();
      }
      hsize_t offset[2] = {row0 + r0, 0};
      if (H5Dwrite_chunk(ds_.getId(), H5P_DEFAULT, 0, offset, chunk_bytes, chunk) < 0)
        throw H5::DataSetIException("H5Dwrite_chunk", "direct chunk write failed");
    }
    return;
  }
  std::vector<std::vector<unsigned char>> out(nchunks);
  bool failed = false;
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
  for (long long ci = 0; ci < static_cast<long long>(nchunks); ++ci) {
    const size_t r0 = static_cast<size_t>(ci) * chunk_rows_;
    const size_t rows = std::min(chunk_rows_, n - r0);
    std::vector<unsigned char> raw(chunk_bytes, 0);  // an edge chunk is padded with zeros
    std::memcpy(raw.data(), src + r0 * cols_ * elem_, rows * cols_ * elem_);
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

Precision ParsePrecision(const std::string& text) {
  if (text == "float64") return Precision::kFloat64;
  if (text == "float32") return Precision::kFloat32;
  throw InputError("--precision '" + text + "' must be float64 or float32");
}

const char* PrecisionName(Precision p) { return p == Precision::kFloat32 ? "float32" : "float64"; }

const H5::PredType& MeasuredType(Precision p) {
  return p == Precision::kFloat32 ? H5::PredType::NATIVE_FLOAT : H5::PredType::NATIVE_DOUBLE;
}

void WritePrecision(H5::Group& root, Precision p) {
  if (p != Precision::kFloat32) return;
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  root.createAttribute("precision", st, H5::DataSpace(H5S_SCALAR))
      .write(st, std::string("float32"));
}

void StreamedDataset::WriteDoubles(size_t row0, size_t n, const double* data, int threads) {
  if (!(type_.getClass() == H5T_FLOAT && elem_ == sizeof(float))) {
    Write(row0, n, data, threads);
    return;
  }
  std::vector<float> f(n * cols_);
  for (size_t i = 0; i < f.size(); ++i) f[i] = static_cast<float>(data[i]);
  Write(row0, n, f.data(), threads);
}

void StreamedDataset::ReadDoubles(size_t row0, size_t n, double* out) const {
  ReadAs(row0, n, out, H5::PredType::NATIVE_DOUBLE);
}

void StreamedDataset::Read(size_t row0, size_t n, void* out) const { ReadAs(row0, n, out, type_); }

void StreamedDataset::ReadAs(size_t row0, size_t n, void* out, const H5::DataType& mem_type) const {
  if (n == 0) return;
  H5::DataSpace file = ds_.getSpace();
  hsize_t start[2] = {row0, 0}, count[2] = {n, cols_};
  const int rank = cols_ == 1 && file.getSimpleExtentNdims() == 1 ? 1 : 2;
  file.selectHyperslab(H5S_SELECT_SET, count, start);
  H5::DataSpace mem(rank, count);
  ds_.read(out, mem_type, mem, file);
}

void MarkRowsDone(H5::H5File& f, H5::Group& root, uint64_t rows) {
  f.flush(H5F_SCOPE_GLOBAL);  // the rows' data first, then the mark
  H5::Attribute a = root.attrExists("rows_done")
                        ? root.openAttribute("rows_done")
                        : root.createAttribute("rows_done", H5::PredType::NATIVE_UINT64,
                                               H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_UINT64, &rows);
  a.close();
  f.flush(H5F_SCOPE_GLOBAL);
}

uint64_t RowsDone(const H5::Group& root) {
  uint64_t rows = 0;
  if (root.attrExists("rows_done"))
    root.openAttribute("rows_done").read(H5::PredType::NATIVE_UINT64, &rows);
  return rows;
}

void ClearRowsDone(H5::Group& root) { root.removeAttr("rows_done"); }

void StopIfRequested(const std::atomic<bool>* stop, size_t done, size_t total,
                     const std::string& path, bool resumable) {
  if (!stop || !stop->load() || done >= total) return;
  const std::string head =
      "interrupted after " + std::to_string(done) + " of " + std::to_string(total) + " points; ";
  if (!resumable)
    throw Interrupted(head + "nothing written (a CSV output cannot be resumed)",
                      /*keep_output=*/false);
  throw Interrupted(head + path + ".tmp kept (continue with --resume)");
}

void ParseShard(const std::string& s, int& shard, int& shards) {
  const auto p = s.find('/');
  char* e1 = nullptr;
  char* e2 = nullptr;
  const std::string a = p == std::string::npos ? "" : s.substr(0, p),
                    b = p == std::string::npos ? "" : s.substr(p + 1);
  const long i = std::strtol(a.c_str(), &e1, 10), n = std::strtol(b.c_str(), &e2, 10);
  if (a.empty() || b.empty() || *e1 || *e2 || n < 1 || i < 0 || i >= n || n > 1000000)
    throw InputError("--shard '" + s + "': expected i/N with 0 <= i < N <= 1000000");
  shard = static_cast<int>(i);
  shards = static_cast<int>(n);
}

ShardInfo ShardRange(const std::string& text, uint64_t n) {
  ShardInfo s;
  s.total = n;
  s.count = n;
  if (text.empty()) return s;
  ParseShard(text, s.shard, s.shards);
  const uint64_t chunks = (n + kChunkRows - 1) / kChunkRows;
  auto edge = [&](uint64_t i) {
    return std::min<uint64_t>(n, (i * chunks / s.shards) * kChunkRows);
  };
  s.first = edge(s.shard);
  s.count = edge(s.shard + 1) - s.first;
  if (s.count == 0)
    throw InputError("--shard " + text + ": shard " + std::to_string(s.shard) + " is empty: the " +
                     std::to_string(n) + " points make " + std::to_string(chunks) + " chunks of " +
                     std::to_string(kChunkRows) + "; use at most " + std::to_string(chunks) +
                     " shards");
  return s;
}

void WriteShardInfo(H5::Group& root, const ShardInfo& s) {
  if (!s.Sharded()) return;
  const int32_t ij[2] = {s.shard, s.shards};
  const uint64_t fc[3] = {s.first, s.count, s.total};
  const char* names32[2] = {"shard", "shards"};
  const char* names64[3] = {"first_index", "points_in_shard", "points_total"};
  for (int i = 0; i < 2; ++i)
    root.createAttribute(names32[i], H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT32, &ij[i]);
  for (int i = 0; i < 3; ++i)
    root.createAttribute(names64[i], H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_UINT64, &fc[i]);
}

ShardInfo ReadShardInfo(const H5::Group& root, uint64_t rows) {
  ShardInfo s;
  s.count = s.total = rows;
  if (!root.attrExists("shards")) return s;
  root.openAttribute("shard").read(H5::PredType::NATIVE_INT32, &s.shard);
  root.openAttribute("shards").read(H5::PredType::NATIVE_INT32, &s.shards);
  root.openAttribute("first_index").read(H5::PredType::NATIVE_UINT64, &s.first);
  root.openAttribute("points_in_shard").read(H5::PredType::NATIVE_UINT64, &s.count);
  root.openAttribute("points_total").read(H5::PredType::NATIVE_UINT64, &s.total);
  return s;
}

std::vector<size_t> CheckShardSet(const std::vector<ShardMember>& files) {
  if (files.empty()) throw InputError("merge: no input files");
  const ShardMember& first = files.front();
  std::map<int, size_t> by_shard;
  for (size_t i = 0; i < files.size(); ++i) {
    const ShardMember& f = files[i];
    if (!f.complete) throw InputError(f.path + ": incomplete file (no 'complete' attribute)");
    if (f.shards < 1) throw InputError(f.path + ": not a shard (written without --shard i/N)");
    if (f.run != first.run || f.shards != first.shards)
      throw InputError(f.path + ": a shard of another run than " + first.path +
                       " (command, scenario, calibration, options or shard count differ)");
    const auto [at, fresh] = by_shard.emplace(f.shard, i);
    if (!fresh)
      throw InputError(f.path + ": shard " + std::to_string(f.shard) + " is also in " +
                       files[at->second].path);
  }
  std::vector<size_t> order;
  for (int i = 0; i < first.shards; ++i) {
    const auto at = by_shard.find(i);
    if (at == by_shard.end())
      throw InputError("merge: shard " + std::to_string(i) + "/" + std::to_string(first.shards) +
                       " is missing (" + std::to_string(files.size()) + " of " +
                       std::to_string(first.shards) + " given)");
    order.push_back(at->second);
  }
  return order;
}

void WriteRunAttribute(H5::Group& root, const std::string& run) {
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  root.createAttribute("run", st, H5::DataSpace(H5S_SCALAR)).write(st, run);
}

std::string ReadRunAttribute(const H5::Group& root) {
  std::string run;
  if (root.attrExists("run")) {
    H5::Attribute a = root.openAttribute("run");
    a.read(a.getDataType(), run);
  }
  return run;
}

void CheckSameRun(const H5::Group& root, const std::string& config_toml, const std::string& run,
                  const std::string& file) {
  const std::string stored = ReadRunAttribute(root);
  if (stored != run)
    throw InputError(file + ": cannot resume: it was started as '" + stored + "', this run is '" +
                     run + "' (remove it to start again)");
  if (ReadStringDataset(root, "config_toml") != config_toml)
    throw InputError(file +
                     ": cannot resume: it was started with another scenario (the stored "
                     "config_toml differs; remove it to start again)");
}

std::string ReadStringDataset(const H5::Group& g, const std::string& name) {
  if (!g.nameExists(name)) return "";
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  std::string s;
  g.openDataSet(name).read(s, st);
  return s;
}

}  // namespace quadsun
