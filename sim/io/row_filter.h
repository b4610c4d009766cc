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
  bool Empty() const { return where.empty() && split.empty(); }
};

// Keeps the selected samples of `rec` (signals, sun, t, line, aux all filtered alike).
void SelectRows(Recording& rec, const RowSelection& sel, SplitRole role);

}  // namespace quadsun
