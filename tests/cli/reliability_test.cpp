// Reliability of the outputs a flight-software engineer relies on: files are identical whatever the
// thread count (and, apart from the one created_utc attribute, whenever they are made), and a run
// killed with SIGKILL at any moment leaves either no file at the output name or the complete file;
// --resume then gives the uninterrupted run's file byte for byte.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

extern char** environ;

namespace {

namespace fs = std::filesystem;
const std::string kBin = QUADSUN_BINARY;
const std::string kSrc = QUADSUN_SOURCE_DIR;
const fs::path kDir = fs::temp_directory_path() / "quadsun_reliability";

std::vector<std::string> Split(const std::string& args) {
  std::vector<std::string> v;
  std::stringstream ss(args);
  std::string a;
  while (ss >> a) v.push_back(a);
  return v;
}

pid_t Spawn(const std::string& args, const std::string& log) {
  std::vector<std::string> a = Split(args);
  a.insert(a.begin(), kBin);
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, kBin.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Runs to the end; returns the exit status.
int Quadsun(const std::string& args) {
  int st = 0;
  waitpid(Spawn(args, (kDir / "run.log").string()), &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// Starts, sends SIGKILL after `seconds`; true when the kill landed before the run ended.
bool RunKilledAfter(const std::string& args, double seconds) {
  const pid_t pid = Spawn(args, (kDir / "killed.log").string());
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const bool killed = kill(pid, SIGKILL) == 0;
  int st = 0;
  waitpid(pid, &st, 0);
  return killed && WIFSIGNALED(st);
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double Seconds(const std::string& args) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(Quadsun(args), 0);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class Reliability : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(kDir);
    setenv("SOURCE_DATE_EPOCH", "1700000000", 1);  // the one timestamp, fixed
  }
};

TEST_F(Reliability, OneTwoAndFourThreadsGiveByteIdenticalFiles) {
  const std::string h4 = kSrc + "/scenarios/horyu4.toml";
  const std::string rec = kSrc + "/tests/data/recordings/dev_saturation/";
  std::map<std::string, std::string> first;
  for (int t : {1, 2, 4}) {
    const fs::path d = kDir / ("threads" + std::to_string(t));
    fs::remove_all(d);
    fs::create_directories(d);
    const std::string T = " --threads " + std::to_string(t);
    const std::string o = d.string() + "/";
    ASSERT_EQ(Quadsun("simulate " + h4 + T + " --out " + o + "sim.h5"), 0);
    ASSERT_EQ(Quadsun("simulate " + h4 + T + " --out " + o + "sim.csv"), 0);
    ASSERT_EQ(Quadsun("errormap " + h4 + T + " --out " + o + "map.h5 --png " + o + "map.png"), 0);
    ASSERT_EQ(Quadsun("trade " + h4 + T +
                      " --grid 41 --diameter 0.8:1.2:3 --height 2:4:3 --quiet --out " + o +
                      "trade.h5 --csv " + o + "trade.csv"),
              0);
    ASSERT_EQ(Quadsun("conceal " + kSrc + "/scenarios/diagnosis/grid.toml" + T +
                      " --effect gain_mismatch --out " + o + "conceal.csv"),
              0);
    ASSERT_EQ(Quadsun("diagnose " + rec + "nominal.toml " + rec + "recording.csv" + T +
                      " --report " + o + "diag"),
              0);
    setenv("OMP_NUM_THREADS", std::to_string(t).c_str(), 1);  // testvectors has no --threads
    ASSERT_EQ(Quadsun("testvectors " + h4 + " --out-dir " + o + "tv"), 0);
    unsetenv("OMP_NUM_THREADS");
    size_t files = 0;
    for (const auto& f : fs::recursive_directory_iterator(d)) {
      if (!f.is_regular_file()) continue;
      ++files;
      const std::string rel = fs::relative(f.path(), d).string(), bytes = Slurp(f.path());
      if (t == 1)
        first[rel] = bytes;
      else
        EXPECT_TRUE(first.count(rel) && first[rel] == bytes)
            << rel << " differs at " << t << " threads";
    }
    EXPECT_EQ(files, first.size());
  }
  EXPECT_GE(first.size(), 14u);
}

TEST_F(Reliability, RunsAtDifferentTimesDifferOnlyInTheCreatedUtcAttribute) {
  // Same SOURCE_DATE_EPOCH a second apart: identical, so the clock reaches the file nowhere else.
  const std::string h4 = kSrc + "/scenarios/horyu4.toml";
  const fs::path a = kDir / "when_a.h5", b = kDir / "when_b.h5", c = kDir / "when_c.h5";
  ASSERT_EQ(Quadsun("simulate " + h4 + " --out " + a.string()), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  ASSERT_EQ(Quadsun("simulate " + h4 + " --out " + b.string()), 0);
  EXPECT_EQ(Slurp(a), Slurp(b));
  EXPECT_NE(Slurp(a).find("2023-11-14T22:13:20Z"), std::string::npos);  // 1700000000
  // Without it, created_utc is the time of the run.
  unsetenv("SOURCE_DATE_EPOCH");
  const std::time_t now = std::time(nullptr);
  ASSERT_EQ(Quadsun("simulate " + h4 + " --out " + c.string()), 0);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char day[16];
  std::strftime(day, sizeof day, "%Y-%m-%dT", &tm);
  EXPECT_NE(Slurp(c).find(day), std::string::npos) << day;
}

TEST_F(Reliability, SimulateKilledAtRandomMomentsLeavesNothingOrTheCompleteFile) {
  const std::string args = "simulate " + kSrc +
                           "/scenarios/horyu4.toml --set attitudes.alpha_x_deg.n=501 --set "
                           "attitudes.alpha_y_deg.n=501 --out ";
  const fs::path ref = kDir / "sim_ref.h5", out = kDir / "sim_killed.h5";
  fs::remove(ref);
  // The run's duration: the shorter of two runs (ctest -j runs heavy tests beside this one; one
  // slowed reference run put most kill times past the end of the later runs).
  const double t = std::min(Seconds(args + ref.string()), Seconds(args + ref.string()));
  const std::string want = Slurp(ref);
  // Kills until 5 have landed during a run (at most 30 tries): under ctest -j beside heavy tests,
  // or a sanitizer build, the later runs can be faster or slower than the reference ones, so a fixed
  // number of tries sometimes had too few kills land (CI under ASan: 4 of 10) while nothing was
  // wrong with the files. Every run, killed or finished, must leave nothing or the complete file.
  std::mt19937_64 rng(20261214);
  int killed = 0, complete = 0, tries = 0;
  for (; tries < 30 && killed < 5; ++tries) {
    fs::remove(out);
    const double at = std::uniform_real_distribution<double>(0.0, 1.2 * t)(rng);
    killed += RunKilledAfter(args + out.string(), at);
    if (fs::exists(out)) {  // only ever the complete file
      ++complete;
      EXPECT_EQ(Slurp(out), want) << "kill at " << at << " s left an incomplete file";
    }
  }
  std::printf("%d kills over [0, %.2f s]: %d landed during the run, %d runs had finished\n", tries,
              1.2 * t, killed, complete);
  EXPECT_GE(killed, 5) << "the run is too short for the kills to land";
  // A rerun over a leftover temporary file succeeds and gives the same file.
  ASSERT_EQ(Quadsun(args + out.string()), 0);
  EXPECT_EQ(Slurp(out), want);
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
}

// simulate and errormap --resume after SIGKILL at random moments: each attempt continues the
// previous one's temporary file from its last finished block; the final file has the
// uninterrupted run's datasets and attributes (h5diff, hdf5-tools).
TEST_F(Reliability, SweepsKilledRepeatedlyThenResumedEqualTheUninterruptedFile) {
  const std::string cal = (kDir / "resume_cal.toml").string();  // the map's time is the map's
  ASSERT_EQ(Quadsun("calibrate " + kSrc + "/scenarios/horyu4.toml --out " + cal), 0);
  for (const std::string cmd : {"simulate", "errormap"}) {
    const std::string args = cmd + " " + kSrc +
                             "/scenarios/horyu4.toml --set attitudes.alpha_x_deg.n=1201 --set "
                             "attitudes.alpha_y_deg.n=1001 --quiet " +
                             (cmd == "errormap" ? "--png none --calibration " + cal + " " : "") +
                             "--out ";
    const fs::path ref = kDir / (cmd + "_ref.h5"), out = kDir / (cmd + "_resumed.h5");
    fs::remove(ref);
    fs::remove(out);
    fs::remove(out.string() + ".tmp");
    const double t = Seconds(args + ref.string());
    std::mt19937_64 rng(cmd == "simulate" ? 5 : 6);
    int landed = 0, resumable = 0;
    for (int i = 0; i < 6; ++i) {
      const double at = std::uniform_real_distribution<double>(0.1 * t, 0.7 * t)(rng);
      landed += RunKilledAfter(args + out.string() + " --resume", at);
      if (fs::exists(out)) {  // only ever the complete file
        EXPECT_EQ(std::system(("h5diff -q " + ref.string() + " " + out.string()).c_str()), 0)
            << cmd << ": a kill at " << at << " s left an incomplete file at the output name";
      }
      resumable += fs::exists(out.string() + ".tmp");
    }
    EXPECT_GE(landed, 3) << cmd;
    EXPECT_GE(resumable, 1) << cmd;
    {  // SIGINT: the run finishes its block, keeps the temporary file, exits with 130
      fs::remove(out);
      const pid_t pid = Spawn(args + out.string() + " --resume", (kDir / "sigint.log").string());
      std::this_thread::sleep_for(std::chrono::duration<double>(0.3 * t));
      kill(pid, SIGINT);
      int st = 0;
      waitpid(pid, &st, 0);
      ASSERT_TRUE(WIFEXITED(st)) << cmd;
      if (WEXITSTATUS(st) == 130) {
        EXPECT_TRUE(fs::exists(out.string() + ".tmp")) << cmd;
        EXPECT_FALSE(fs::exists(out)) << cmd;
        EXPECT_NE(Slurp(kDir / "sigint.log").find("continue with --resume"), std::string::npos);
      } else {
        EXPECT_EQ(WEXITSTATUS(st), 0) << cmd << ": " << Slurp(kDir / "sigint.log");
        std::printf("%s: the SIGINT came after the last block\n", cmd.c_str());
      }
    }
    ASSERT_EQ(Quadsun(args + out.string() + " --resume"), 0) << cmd;
    EXPECT_EQ(std::system(("h5diff " + ref.string() + " " + out.string() + " >" +
                           (kDir / "h5diff.log").string() + " 2>&1")
                              .c_str()),
              0)
        << cmd << ": the resumed file differs from the uninterrupted one (see "
        << (kDir / "h5diff.log").string() << ")";
    EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
    std::printf("%s: %d of 6 kills landed; the resumed file is %sbyte-identical\n", cmd.c_str(),
                landed, Slurp(out) == Slurp(ref) ? "" : "not ");
  }
}

TEST_F(Reliability, TradeKilledRepeatedlyThenResumedEqualsTheUninterruptedFile) {
  const std::string args = "trade " + kSrc +
                           "/scenarios/horyu4.toml --grid 121 --diameter 0.6:1.4:10 --height "
                           "2:6:10 --threads 1 --quiet --out ";
  const fs::path ref = kDir / "trade_ref.h5", out = kDir / "trade_killed.h5";
  fs::remove(ref);
  fs::remove(out);
  fs::remove(out.string() + ".partial");
  const double t = Seconds(args + ref.string());
  std::mt19937_64 rng(42);
  int landed = 0;
  for (int i = 0; i < 6; ++i) {  // each attempt resumes the previous one's checkpoint
    const double at = std::uniform_real_distribution<double>(0.05, 0.5 * t)(rng);
    landed += RunKilledAfter(args + out.string() + " --resume", at);
    if (fs::exists(out)) {
      EXPECT_EQ(Slurp(out), Slurp(ref)) << "an incomplete file after a kill";
    }
  }
  EXPECT_GE(landed, 3);
  ASSERT_EQ(Quadsun(args + out.string() + " --resume"), 0);
  EXPECT_EQ(Slurp(out), Slurp(ref)) << "resumed file differs from the uninterrupted one";
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

}  // namespace

namespace {

// A run too large for the memory it is given (here an address-space limit) is the request's size,
// not a bug: one line, exit 2, no output file — never "internal error", exit 1 (issue 15).
TEST_F(Reliability, OutOfMemoryIsOneLineExitTwoAndNoOutputFile) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan reserves more address space than the limit this test sets";
#endif
  const fs::path out = kDir / "oom.h5", log = kDir / "oom.log";
  fs::remove(out);
  // An error map without --calibration calibrates on its own set, which it holds (the map itself
  // streams in bounded memory and would not run out).
  const std::string cmd = "ulimit -v 1500000; " + kBin + " errormap " + kSrc +
                          "/scenarios/horyu4.toml --set attitudes.alpha_x_deg.n=4000 --set "
                          "attitudes.alpha_y_deg.n=4000 --force --png none --out " +
                          out.string() + " > /dev/null 2> " + log.string();
  const int raw = std::system(("/bin/sh -c '" + cmd + "'").c_str());
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 2);
  const std::string err = Slurp(log);
  EXPECT_NE(err.find("quadsun: error: out of memory"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
}

}  // namespace
