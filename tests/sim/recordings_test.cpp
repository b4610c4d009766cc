// Recordings made outside quadsun (tests/data/recordings/README.md): simulating their true
// parameters over their sun vectors must reproduce their noise-free signals, and the readers must
// read them.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace quadsun {
namespace {

const std::string kData = QUADSUN_SOURCE_DIR "/tests/data/recordings/";
// noisefree.csv has 9 significant digits (<= 5e-9 V at 1-2 V) and comes from an 8192-gon clipping
// model; 2e-8 V bounds both.
constexpr double kNoiseFreeTol_V = 2e-8;

class RecordingCase : public ::testing::TestWithParam<std::string> {};

TEST_P(RecordingCase, ForwardModelReproducesNoiseFreeSignals) {
  const std::string dir = kData + GetParam() + "/";
  const Scenario sc = LoadScenario(dir + "truth.toml");
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const Recording clean = ReadRecordingCsv(dir + "noisefree.csv");
  ASSERT_EQ(set.Size(), clean.signals.size());
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 0, false);
  double worst = 0;
  for (size_t k = 0; k < r.n; ++k)
    for (int i = 0; i < 4; ++i)
      worst = std::max(worst, std::abs(r.signals_V[k * 4 + i] - clean.signals[k][i]));
  std::printf("%s: max |quadsun - noisefree| = %.3g V over %zu samples\n", GetParam().c_str(),
              worst, r.n);
  EXPECT_LT(worst, kNoiseFreeTol_V);
}

TEST_P(RecordingCase, RecordedNoiseIsTwoMillivoltWhite) {
  const std::string dir = kData + GetParam() + "/";
  const Recording rec = ReadRecordingCsv(dir + "recording.csv");
  const Recording clean = ReadRecordingCsv(dir + "noisefree.csv");
  ASSERT_EQ(rec.signals.size(), clean.signals.size());
  double s2 = 0;
  size_t n = 0;
  for (size_t k = 0; k < rec.signals.size(); ++k)
    for (int i = 0; i < 4; ++i) {
      // Only where the clean signal is well inside the ADC range (no clipping at 0).
      if (clean.signals[k][i] < 0.02) continue;
      const double e = rec.signals[k][i] - clean.signals[k][i];
      s2 += e * e;
      ++n;
    }
  const double sigma = std::sqrt(s2 / n);
  // 2 mV white noise, plus ADC quantisation lsb^2/12 where the ADC is on (lsb = 0.806 mV).
  EXPECT_NEAR(sigma, 0.002, 0.1 * 0.002) << n << " samples";
}

INSTANTIATE_TEST_SUITE_P(Recordings, RecordingCase,
                         ::testing::Values("dev_null", "dev_offset", "dev_saturation"));

}  // namespace
}  // namespace quadsun
