// The streamed sweep (sim/pipeline/sweep_stream.h) against the whole-sweep writers: every dataset's values
// bit for bit, whatever the block size, thread count and compression; the CSV text identical; the
// file itself independent of the thread count; kinds generated whole (spin) and blockwise alike.
#include "sim/pipeline/sweep_stream.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/recording.h"
#include "sim/pipeline/sweep.h"
#include "sim/pipeline/sweep_output.h"
#include "sim/run/merge.h"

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
  for (const std::string name :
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

// The same names from the whole set's results, computed here (not through a writer).
std::map<std::string, std::vector<double>> Expected(const Scenario& sc, const AttitudeSet& set,
                                                    const SweepResults& r) {
  std::map<std::string, std::vector<double>> e;
  for (size_t k = 0; k < set.Size(); ++k) {
    for (int i = 0; i < 3; ++i) e["sun"].push_back(set.sun[k][i]);
    e["t"].push_back(set.t_s[k]);
    if (set.HasTemperature()) e["temp_C"].push_back(set.At(k).T_C);
    // A grid's angles are its axis values (point k = j n0 + i), within 1e-12 deg of the sun
    // vector's; any other set's are the sun vector's.
    const size_t n0 = set.axis0.size();
    const bool grid = set.axis0_name == "alpha_x_deg" && n0 > 0;
    e["alpha_x"].push_back(grid ? set.axis0[k % n0] : AlphaX_deg(set.sun[k]));
    e["alpha_y"].push_back(grid ? set.axis1[k / n0] : AlphaY_deg(set.sun[k]));
    EXPECT_NEAR(e["alpha_x"].back(), AlphaX_deg(set.sun[k]), 1e-12);
    EXPECT_NEAR(e["alpha_y"].back(), AlphaY_deg(set.sun[k]), 1e-12);
    e["status"].push_back(r.status[k]);
    e["lit"].push_back(r.lit[k]);
  }
  auto copy = [](const auto& v) { return std::vector<double>(v.begin(), v.end()); };
  if (!r.areas_mm2.empty()) e["areas"] = copy(r.areas_mm2);
  e["ideal"] = copy(r.ideal_V);
  e["signals"] = copy(r.signals_V);
  if (sc.sensor.electronics.adc.enabled) e["counts"] = copy(r.counts);
  e["spot_centre"] = copy(r.spot_mm);
  if (!set.axis0.empty()) e["axes/" + set.axis0_name] = set.axis0;
  if (!set.axis1.empty()) e["axes/" + set.axis1_name] = set.axis1;
  return e;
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
    const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 2);
    WriteHdf5(whole, sc, set, r);
    const auto expect = Expected(sc, set, r);
    EXPECT_TRUE(Datasets(whole) == expect) << "WriteHdf5 " << sets[0];
    for (const char* comp : {"gzip", "none", "gzip:4,shuffle"})
      for (int threads : {1, 2}) {
        StreamOptions o;
        o.threads = threads;
        o.compression = Compression::Parse(comp);
        o.block_points = 16384;  // two blocks
        const std::string path = Temp("streamed.h5");
        const StreamSummary sum = StreamSimulate(path, sc, o);
        EXPECT_EQ(sum.points, set.Size());
        EXPECT_GT(sum.fine, 0u);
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

TEST_F(Stream, ShardsMergeIntoTheUnshardedDatasets) {
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"attitudes.alpha_x_deg.n=200", "attitudes.alpha_y_deg.n=170"},
        std::vector<std::string>{"attitudes.kind=spin", "attitudes.duration_s=12000",
                                 "attitudes.max_off_axis_deg=60"}}) {
    const Scenario sc = LoadScenario(kScenarios + "horyu4.toml", sets);
    const AttitudeSet set = GenerateAttitudes(sc.attitudes);
    ASSERT_GT(set.Size(), 2 * 16384u) << sets[0];  // three chunks
    const auto expect = Expected(sc, set, RunSweep(sc.sensor, set, sc.seed, 2));
    std::vector<std::string> parts;
    size_t covered = 0;
    for (int i : {2, 0, 1}) {  // any order
      StreamOptions o;
      o.shard = std::to_string(i) + "/3";
      parts.push_back(Temp("shard" + std::to_string(i) + ".h5"));
      const StreamSummary sum = StreamSimulate(parts.back(), sc, o);
      EXPECT_EQ(sum.shard.first, i * 16384u);
      covered += sum.points;
    }
    EXPECT_EQ(covered, set.Size());
    const std::string merged = Temp("merged.h5");
    EXPECT_EQ(MergeSweepShards(parts, merged, 2, Compression{}), set.Size());
    EXPECT_TRUE(Datasets(merged) == expect) << sets[0];
    EXPECT_EQ(QuadsunFileKind(merged), "simulate");
    {
      H5::H5File f(merged, H5F_ACC_RDONLY);
      EXPECT_FALSE(f.openGroup("/").attrExists("shards"));  // a whole file again
    }
    auto err = [](auto f) {
      try {
        f();
      } catch (const InputError& e) {
        return std::string(e.what());
      }
      return std::string();
    };
    EXPECT_NE(err([&] {
                MergeSweepShards({parts[0], parts[1]}, merged, 2, Compression{});
              }).find("shard 1/3 is missing"),
              std::string::npos);
    EXPECT_NE(err([&] {
                MergeSweepShards({parts[0], parts[0]}, merged, 2, Compression{});
              }).find("is also in"),
              std::string::npos);
    EXPECT_NE(err([&] {
                MergeSweepShards({parts[0], merged}, merged, 2, Compression{});
              }).find("not a shard"),
              std::string::npos);
    for (const auto& p : parts) fs::remove(p);
    fs::remove(merged);
  }
  const Scenario small =
      LoadScenario(kScenarios + "horyu4.toml",
                   {"attitudes.alpha_x_deg.n=41", "attitudes.alpha_y_deg.n=41"});  // one chunk
  StreamOptions o;
  o.shard = "0/2";
  try {
    StreamSimulate(Temp("empty_shard.h5"), small, o);
    ADD_FAILURE() << "an empty shard was written";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shard 0 is empty"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(Temp("empty_shard.h5")));
}

// --precision float32: the measured columns (areas, ideal, signals, spot_centre) are floats, each
// the nearest float to the float64 file's value; the point's identity (sun, t, angles) and the
// integers are the float64 file's exactly; the recording reader reads it, shards merge into the
// unsharded float32 file, and a float64 shard is not merged among float32 ones.
TEST_F(Stream, Float32StoresTheMeasuredColumnsRoundedAndReadsBack) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=190", "attitudes.alpha_y_deg.n=180"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  const auto expect = Expected(sc, set, RunSweep(sc.sensor, set, sc.seed, 2));
  const std::set<std::string> measured = {"areas", "ideal", "signals", "spot_centre"};
  StreamOptions o;
  o.precision = Precision::kFloat32;
  o.block_points = 16384;
  const std::string path = Temp("f32.h5"), f64 = Temp("f64.h5");
  StreamSimulate(path, sc, o);
  StreamSimulate(f64, sc, StreamOptions{});
  const auto got = Datasets(path);
  ASSERT_EQ(got.size(), expect.size());
  size_t rounded = 0;
  for (const auto& [name, v] : expect) {
    std::vector<double> want = v;
    if (measured.count(name))
      for (double& x : want) {
        const double f = static_cast<float>(x);
        rounded += f != x;
        x = f;
      }
    EXPECT_TRUE(got.at(name) == want) << name;
  }
  EXPECT_GT(rounded, expect.at("signals").size() / 2);  // float64 values, not floats already
  {
    H5::H5File f(path, H5F_ACC_RDONLY);
    for (const char* name : {"areas", "ideal", "signals", "spot_centre", "sun", "t"})
      EXPECT_EQ(f.openDataSet(name).getDataType().getSize(), measured.count(name) ? 4u : 8u)
          << name;
    std::string p;
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    f.openGroup("/").openAttribute("precision").read(st, p);
    EXPECT_EQ(p, "float32");
    EXPECT_FALSE(H5::H5File(f64, H5F_ACC_RDONLY).openGroup("/").attrExists("precision"));
  }
  EXPECT_LT(fs::file_size(path), 0.75 * fs::file_size(f64));
  // The recording reader (calibrate, process, diagnose) reads the floats as doubles.
  const Recording rec = ReadRecording(path);
  ASSERT_EQ(rec.signals.size(), set.Size());
  for (size_t k = 0; k < set.Size(); k += 97)
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(rec.signals[k][i],
                static_cast<double>(static_cast<float>(expect.at("signals")[4 * k + i])));
  // Shards of the float32 run merge into the float32 file's values.
  std::vector<std::string> parts;
  for (int i = 0; i < 3; ++i) {
    StreamOptions so = o;
    so.shard = std::to_string(i) + "/3";
    parts.push_back(Temp("f32_shard" + std::to_string(i) + ".h5"));
    StreamSimulate(parts.back(), sc, so);
  }
  const std::string merged = Temp("f32_merged.h5");
  MergeSweepShards(parts, merged, 2, Compression{});
  EXPECT_TRUE(Datasets(merged) == got);
  StreamOptions mixed;
  mixed.shard = "1/3";
  StreamSimulate(parts[1], sc, mixed);  // a float64 shard in place of the float32 one
  EXPECT_THROW(MergeSweepShards(parts, merged, 2, Compression{}), InputError);
  EXPECT_THROW(ParsePrecision("float16"), InputError);
  for (const auto& p : parts) fs::remove(p);
  for (const auto& p : {path, f64, merged}) fs::remove(p);
}

TEST_F(Stream, AnInterruptedRunResumesToTheUninterruptedDatasets) {
  const Scenario sc = LoadScenario(kScenarios + "horyu4.toml",
                                   {"attitudes.alpha_x_deg.n=230", "attitudes.alpha_y_deg.n=200"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);  // 46 000 points: three blocks
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 2);
  const auto expect = Expected(sc, set, r);
  const std::string path = Temp("resume.h5");
  std::atomic<bool> stop{true};
  StreamOptions o;
  o.block_points = 16384;
  o.stop = &stop;
  {  // a CSV cannot be continued: stopped, it leaves nothing
    const std::string csv = Temp("stopped.csv");
    try {
      StreamSimulate(csv, sc, o);
      ADD_FAILURE() << "the CSV run was not stopped";
    } catch (const Interrupted& e) {
      EXPECT_FALSE(e.keep_output());
      EXPECT_NE(std::string(e.what()).find("nothing written"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(csv));
    EXPECT_FALSE(fs::exists(csv + ".tmp"));
  }
  EXPECT_THROW(StreamSimulate(path, sc, o), Interrupted);
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE(fs::exists(path + ".tmp"));
  {  // another run's options: refused, and the temporary file is kept
    StreamOptions other = o;
    other.stop = nullptr;
    other.resume = true;
    other.compression = Compression::Parse("none");
    try {
      StreamSimulate(path, sc, other);
      ADD_FAILURE() << "resumed with another compression";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cannot resume"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    const Scenario changed =
        LoadScenario(kScenarios + "horyu4.toml",
                     {"attitudes.alpha_x_deg.n=230", "attitudes.alpha_y_deg.n=200", "seed=99"});
    other.compression = o.compression;
    EXPECT_THROW(StreamSimulate(path, changed, other), InputError);
    EXPECT_TRUE(fs::exists(path + ".tmp"));
  }
  o.stop = nullptr;
  o.resume = true;
  o.block_points = 2 * 16384;  // the block size may differ
  const StreamSummary sum = StreamSimulate(path, sc, o);
  EXPECT_EQ(sum.resume.resumed_from, 16384u);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_TRUE(Datasets(path) == expect);
  size_t fine = 0;
  for (size_t k = 0; k < r.n; ++k) fine += (r.status[k] & (kStatusCoarse | kStatusInvalidSun)) == 0;
  EXPECT_EQ(sum.fine, fine);  // the resumed rows' counts read back from the file
  {
    H5::H5File f(path, H5F_ACC_RDONLY);
    EXPECT_TRUE(f.openGroup("/").attrExists("complete"));
    EXPECT_FALSE(f.openGroup("/").attrExists("rows_done"));
  }
  // --resume with nothing to resume runs from the start.
  fs::remove(path);
  EXPECT_EQ(StreamSimulate(path, sc, o).resume.resumed_from, 0u);
  EXPECT_TRUE(Datasets(path) == expect);
  // A temporary file killed before its first flush (here: garbage) is started afresh, with the
  // reason.
  std::ofstream(path + ".tmp") << "not HDF5";
  const StreamSummary fresh = StreamSimulate(path, sc, o);
  EXPECT_EQ(fresh.resume.resumed_from, 0u);
  EXPECT_NE(fresh.resume.restarted.find("not an HDF5 file): started afresh"), std::string::npos)
      << fresh.resume.restarted;
  EXPECT_TRUE(Datasets(path) == expect);
  fs::remove(path);
}

// An empirical rate term (models/empirical.h) differentiates along the whole time series: the
// streamed sweep runs it as one block, so its file equals the whole sweep's whatever the block
// size asked for, and a shard, which would cut the differences, is refused naming the switch.
TEST_F(Stream, AnEmpiricalRateTermIsSimulatedWholeAndNotSharded) {
  const Scenario sc = LoadScenario(
      kScenarios + "horyu4.toml",
      {"attitudes.kind=spin", "attitudes.duration_s=6000", "attitudes.max_off_axis_deg=60",
       "effects.empirical.enabled=true", "effects.empirical.variable=rate",
       "effects.empirical.channels=ABCD", "effects.empirical.common=true",
       "effects.empirical.range=[-0.5, 0.5]", "effects.empirical.values=[0.05, 0.0, 0.0, -0.05]"});
  const AttitudeSet set = GenerateAttitudes(sc.attitudes);
  ASSERT_GT(set.Size(), 16384u);
  const SweepResults r = RunSweep(sc.sensor, set, sc.seed, 2);
  SensorConfig off = sc.sensor;
  off.electronics.empirical.enabled = false;
  const SweepResults r0 = RunSweep(off, set, sc.seed, 2);
  double change = 0;
  for (size_t e = 0; e < r.signals_V.size(); ++e)
    change = std::max(change, std::abs(r.signals_V[e] - r0.signals_V[e]));
  EXPECT_GT(change, 1e-3) << "the rate term must change the signals";
  StreamOptions o;
  o.block_points = 16384;
  const std::string path = Temp("rate.h5");
  StreamSimulate(path, sc, o);
  const auto got = Datasets(path), expect = Expected(sc, set, r);
  for (const auto& [name, v] : expect) EXPECT_TRUE(got.at(name) == v) << name;
  fs::remove(path);
  o.shard = "1/2";
  std::string message;
  try {
    StreamSimulate(Temp("rate_shard.h5"), sc, o);
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("effects.empirical"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(Temp("rate_shard.h5")));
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
