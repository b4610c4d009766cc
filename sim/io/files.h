#pragma once
// File primitives shared by every writer: atomic writes (temporary name, then rename), HDF5 files
// with a completeness mark, string datasets, gnuplot figures.
#include <functional>
#include <string>
#include <vector>

namespace H5 {
class H5File;
class Group;
}  // namespace H5

namespace quadsun {
// Writes an HDF5 file atomically (temporary name, then rename): `fill` writes the content into the
// root group; the file gets the V18 low format bound (attributes over 64 KiB), HDF5 errors become
// InputError naming `path`, and the root attribute complete = 1 is written last.
void WriteHdf5File(const std::string& path,
                   const std::function<void(H5::H5File&, H5::Group&)>& fill);

// The same for a run that can be continued: with `resume` and "<path>.tmp" present, that
// temporary file is first opened read-only for check(root) — which throws InputError when the
// file belongs to another run; the file is then left in place — then opened for writing and
// fill(f, root, true) continues it. A temporary file that cannot be read or holds no finished
// block (root attribute rows_done; a run killed before its first flush) is started afresh, and
// `restarted` (may be null) says why. Otherwise a new file is created and fill(f, root, false).
// An Interrupted exception that keeps its output keeps the temporary file; other failures remove
// it.
void WriteResumableHdf5File(const std::string& path, bool resume,
                            const std::function<void(const H5::Group&)>& check,
                            const std::function<void(H5::H5File&, H5::Group&, bool)>& fill,
                            std::string* restarted = nullptr);

// A scalar variable-length string dataset (the stored scenario, calibration, statistics ...).
void WriteString(H5::Group& g, const std::string& name, const std::string& text);

// Runs a gnuplot script whose terminal writes "<png>.tmp" and renames it to `png`; InputError
// naming `png` (with gnuplot's first error line) when gnuplot fails or is missing. The
// `temporaries` (the script's data files) are removed afterwards, whether it failed or not.
void RunGnuplot(const std::string& script, const std::string& png,
                const std::vector<std::string>& temporaries = {});

// True for .h5 / .hdf5 paths (readers and writers choose HDF5 by extension).
bool IsHdf5Path(const std::string& path);

// Writes via a temporary file and renames; `write` receives the temporary path.
template <class F>
void WriteAtomically(const std::string& path, F&& write);

}  // namespace quadsun

#include <cstdio>
#include <filesystem>

#include "sim/io/errors.h"

namespace quadsun {
template <class F>
void WriteAtomically(const std::string& path, F&& write) {
  const std::string tmp = path + ".tmp";
  try {
    write(tmp);
  } catch (const Interrupted& e) {
    if (!e.keep_output()) std::remove(tmp.c_str());  // else kept for --resume
    throw;
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::filesystem::rename(tmp, path);
}
}  // namespace quadsun
