#pragma once
// `quadsun simulate` in bounded memory: the attitude set is generated, simulated and written block
// by block (kBlockPoints at a time, the batch engine in parallel within a block), so the memory a
// sweep holds does not grow with its size — except for the kinds generated whole (spin, file:
// their sun vectors and times, 40 B per point, stay in memory).
//   HDF5: every dataset is created at its full size before the first block, chunked by 16 384 rows
//   (one chunk for smaller sets; contiguous below 4 096 values, as WriteHdf5); each block's chunks
//   are (shuffled and) deflated in the worker threads (libdeflate's zlib format: what HDF5's own
//   deflate filter reads)
//   and written in chunk order with H5Dwrite_chunk, so stock readers (h5py, h5dump) read them and
//   the file does not depend on the thread count. The datasets' values are WriteHdf5's, bit for
//   bit, for any block size and thread count (tests/sim/sweep_stream_test.cpp).
//   CSV: the header, then each block's rows appended — the same text as WriteCsv.
// Both go to "<path>.tmp", renamed when complete (HDF5: `complete` = 1 written last).
#include <cstddef>
#include <functional>
#include <string>

#include "sim/scenario.h"

namespace quadsun {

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
};

struct StreamOptions {
  int threads = 0;
  bool store_areas = true;
  Compression compression;
  size_t block_points = size_t{1} << 18;                    // rounded up to a multiple of 16 384
  std::function<void(size_t done, size_t total)> progress;  // after each block; may be empty
};

// Simulates sc's attitude set into `path` (.h5/.hdf5 or .csv). Returns the point count; `fine`
// and `saturated` (may be null) count the points without coarse/invalid status and with
// saturation.
size_t StreamSimulate(const std::string& path, const Scenario& sc, const StreamOptions& opt,
                      size_t* fine = nullptr, size_t* saturated = nullptr);

}  // namespace quadsun
