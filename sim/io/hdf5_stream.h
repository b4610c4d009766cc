#pragma once
// HDF5 datasets written block by block (the streamed sweeps, error maps, shards and their merge):
//   - created at their full size before the first block (pre-sized: no extension, no reallocation);
//   - chunked by kChunkRows rows (contiguous when the whole dataset is <= 4096 values, one write);
//   - each block's chunks (shuffled and) deflated in the worker threads by libdeflate (zlib format:
//     what HDF5's own deflate filter reads, so stock h5py and h5dump open the files) and written in
//     chunk order with H5Dwrite_chunk: the file does not depend on the thread count;
//   - read back by rows through the ordinary filter pipeline (second passes, merge).
// A run that can be continued (--resume) marks the rows it has finished in the root attribute
// `rows_done`, written after the data of those rows has been flushed to disk.
#include <H5Cpp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <future>
#include <string>
#include <vector>

namespace quadsun {

// Rows per chunk: 16 384 (128 KiB of doubles per column). Block and shard boundaries are
// multiples of it, so every chunk is written once, whole.
inline constexpr size_t kChunkRows = 16384;
// Rows read at a time by the passes over a written file (statistics, preview, merge).
inline constexpr size_t kReadRows = 16 * kChunkRows;
// A requested block size rounded up to a whole number of chunks (at least one).
inline size_t BlockRows(size_t requested) {
  return (requested == 0 ? 1 : (requested + kChunkRows - 1) / kChunkRows) * kChunkRows;
}

// The default, gzip level 1 without shuffle, was the fastest of the standard filters on a
// 2000 x 2000 sweep for its size (docs/output.md): level 1 313 MB in 3.2 s, level 4 293 MB in
// 4.3 s; the shuffle filter made the file larger (369 MB) and slower here (the values are doubles
// of smooth functions, not integers of few significant bytes).
struct Compression {
  int level = 1;         // zlib level 1-9; 0: none
  bool shuffle = false;  // HDF5 shuffle filter before deflate (with level > 0)
  // "none", "gzip" (level 1), "gzip:N" (N in 1-9), each gzip optionally ",shuffle". InputError
  // otherwise.
  static Compression Parse(const std::string& text);
  std::string Name() const;  // the text Parse reads back
};

// The storage type of a file's measured floating-point columns (--precision): float64 (the
// default: the computed doubles, bit for bit) or float32 (each value rounded to the nearest float:
// half the bytes; ~7 significant digits, e.g. 4e-7 V on 3.3 V, 0.2 % of a 12-bit ADC's step).
// Which columns may be float32 each writer says; point identity (sun, t, angles) stays float64.
// The root attribute `precision` names it when float32 (absent: float64, as files before it).
enum class Precision { kFloat64, kFloat32 };
// "float64" or "float32"; InputError otherwise.
Precision ParsePrecision(const std::string& text);
const char* PrecisionName(Precision p);
// The HDF5 type a measured column is stored as.
const H5::PredType& MeasuredType(Precision p);
// Root attribute precision = "float32" (float32 only: a float64 file is as before).
void WritePrecision(H5::Group& root, Precision p);

class StreamedDataset {
 public:
  // Creates `name` in g: rows x cols values of `type` (cols == 1: a 1-D dataset), with the
  // `units` attribute and, when not empty, `columns`.
  StreamedDataset(H5::Group& g, const std::string& name, const H5::DataType& type, size_t rows,
                  size_t cols, const std::string& units, const std::string& columns,
                  const Compression& c);
  // Opens an existing dataset (resume, merge): writes continue with its own layout and `c`.
  StreamedDataset(const H5::Group& g, const std::string& name, const Compression& c);

  // Rows [row0, row0 + n) from `data` (n x cols values of the dataset's type). row0 is a multiple
  // of kChunkRows; n is too, except for the dataset's last rows.
  void Write(size_t row0, size_t n, const void* data, int threads);
  // The same from doubles, whatever the dataset's floating-point type (float32: each rounded to
  // the nearest float).
  void WriteDoubles(size_t row0, size_t n, const double* data, int threads);
  // Rows [row0, row0 + n) into `out` (values of the dataset's type) ...
  void Read(size_t row0, size_t n, void* out) const;
  // ... or converted to doubles (a float32 column read exactly as its floats).
  void ReadDoubles(size_t row0, size_t n, double* out) const;

  size_t rows() const { return rows_; }
  size_t cols() const { return cols_; }
  size_t elem() const { return elem_; }
  const H5::DataSet& dataset() const { return ds_; }

 private:
  void Init();
  void ReadAs(size_t row0, size_t n, void* out, const H5::DataType& mem_type) const;
  H5::DataSet ds_;
  H5::DataType type_;
  size_t elem_ = 0, rows_ = 0, cols_ = 1, chunk_rows_ = 0;
  bool chunked_ = false;
  Compression c_;
};

// The resumable-run mark: flushes the file, then sets root attribute rows_done = rows (created
// when absent) and flushes again; RowsDone reads it (0 when absent).
void MarkRowsDone(H5::H5File& f, H5::Group& root, uint64_t rows);
uint64_t RowsDone(const H5::Group& root);
void ClearRowsDone(H5::Group& root);  // once the run is complete

// After a block: when `stop` is set and rows remain, throws Interrupted naming `done` of `total`
// and what is kept — "<path>.tmp" for --resume when `resumable`, nothing otherwise (a CSV).
void StopIfRequested(const std::atomic<bool>* stop, size_t done, size_t total,
                     const std::string& path, bool resumable);

// The streamed writers' block loop: blocks [from, n) of `block` rows. compute(slot, r0, m) runs on
// the calling thread; write(slot, r0, m) then runs on a second thread while the next block is
// computed into the other slot; after(slot, r0, m) runs on the calling thread once that write has
// finished (counts, preview, progress, the stop check). One write in flight, writes in block
// order: the file is touched by one thread at a time and its bytes do not depend on the overlap.
// HDF5's automatic error printing is switched off in the writer thread too (a thread-safe HDF5
// keeps it per thread): its errors are exceptions, rethrown here.
template <class Slot, class Compute, class Write, class After>
void OverlapBlocks(size_t from, size_t n, size_t block, const Compute& compute, const Write& write,
                   const After& after) {
  Slot slots[2];  // reused: no fresh pages per block
  Slot* pending = nullptr;
  size_t pending_r0 = 0, pending_m = 0;
  std::future<void> writing;
  auto finish = [&] {
    writing.get();
    after(*pending, pending_r0, pending_m);
  };
  for (size_t r0 = from; r0 < n; r0 += block) {
    const size_t m = std::min(block, n - r0);
    Slot& d = slots[(r0 / block) % 2];
    compute(d, r0, m);
    if (pending) finish();
    pending = &d, pending_r0 = r0, pending_m = m;
    writing = std::async(std::launch::async, [&write, &d, r0, m] {
      H5::Exception::dontPrint();
      write(d, r0, m);
    });
  }
  if (pending) finish();
}

// What --resume found: the rows done in the temporary file, or why it was started afresh.
struct ResumeInfo {
  size_t resumed_from = 0;
  std::string restarted;
};

// Root attributes of a shard file (quadsun simulate/errormap --shard i/N): shard, shards,
// first_index (the first point's index in the whole set) and points_total.
struct ShardInfo {
  int shard = 0, shards = 1;
  uint64_t first = 0, count = 0, total = 0;  // points [first, first + count) of total
  bool Sharded() const { return shards > 1; }
};
// "i/N" with 0 <= i < N <= 1e6 (trade, simulate, errormap); InputError otherwise.
void ParseShard(const std::string& text, int& shard, int& shards);
// Points of shard i of N over n points: chunk-aligned ranges [C_i, C_(i+1)) * kChunkRows, C_i =
// floor(i * chunks / N), clamped to n. InputError when i/N is malformed or the shard is empty.
ShardInfo ShardRange(const std::string& text, uint64_t n);
void WriteShardInfo(H5::Group& root, const ShardInfo& s);
ShardInfo ReadShardInfo(const H5::Group& root, uint64_t rows);  // rows: unsharded files

// One file of a set of shards as a merge reads it: whether it is complete, its shard i of N
// (shards 0: the file is not a shard), and what must agree across the set (the kind of file, the
// stored scenario, the command's options, the points in all).
struct ShardMember {
  std::string path;
  bool complete = false;
  int shard = 0, shards = 0;
  std::string run;
};
// The one shard check of every merge (simulate, errormap, trade): refuses with an InputError
// naming the file an incomplete file, a file that is not a shard, a shard of another run than the
// first, a shard given twice, a shard missing. Returns the files' indices in shard order.
std::vector<size_t> CheckShardSet(const std::vector<ShardMember>& files);

// The run a resumable file belongs to: the stored scenario (dataset config_toml) and the root
// string attribute `run` (the command and the options that shape the file). CheckSameRun throws
// InputError naming `file` and what differs.
void WriteRunAttribute(H5::Group& root, const std::string& run);
std::string ReadRunAttribute(const H5::Group& root);  // empty when absent
void CheckSameRun(const H5::Group& root, const std::string& config_toml, const std::string& run,
                  const std::string& file);

// Reads a scalar string dataset (config_toml ...); empty when absent.
std::string ReadStringDataset(const H5::Group& g, const std::string& name);

}  // namespace quadsun
