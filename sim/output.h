#pragma once
// Writers for sweep results. Both write to "<path>.tmp" and rename when complete, so an interrupted
// run never leaves a file at <path>; HDF5 files also carry the root attribute complete = 1, written
// last. HDF5 layout (all datasets carry a "units" attribute):
//   /config_toml            resolved scenario (string)
//   /sun                    n x 3   sun unit vector, sensor frame [1]
//   /t                      n       [s]
//   /alpha_x, /alpha_y      n       [deg]
//   /areas                  n x 10  A,B,C,D, gap_AB, gap_BC, gap_CD, gap_DA, gap_ABCD, outside
//   [mm^2] /ideal, /signals        n x 4   A,B,C,D [V] /counts                 n x 4   ADC counts
//   (only when the adc switch is on) /spot_centre            n x 2   detector frame [mm] /status,
//   /lit           n       status bits (models/sensor_model.h), lit elements /axes/<name> grid axes
//   [deg]; root attribute grid_shape = [n_axis1, n_axis0]
#include <functional>
#include <string>

#include "sim/scenario.h"
#include "sim/sweep.h"

namespace H5 {
class H5File;
class Group;
}  // namespace H5

namespace quadsun {

void WriteHdf5(const std::string& path, const Scenario& sc, const AttitudeSet& set,
               const SweepResults& r);
void WriteCsv(const std::string& path, const Scenario& sc, const AttitudeSet& set,
              const SweepResults& r);

// Writes an HDF5 file atomically (temporary name, then rename): `fill` writes the content into the
// root group; the file gets the V18 low format bound (attributes over 64 KiB), HDF5 errors become
// InputError naming `path`, and the root attribute complete = 1 is written last.
void WriteHdf5File(const std::string& path,
                   const std::function<void(H5::H5File&, H5::Group&)>& fill);

// A scalar variable-length string dataset (the stored scenario, calibration, statistics ...).
void WriteString(H5::Group& g, const std::string& name, const std::string& text);

// Runs a gnuplot script whose terminal writes "<png>.tmp" and renames it to `png`; InputError
// naming `png` (with gnuplot's first error line) when gnuplot fails or is missing.
void RunGnuplot(const std::string& script, const std::string& png);

// True for .h5 / .hdf5 paths (readers and writers choose HDF5 by extension).
bool IsHdf5Path(const std::string& path);

// Writes via a temporary file and renames; `write` receives the temporary path.
template <class F>
void WriteAtomically(const std::string& path, F&& write);

}  // namespace quadsun

#include <cstdio>
#include <filesystem>
namespace quadsun {
template <class F>
void WriteAtomically(const std::string& path, F&& write) {
  const std::string tmp = path + ".tmp";
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::filesystem::rename(tmp, path);
}
}  // namespace quadsun
