// The streamed sweep (sim/sweep_stream.h) against the whole-sweep writers: every dataset's values
// bit for bit, whatever the block size, thread count and compression; the CSV text identical; the
// file itself independent of the thread count; kinds generated whole (spin) and blockwise alike.
#include "sim/sweep_stream.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/sweep.h"
#include "sim/sweep_output.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";
namespace fs = std::filesystem;

std::string Temp(const std::string& name) {
  return (fs::temp_directory_path() / ("quadsun_stream_" + std::to_string(getpid()) + "_" + name))
      .string();
}

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every dataset of the root (and axes/) as doubles, by name.
std::map<std::string, std::vector<double>> Datasets(const std::string& path) {
  std::map<std::string, std::vector<double>> out;
  H5::H5File f(path, H5F_ACC_RDONLY);
  for (const std::string& name :
       {"sun", "t", "temp_C", "alpha_x", "alpha_y", "areas", "ideal", "signals", "counts",
        "spot_centre", "status", "lit", "axes/alpha_x_deg", "axes/alpha_y_deg"}) {
    if (!H5Lexists(f.getId(), name.substr(0, name.find('/')).c_str(), H5P_DEFAULT)) continue;
    if (name.find('/') != std::string::npos && !f.nameExists(name)) continue;
    H5::DataSet ds = f.openDataSet(name);
    std::vector<double> v(ds.getSpace().getSimpleExtentNpoints());
    ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
    out[name] = std::move(v);
  }
  return out;
}

class Stream : public ::testing::Test {
 protected:
  void SetUp() override { setenv("SOURCE_DATE_EPOCH", "1700000000", 1); }
};

TEST_F(Stream, DatasetsEqualTheWholeSweepsForEveryBlockSizeThreadCountAndCompression) {
  // 150 x 140 = 21 000 points: two 16 384-row chunks, the second partial.
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"attitudes.alpha_x_deg.n=150", "attitudes.alpha_y_deg.n=140"},
        std::vector<std::string>{"attitudes.kind=spin", "attitudes.duration_s=6000",
                                 "attitudes.max_off_axis_deg=60"}}) {
    const Scenario sc = LoadScenario(kScenarios + "horyu4.toml", sets);
    const AttitudeSet set = GenerateAttitudes(sc.attitudes);
    ASSERT_GT(set.Size(), 16384u) << sets[0];
    const std::string whole = Temp("whole.h5");
    WriteHdf5(whole, sc, set, RunSweep(sc.sensor, set, sc.seed, 2));
    const auto expect = Datasets(whole);
    for (const char* comp : {"gzip", "none", "gzip:4,shuffle"})
      for (int threads : {1, 2}) {
        StreamOptions o;
        o.threads = threads;
        o.compression = Compression::Parse(comp);
        o.block_points = 16384;  // two blocks
        const std::string path = Temp("streamed.h5");
        size_t fine = 0;
        EXPECT_EQ(StreamSimulate(path, sc, o, &fine), set.Size());
        EXPECT_GT(fine, 0u);
        const auto got = Datasets(path);
        ASSERT_EQ(got.size(), expect.size()) << sets[0] << " " << comp;
        for (const auto& [name, v] : expect)
          EXPECT_TRUE(got.at(name) == v) << sets[0] << " " << comp << " " << name;
        EXPECT_FALSE(fs::exists(path + ".tmp"));
        fs::remove(path);
      }
    fs::remove(whole);
  }
}

TEST_F(Stream, TheFileDoesNotDependOnTheThreadCountAndTheCsvIsWriteCsvs) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=130", "attitudes.alpha_y_deg.n=130"});
  StreamOptions o;
  o.block_points = 16384;
  std::string first;
  for (int threads : {1, 2}) {
    o.threads = threads;
    const std::string path = Temp("threads.h5");
    StreamSimulate(path, sc, o);
    if (threads == 1)
      first = Slurp(path);
    else
      EXPECT_TRUE(Slurp(path) == first) << "the file differs between 1 and 2 threads";
    fs::remove(path);
  }
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const std::string whole = Temp("whole.csv"), streamed = Temp("streamed.csv");
  WriteCsv(whole, sc, set, RunSweep(sc.sensor, set, sc.seed, 2));
  StreamSimulate(streamed, sc, o);
  EXPECT_TRUE(Slurp(whole) == Slurp(streamed));
  fs::remove(whole);
  fs::remove(streamed);
}

TEST(Compression, ParsesTheDocumentedFormsAndNamesTheRest) {
  EXPECT_EQ(Compression::Parse("none").level, 0);
  EXPECT_EQ(Compression::Parse("gzip").level, 1);
  EXPECT_FALSE(Compression::Parse("gzip").shuffle);
  EXPECT_EQ(Compression::Parse("gzip:9").level, 9);
  EXPECT_TRUE(Compression::Parse("gzip:4,shuffle").shuffle);
  for (const char* bad : {"gzip:0", "gzip:10", "lzf", "none,shuffle", "gzip,fast"})
    EXPECT_THROW(Compression::Parse(bad), InputError) << bad;
}

}  // namespace
}  // namespace quadsun
