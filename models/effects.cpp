#include "models/effects.h"

namespace quadsun {
namespace {

// Splits "effects.gain_mismatch.gains[2]" into the key and the index (-1 without one).
std::string KeyAndIndex(const std::string& key, int* index) {
  *index = -1;
  const auto b = key.find('[');
  if (b == std::string::npos || key.back() != ']') return key;
  const std::string digits = key.substr(b + 1, key.size() - b - 2);
  if (digits.size() != 1 || digits[0] < '0' || digits[0] > '3') return std::string();
  *index = digits[0] - '0';
  return key.substr(0, b);
}

// Visits the member behind `key` with f(double& as_double) and writes it back (write = true).
template <class Config, class F>
bool VisitNumber(Config& c, const std::string& key, F&& f) {
  int index = -1;
  const std::string base = KeyAndIndex(key, &index);
  bool found = false;
  ForEachSensorField(const_cast<SensorConfig&>(c), [&](const std::string& k, auto& m, const char*) {
    if (found || k != base) return;
    using T = std::decay_t<decltype(m)>;
    if constexpr (std::is_same_v<T, Channels>) {
      if (index < 0) return;
      found = true;
      f(m[index]);
    } else {
      if (index >= 0) return;
      found = true;
      double v = static_cast<double>(m);
      if (f(v)) {
        if constexpr (std::is_same_v<T, bool>)
          m = v != 0;
        else if constexpr (std::is_same_v<T, int>)
          m = static_cast<int>(std::lround(v));
        else
          m = v;
      }
    }
  });
  return found;
}

}  // namespace

bool GetSensorNumber(const SensorConfig& c, const std::string& key, double* value) {
  return VisitNumber(c, key, [&](double& m) {
    *value = m;
    return false;
  });
}

bool SetSensorNumber(SensorConfig& c, const std::string& key, double value) {
  return VisitNumber(c, key, [&](double& m) {
    m = value;
    return true;
  });
}

}  // namespace quadsun
