#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/io/errors.h"
#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"
#include "sim/pipeline/sweep_output.h"

namespace quadsun {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("quadsun_rec_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadRecordingCsv(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RecordingReader, ReadsOptionalTAndIgnoresExtraColumns) {
  const std::string p =
      WriteTemp("ok.csv", "# comment\nsun_x,sun_y,sun_z,A,B,C,D,temperature_C\n0,0,1,1,2,3,4,20\n");
  const Recording r = ReadRecordingCsv(p);
  ASSERT_EQ(r.sun.size(), 1u);
  EXPECT_TRUE(r.t_s.empty());
  EXPECT_EQ(r.signals[0][3], 4.0);
  EXPECT_EQ(r.line[0], 3);
}

TEST(RecordingReader, BadInputNamesRowAndColumn) {
  const std::string h = "t,sun_x,sun_y,sun_z,A,B,C,D\n";
  std::string p = WriteTemp("missing.csv", "t,sun_x,sun_y,A,B,C,D\n0,0,0,1,1,1,1\n");
  EXPECT_EQ(ErrorOf(p), p + ":1: missing column 'sun_z'");
  p = WriteTemp("nan.csv", h + "0,0,0,1,1,1,1,1\n1,0,0,1,nan,1,1,1\n");
  EXPECT_EQ(ErrorOf(p), p + ":3: column 'A': not finite");
  p = WriteTemp("text.csv", h + "0,0,0,1,1,x1,1,1\n");
  EXPECT_EQ(ErrorOf(p), p + ":2: column 'B': not a number 'x1'");
  p = WriteTemp("behind.csv", h + "0,0,0,-1,1,1,1,1\n");
  EXPECT_EQ(ErrorOf(p), p + ":2: column 'sun_z': sun behind the sensor (sz <= 0)");
  p = WriteTemp("norm.csv", h + "0,0.5,0,1,1,1,1,1\n");
  EXPECT_NE(ErrorOf(p).find(":2: columns sun_x,sun_y,sun_z: not a unit vector"), std::string::npos);
  p = WriteTemp("dup.csv", "t,sun_x,sun_x,sun_z,A,B,C,D\n");
  EXPECT_EQ(ErrorOf(p), p + ":1: duplicated column 'sun_x'");
  p = WriteTemp("empty.csv", "");
  EXPECT_EQ(ErrorOf(p), p + ": empty file (no header)");
  p = WriteTemp("short.csv", h + "0,0,0,1,1,1,1\n");
  EXPECT_EQ(ErrorOf(p), p + ":2: 7 fields, header has 8");
  p = WriteTemp("binary.csv", std::string("t,sun\0x\n", 8));
  EXPECT_EQ(ErrorOf(p), p + ":1: not a text file (NUL byte)");
  p = WriteTemp("norows.csv", h);
  EXPECT_EQ(ErrorOf(p), p + ": no data rows");
}

TEST(RecordingReader, Hdf5ReadInAChildProcessEqualsTheSweepAndTheCsv) {
  // The HDF5 reader forks (libhdf5 can crash on corrupt files); what comes back must be exact.
  const Scenario sc = LoadScenario(QUADSUN_SOURCE_DIR "/scenarios/horyu4_spin.toml");
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 0, false);
  const std::string dir = std::filesystem::temp_directory_path().string();
  WriteHdf5(dir + "/quadsun_reader.h5", sc, set, r);
  const Recording h = ReadRecordingHdf5(dir + "/quadsun_reader.h5");
  ASSERT_EQ(h.sun.size(), r.n);
  ASSERT_EQ(h.t_s.size(), r.n);
  for (size_t k = 0; k < r.n; ++k) {
    EXPECT_EQ(h.sun[k], set.sun[k]);
    EXPECT_EQ(h.t_s[k], set.t_s[k]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(h.signals[k][i], r.signals_V[4 * k + i]);
    EXPECT_EQ(h.line[k], static_cast<int>(k));
  }
  EXPECT_TRUE(h.skipped.empty());
}

}  // namespace
}  // namespace quadsun
