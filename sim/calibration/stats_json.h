#pragma once
// Error statistics as JSON (errormap, process, the Python module): NaN statistics are null.
#include <cmath>
#include <nlohmann/json.hpp>

#include "sim/calibration/errormap.h"

namespace quadsun {

inline nlohmann::ordered_json StatsJson(const ErrorStats& s) {
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
  };
  return {{"n", s.n},
          {"failed", s.failed},
          {"mean_deg", num(s.mean)},
          {"rms_deg", num(s.rms)},
          {"max_deg", num(s.max)},
          {"p95_deg", num(s.p95)},
          {"p99_7_deg", num(s.p997)}};
}

}  // namespace quadsun
