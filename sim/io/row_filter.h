#pragma once
// Row selection of a recording (calibrate/process/diagnose --where, --split): train on some lines
// of a turntable recording and test on others without editing files.
//
//   --where EXPR   keep the samples where EXPR is non-zero. EXPR is a muparser expression
//                  (https://beltoforion.de/en/muparser: + - * / ^, abs, sqrt, sin ..., < <= > >= ==
//                  !=, && ||, ?:) over the columns of the sample:
//                    A B C D           signals after the channel map and --invert [V]
//                    t                 time [s] (when the recording has it)
//                    sun_x sun_y sun_z the truth (when the recording has it), and from it
//                    alpha_x_deg alpha_y_deg  atan(sx/sz), atan(sy/sz) [deg]
//                    theta_deg         off-axis angle acos(sz) [deg]
//                                      (the three angles rounded to SunAngleResolution_deg, so
//                                      abs(alpha_x_deg) <= 20 keeps a 9-digit file's 20.00000002)
//                    row               0-based index among the recording's samples
//                    line              source line (CSV) or row (HDF5)
//                    every other numeric column of the file by its name (e.g. temp_C, beta).
//   --split HALF:COLUMN   the lines of COLUMN: its distinct values (equal within 1e-6 of the
//                  largest magnitude, at least 1e-9) among the samples --where kept, sorted and
//                  ranked 0, 1, 2 ...; HALF = even
//                  keeps the samples on even ranks, odd the odd ranks, and even-odd means "even
//                  when calibrating, odd when testing" (calibrate keeps even, process keeps odd), so
//                  one flag on both commands holds the test lines out of the fit.
// Errors (InputError, one line): an expression muparser refuses (its message and position), a
// name that is not a column (with the columns there are), a split column that is absent or has a
// single line, and a selection that keeps no sample.
#include <string>

#include "sim/io/recording.h"

namespace quadsun {

enum class SplitRole { kTrain, kTest };  // what even-odd resolves to

struct RowSelection {
  std::string where;  // empty: every row
  std::string split;  // empty: no split
  // --average-repeats: after the selection, each run of consecutive samples on one direction (a
  // turntable dwelling; every sun component within 1e-9 of the run's first) becomes one sample,
  // its signals, t and other columns averaged, its line the run's first. Needs sun vectors.
  bool average_repeats = false;
  bool Empty() const { return where.empty() && split.empty() && !average_repeats; }
  // The selection as the command line writes it ("" when empty), for the files made from it.
  std::string Describe() const;
};

// The resolution of angles computed from these sun vectors: one unit of their last significant
// digit (p = the most digits any component needs to read back exactly, over at most 2000 evenly
// spread samples: 9 for a 9-digit file, 17 for computed doubles) as an angle, 10^-p rad in degrees,
// rounded up to a power of ten (9 digits: 1e-7 deg).
double SunAngleResolution_deg(const std::vector<Eigen::Vector3d>& sun);

// Keeps the selected samples of `rec` (signals, sun, t, line, aux all filtered alike), then
// averages the repeats when asked.
void SelectRows(Recording& rec, const RowSelection& sel, SplitRole role);

}  // namespace quadsun
