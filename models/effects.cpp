#include "models/effects.h"

namespace quadsun {
namespace {

constexpr int kMaxListIndex = 63;

// Splits "effects.gain_mismatch.gains[2]" into the key and the index (-1 without one).
std::string KeyAndIndex(const std::string& key, int* index) {
  *index = -1;
  const auto b = key.find('[');
  if (b == std::string::npos || key.back() != ']') return key;
  const std::string digits = key.substr(b + 1, key.size() - b - 2);
  if (digits.empty() || digits.size() > 2) return std::string();
  for (char d : digits)
    if (d < '0' || d > '9') return std::string();
  *index = std::stoi(digits);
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
    if constexpr (std::is_same_v<T, std::string>) {
      return;
    } else if constexpr (std::is_same_v<T, Channels>) {
      if (index < 0 || index > 3) return;
      found = true;
      f(m[index]);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      if (index < 0 || index > kMaxListIndex) return;
      found = true;
      double v = size_t(index) < m.size() ? m[index] : 0.0;
      if (f(v)) {
        if (size_t(index) >= m.size()) m.resize(index + 1, 0.0);
        m[index] = v;
      }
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

template <class Config, class F>
bool VisitText(Config& c, const std::string& key, F&& f) {
  bool found = false;
  ForEachSensorField(const_cast<SensorConfig&>(c), [&](const std::string& k, auto& m, const char*) {
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, std::string>) {
      if (found || k != key) return;
      found = true;
      f(m);
    }
  });
  return found;
}

}  // namespace

bool GetSensorText(const SensorConfig& c, const std::string& key, std::string* value) {
  if (key == "sensor.detector") {
    *value = DetectorFamilyName(c.detector.family);
    return true;
  }
  return VisitText(c, key, [&](std::string& m) { *value = m; });
}

bool SetSensorText(SensorConfig& c, const std::string& key, const std::string& value) {
  if (key == "sensor.detector") return ParseDetectorFamily(value, c.detector.family);
  return VisitText(c, key, [&](std::string& m) { m = value; });
}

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
