#pragma once
// What each libFuzzer target does with one input file; shared with the regression test
// (tests/sim/fuzz_regressions_test.cpp), which replays tests/fuzz/regressions/<target>/* through
// the same functions. InputError is the expected outcome for bad input; any other exception is a
// bug (the CLI would exit 1, "internal error", instead of 2 with a message) and aborts, as does a
// broken round trip.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"

namespace quadsun::fuzz {

template <class F>
void Guard(F&& f) {
  try {
    f();
  } catch (const InputError&) {
    // bad input, reported with a message: fine
  } catch (const std::exception& e) {
    std::fprintf(stderr, "non-InputError exception: %s\n", e.what());
    std::abort();
  }
}

// Writes text to `scratch` and returns the path (for round trips).
inline std::string Rewrite(const std::string& scratch, const std::string& text) {
  FILE* f = std::fopen(scratch.c_str(), "wb");
  if (!f) std::abort();
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
  return scratch;
}

// A scenario that loads writes out and loads back to the same text.
inline void Scenario(const std::string& path, const std::string& scratch) {
  Guard([&] {
    const quadsun::Scenario s = LoadScenario(path);
    if (s.attitudes.As<FileAttitudes>()) return;  // its path is relative to the input's folder
    const std::string text = ScenarioToToml(s);
    try {
      if (ScenarioToToml(LoadScenario(Rewrite(scratch, text))) != text) std::abort();
    } catch (const InputError& e) {
      std::fprintf(stderr, "a loaded scenario does not load back: %s\n", e.what());
      std::abort();
    }
  });
}

// Strict, and with NaN rows skipped as diagnose reads.
inline void RecordingCsv(const std::string& path) {
  Guard([&] { ReadRecordingCsv(path); });
  Guard([&] {
    const Recording r = ReadRecordingCsv(path, {.skip_nan_rows = true});
    if (r.signals.size() != r.sun.size()) std::abort();
  });
}

inline void RecordingHdf5(const std::string& path) {
  Guard([&] {
    const Recording r = ReadRecordingHdf5(path, {.skip_nan_rows = true});
    if (r.signals.size() != r.sun.size()) std::abort();
  });
}

// A calibration that loads writes out and loads back to the same text; the design check names the
// differing key.
inline void CalibrationFile(const std::string& path, const std::string& scratch) {
  Guard([&] {
    const Calibration c = ReadCalibration(path);
    const std::string text = CalibrationToToml(c);
    try {
      if (CalibrationToToml(ReadCalibration(Rewrite(scratch, text))) != text) std::abort();
    } catch (const InputError& e) {
      std::fprintf(stderr, "a loaded calibration does not load back: %s\n", e.what());
      std::abort();
    }
    CheckDesign(c, Design{}, path);
  });
}

}  // namespace quadsun::fuzz
