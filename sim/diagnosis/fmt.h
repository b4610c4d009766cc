#pragma once
// The diagnosis' one number formatter for its words.
#include <string>

#include "sim/io/format.h"

namespace quadsun::diagnosis {

// `v` to `digits` significant digits (FormatSignificant).
inline std::string Fmt(double v, int digits = 3) { return FormatSignificant(v, digits); }

}  // namespace quadsun::diagnosis
