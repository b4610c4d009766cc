#pragma once
// Writers for sweep results. Both write to "<path>.tmp" and rename when complete, so an interrupted
// run never leaves a file at <path>; HDF5 files also carry the root attribute complete = 1, written
// last. HDF5 layout (all datasets carry a "units" attribute):
//   /config_toml            resolved scenario (string)
//   /sun                    n x 3   sun unit vector, sensor frame [1]
//   /t                      n       [s]
//   /alpha_x, /alpha_y      n       [deg] (of a grid, exactly its axis values: PointAngles)
//   /areas                  n x 10  A,B,C,D, gap_AB, gap_BC, gap_CD, gap_DA, gap_ABCD, outside [mm^2]
//   /ideal, /signals        n x 4   A,B,C,D [V]
//   /counts                 n x 4   ADC counts (only when the adc switch is on)
//   /spot_centre            n x 2   detector frame [mm]
//   /status, /lit           n       status bits (models/sensor_model.h), lit elements
//   /axes/<name>                    grid axes [deg]; root attribute grid_shape = [n_axis1, n_axis0]
#include <ostream>
#include <string>

#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace H5 {
class Group;
}

namespace quadsun {

void WriteHdf5(const std::string& path, const Scenario& sc, const AttitudeSet& set,
               const SweepResults& r);
void WriteCsv(const std::string& path, const Scenario& sc, const AttitudeSet& set,
              const SweepResults& r);
// The grid axes group, grid_shape and quadsun_version of a sweep file.
void WriteSweepAxes(H5::Group& root, const AttitudeSet& set);
// Root attribute grid_shape = [n_axis1, n_axis0] of a two-axis set (nothing otherwise).
void WriteGridShape(H5::Group& root, const AttitudeSet& set);
// The CSV in parts (the streamed sweep writes the header once, then the rows block by block).
void WriteCsvHeader(std::ostream& out, const Scenario& sc, const AttitudeSet& set, bool areas);
void WriteCsvRows(std::ostream& out, const AttitudeSet& set, const SweepResults& r);

}  // namespace quadsun
