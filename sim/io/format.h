#pragma once
// Numbers in text, one set of formatters for every report and table.
#include <charconv>
#include <iomanip>
#include <sstream>
#include <string>

namespace quadsun {

// `digits` significant digits, the shortest form (ostream's default notation): 0.0123, 1.5e+03.
inline std::string FormatSignificant(double v, int digits = 3) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}
// The shortest text that reads back to exactly v (as Python's repr): -1, 0.1, 1e-05, 2.5e+20.
inline std::string FormatShortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
// `decimals` digits after the point: 0.105.
inline std::string FormatFixed(double v, int decimals = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}
// A fraction as a signed percentage with one decimal: "+1.4 %", "-0.3 %".
inline std::string FormatPercent(double fraction) {
  return (fraction >= 0 ? "+" : "") + FormatFixed(100 * fraction, 1) + " %";
}

}  // namespace quadsun
