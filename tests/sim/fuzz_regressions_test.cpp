// Replays every file in tests/fuzz/regressions/<target>/ (inputs the fuzzers once crashed on, and
// the seed corpus's malformed files) through the fuzz targets' checks: in the sanitized build a
// memory or UB error fails the test, everywhere a non-InputError exception or a broken round trip
// aborts it.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/fuzz/fuzz_targets.h"

namespace quadsun {
namespace {

namespace fs = std::filesystem;
const fs::path kRoot = fs::path(QUADSUN_SOURCE_DIR) / "tests";

std::vector<fs::path> Files(const fs::path& dir) {
  std::vector<fs::path> v;
  if (fs::exists(dir))
    for (const auto& f : fs::directory_iterator(dir))
      if (f.is_regular_file()) v.push_back(f.path());
  return v;
}

// One scratch file per test: ctest runs them as parallel processes.
std::string Scratch(const char* tag) {
  return (fs::temp_directory_path() / (std::string("quadsun_fuzz_replay_") + tag + ".toml"))
      .string();
}

TEST(FuzzRegressions, ScenarioReader) {
  for (const auto& f : Files(kRoot / "fuzz/regressions/scenario"))
    fuzz::Scenario(f, Scratch("scenario"));
  for (const auto& f : Files(kRoot / "bad_inputs"))
    if (f.extension() == ".toml") fuzz::Scenario(f, Scratch("scenario"));
}

TEST(FuzzRegressions, CsvRecordingReader) {
  for (const auto& f : Files(kRoot / "fuzz/regressions/recording_csv")) fuzz::RecordingCsv(f);
  for (const auto& f : Files(kRoot / "bad_inputs"))
    if (f.extension() == ".csv") fuzz::RecordingCsv(f);
}

TEST(FuzzRegressions, Hdf5RecordingReader) {
  for (const auto& f : Files(kRoot / "fuzz/regressions/recording_hdf5")) fuzz::RecordingHdf5(f);
  for (const auto& f : Files(kRoot / "bad_inputs"))
    if (f.extension() == ".h5") fuzz::RecordingHdf5(f);
}

TEST(FuzzRegressions, CalibrationReader) {
  for (const auto& f : Files(kRoot / "fuzz/regressions/calibration"))
    fuzz::CalibrationFile(f, Scratch("calibration"));
  for (const auto& f : Files(kRoot / "fuzz/seeds"))
    if (f.string().find(".cal.toml") != std::string::npos)
      fuzz::CalibrationFile(f, Scratch("calibration"));
}

}  // namespace
}  // namespace quadsun
