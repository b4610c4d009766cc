#include "sim/studies/trade.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/io/errors.h"

namespace quadsun {
namespace {

namespace fs = std::filesystem;
const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";

TradeSpec SmallSpec() {
  TradeSpec s;
  s.axes = {ParseTradeAxis("diameter_mm", "0.6:1.4:3"), ParseTradeAxis("height_mm", "2,3.16,5"),
            TradeAxis{"gap_mm", {0.1}}};
  s.grid_n = 31;
  return s;
}

Scenario Base() {
  return LoadScenario(kScenarios + "horyu4.toml",
                      {"attitudes.alpha_x_deg.n=31", "attitudes.alpha_y_deg.n=31"});
}

// Every metric of the first n designs equal bit for bit (NaN equal to NaN) in two trade files.
void ExpectSameMetrics(const std::string& pa, const std::string& pb, size_t n) {
  H5::H5File a(pa, H5F_ACC_RDONLY), b(pb, H5F_ACC_RDONLY);
  for (const auto& m : TradeMetricNames()) {
    std::vector<double> x(n), y(n);
    a.openDataSet("metrics/" + m).read(x.data(), H5::PredType::NATIVE_DOUBLE);
    b.openDataSet("metrics/" + m).read(y.data(), H5::PredType::NATIVE_DOUBLE);
    for (size_t k = 0; k < n; ++k)
      EXPECT_TRUE(x[k] == y[k] || (std::isnan(x[k]) && std::isnan(y[k]))) << m << " design " << k;
  }
}

TEST(Trade, AxesAndShardsParseAndRejectMalformedSpecs) {
  EXPECT_EQ(ParseTradeAxis("d", "1:2:3").values, (std::vector<double>{1, 1.5, 2}));
  EXPECT_EQ(ParseTradeAxis("d", "0.5,1").values, (std::vector<double>{0.5, 1}));
  auto err = [](auto f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err([] { ParseTradeAxis("diameter", "1:x:3"); }).find("'x' is not a number"),
            std::string::npos);
  EXPECT_NE(err([] { ParseTradeAxis("diameter", "2:1:3"); }).find("min must not exceed max"),
            std::string::npos);
  EXPECT_NE(err([] { ParseTradeAxis("diameter", "1:2:0"); }).find("count must be an integer"),
            std::string::npos);
  int i, n;
  ParseShard("1/4", i, n);
  EXPECT_EQ(i, 1);
  EXPECT_EQ(n, 4);
  EXPECT_NE(err([&] { ParseShard("3/2", i, n); }).find("expected i/N with 0 <= i < N"),
            std::string::npos);
  EXPECT_NE(err([&] { ParseShard("1", i, n); }).find("expected i/N"), std::string::npos);
}

TEST(Trade, ImpossibleDesignsAreMarkedAndTheRestGoOn) {
  TradeSpec s = SmallSpec();
  s.axes[0] = ParseTradeAxis("diameter_mm", "1.0,3.5");  // 3.5 mm is wider than the 3 mm detector
  s.axes[1] = ParseTradeAxis("height_mm", "0,3.16");     // zero height
  const TradeResult r = RunTrade(Base(), s, 2, {}, nullptr, nullptr, std::atomic<bool>(false));
  ASSERT_EQ(r.designs.size(), 4u);
  EXPECT_FALSE(r.designs[0].valid);  // d = 1, h = 0
  EXPECT_NE(r.designs[0].reason.find("sensor.height_mm"), std::string::npos);
  EXPECT_TRUE(r.designs[1].valid);  // d = 1, h = 3.16
  EXPECT_FALSE(r.designs[2].valid);
  EXPECT_NE(r.designs[3].reason.find("must not exceed the detector width"), std::string::npos);
  EXPECT_TRUE(std::isnan(r.designs[3].metrics[2]));
}

TEST(Trade, PaperTrendsAccuracyImprovesWithHeight) {
  const TradeResult r =
      RunTrade(Base(), SmallSpec(), 2, {}, nullptr, nullptr, std::atomic<bool>(false));
  ASSERT_EQ(r.designs.size(), 9u);
  for (int d = 0; d < 3;
       ++d) {  // for each diameter, mean error falls and the fine FOV shrinks with h
    const auto& lo = r.designs[d * 3].metrics;
    const auto& hi = r.designs[d * 3 + 2].metrics;
    EXPECT_GT(lo[2], hi[2]) << "design " << d;
    EXPECT_GT(lo[0], hi[0]) << "design " << d;
  }
}

TEST(Trade, ShardsMergeToTheUnshardedFile) {
  const Scenario base = Base();
  const TradeSpec full = SmallSpec();
  const std::string dir = fs::temp_directory_path().string();
  const std::string whole = dir + "/quadsun_trade_whole.h5",
                    merged = dir + "/quadsun_trade_merged.h5";
  WriteTradeHdf5(whole, base,
                 RunTrade(base, full, 2, {}, nullptr, nullptr, std::atomic<bool>(false)));
  std::vector<std::string> parts;
  for (int i = 0; i < 3; ++i) {
    TradeSpec s = full;
    s.shard = i;
    s.shards = 3;
    parts.push_back(dir + "/quadsun_trade_shard" + std::to_string(i) + ".h5");
    WriteTradeHdf5(parts.back(), base,
                   RunTrade(base, s, 1, {}, nullptr, nullptr, std::atomic<bool>(false)));
  }
  MergeTradeFiles(parts, merged);
  ExpectSameMetrics(whole, merged, 9);
  parts.pop_back();
  EXPECT_THROW(MergeTradeFiles(parts, merged), InputError);  // a missing shard is an error
}

// A shard whose stored algorithm is not one quadsun knows: an InputError naming the file (it was
// std::invalid_argument, which the CLI reported as an internal error with exit status 1).
TEST(Trade, MergeOfAShardWithAnUnknownAlgorithmIsAnInputError) {
  const Scenario base = Base();
  TradeSpec s = SmallSpec();
  s.axes = {TradeAxis{"diameter_mm", {1.0}}};
  const std::string path = fs::temp_directory_path().string() + "/quadsun_trade_bad_alg.h5";
  WriteTradeHdf5(path, base, RunTrade(base, s, 1, {}, nullptr, nullptr, std::atomic<bool>(false)));
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    f.unlink("algorithm");
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    f.createDataSet("algorithm", st, H5::DataSpace(H5S_SCALAR)).write(std::string("bogus"), st);
  }
  try {
    MergeTradeFiles({path}, path + ".merged.h5");
    ADD_FAILURE() << "merge accepted an unknown algorithm";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": dataset algorithm must be one of"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(path + ".merged.h5"));
}

TEST(Trade, ResumeAfterAKillGivesTheSameFile) {
  const std::string dir = fs::temp_directory_path().string();
  const std::string ref = dir + "/quadsun_trade_ref.h5", out = dir + "/quadsun_trade_killed.h5";
  const std::string args =
      " trade " + kScenarios +
      "horyu4.toml --grid 151 --diameter 0.6:1.4:8 --height 2:6:8 --threads 1 --quiet --out ";
  fs::remove(ref);
  fs::remove(out);
  fs::remove(out + ".partial");
  ASSERT_EQ(std::system((std::string(QUADSUN_BINARY) + args + ref).c_str()), 0);
  // Start; SIGKILL it once the first designs are checkpointed; no complete-looking file may exist.
  const std::string cmd = std::string(QUADSUN_BINARY) + args + out +
                          " & pid=$!; for i in $(seq 200); do [ -s " + out +
                          ".partial ] && break; sleep 0.01; done; kill -9 $pid; wait $pid";
  std::system(cmd.c_str());
  ASSERT_TRUE(fs::exists(out + ".partial")) << "the run finished before the kill: make it longer";
  EXPECT_FALSE(fs::exists(out)) << "a killed run left an output file";
  ASSERT_EQ(std::system((std::string(QUADSUN_BINARY) + args + out + " --resume").c_str()), 0);
  EXPECT_FALSE(fs::exists(out + ".partial"));
  ExpectSameMetrics(ref, out, 64);
}

// The checkpoint belongs to its run: --resume reads a checkpoint of the same run, refuses one of
// another run naming the file (as the streams' CheckSameRun does), and starts afresh when a kill
// cut its first line.
TEST(Trade, CheckpointResumesOnlyItsOwnRun) {
  const std::string path = (fs::temp_directory_path() / "quadsun_trade_ck.partial").string();
  std::vector<DesignResult> done;
  DesignResult d;
  d.index = 7;
  d.valid = true;
  d.metrics.assign(TradeMetricNames().size(), 0.25);
  FILE* f = OpenCheckpoint(path, "run A", false, done);
  std::fputs(DesignToLine(d).c_str(), f);
  std::fclose(f);
  std::fclose(OpenCheckpoint(path, "run A", true, done));
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].index, 7u);
  EXPECT_EQ(done[0].metrics, d.metrics);
  std::string message;
  try {
    OpenCheckpoint(path, "run B", true, done);
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_EQ(message, path +
                         ": cannot resume: it was started as 'run A', this run is 'run B' "
                         "(remove it to start again)");
  std::ofstream(path) << "# run ru";  // a kill in the first line: nothing was finished
  std::fclose(OpenCheckpoint(path, "run B", true, done));
  EXPECT_TRUE(done.empty());
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "# run run B");
  fs::remove(path);
}

}  // namespace
}  // namespace quadsun
