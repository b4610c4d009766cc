// The whole `quadsun simulate` and `quadsun errormap` commands against their compute-only paths,
// from 1e5 to 4e6 points (1e7 and 1e8 with QUADSUN_BENCH_LARGE=1): wall time per point (linear in
// the size when the memory is flat) and the command's peak memory (flat: the sweeps stream,
// sim/pipeline/sweep_stream.h, sim/calibration/errormap_stream.h).
//   Command/<compression>[_float32]/<n>
//                              build/quadsun simulate on an n-point grid to an HDF5 file in /tmp,
//                              spawned, timed and its peak RSS read with wait4
//   Compute/<n>                the forward model over the same grid block by block in-process,
//                              no output: the reference (what the kernel alone costs)
//   MapCommand/<n>             build/quadsun errormap --calibration CAL --png none (default gzip)
//   MapCompute/<n>             the map's fused pass (MapPoints) block by block, no output
// build/bench/stream_bench [--benchmark_repetitions=3]
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_report.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

extern char** environ;

namespace {

const std::string kScenario = QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml";
const std::string kBin = QUADSUN_BINARY;

int Side(int64_t n) { return static_cast<int>(std::lround(std::sqrt(double(n)))); }

// The calibration the map rows use (quadsun calibrate, once).
const std::string& CalibrationFile() {
  static const std::string path = [] {
    const std::string p = "/tmp/quadsun_stream_bench_cal_" + std::to_string(getpid()) + ".toml";
    const std::string cmd = kBin + " calibrate " + kScenario + " --out " + p + " >/dev/null";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "quadsun calibrate failed\n");
    return p;
  }();
  return path;
}

// Spawns quadsun with `a` (after the binary) once per iteration: wall time and peak RSS.
void RunCommand(benchmark::State& st, std::vector<std::string> a, int side,
                const std::string& out) {
  a.insert(a.begin(), kBin);
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  double rss_mb = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    pid_t pid = 0;
    posix_spawn_file_actions_t fa;  // stdout (errormap's JSON) away from the report
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    const int rc = posix_spawn(&pid, kBin.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      st.SkipWithError("cannot spawn quadsun");
      return;
    }
    int status = 0;
    rusage u{};
    wait4(pid, &status, 0, &u);
    st.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      st.SkipWithError(("quadsun " + a[1] + " failed").c_str());
      return;
    }
    rss_mb = u.ru_maxrss / 1024.0;
  }
  std::remove(out.c_str());
  st.counters["peak_rss_MB"] = rss_mb;
  st.counters["bytes_per_point"] = rss_mb * 1048576.0 / (double(side) * side);
  st.SetItemsProcessed(st.iterations() * int64_t{side} * side);
}

void BM_Command(benchmark::State& st, const char* compression, const char* precision) {
  const int side = Side(st.range(0));
  const std::string out = "/tmp/quadsun_stream_bench_" + std::to_string(getpid()) + ".h5";
  RunCommand(st,
             {"simulate", kScenario, "--set", "attitudes.alpha_x_deg.n=" + std::to_string(side),
              "--set", "attitudes.alpha_y_deg.n=" + std::to_string(side), "--quiet",
              "--compression", compression, "--precision", precision, "--out", out},
             side, out);
}

void BM_MapCommand(benchmark::State& st) {
  const int side = Side(st.range(0));
  const std::string out = "/tmp/quadsun_stream_bench_map_" + std::to_string(getpid()) + ".h5";
  RunCommand(st,
             {"errormap", kScenario, "--set", "attitudes.alpha_x_deg.n=" + std::to_string(side),
              "--set", "attitudes.alpha_y_deg.n=" + std::to_string(side), "--quiet",
              "--calibration", CalibrationFile(), "--png", "none", "--out", out},
             side, out);
}

void BM_MapCompute(benchmark::State& st) {
  const int side = Side(st.range(0));
  const quadsun::Scenario sc =
      quadsun::LoadScenario(kScenario, {"attitudes.alpha_x_deg.n=" + std::to_string(side),
                                        "attitudes.alpha_y_deg.n=" + std::to_string(side)});
  const quadsun::Calibration cal = quadsun::ReadCalibration(CalibrationFile());
  const size_t n = size_t(side) * side, block = size_t{1} << 18;
  std::vector<double> signals(4 * block), err(block), ex(block), ey(block);
  std::vector<uint32_t> status(block), flags(block);
  std::vector<uint8_t> fine(block);
  for (auto _ : st) {
    for (size_t k0 = 0; k0 < n; k0 += block) {
      const size_t m = std::min(block, n - k0);
      const quadsun::AttitudeSet b = quadsun::GenerateAttitudeBlock(sc.attitudes, k0, m);
      quadsun::MapPoints(sc, cal, b.sun.data(), m, k0, 0,
                         {signals.data(), status.data(), err.data(), flags.data(), ex.data(),
                          ey.data(), fine.data()});
      benchmark::DoNotOptimize(err.data());
    }
  }
  st.SetItemsProcessed(st.iterations() * int64_t(n));
}

void BM_Compute(benchmark::State& st) {
  const int side = Side(st.range(0));
  const quadsun::Scenario sc =
      quadsun::LoadScenario(kScenario, {"attitudes.alpha_x_deg.n=" + std::to_string(side),
                                        "attitudes.alpha_y_deg.n=" + std::to_string(side)});
  const size_t n = size_t(side) * side, block = size_t{1} << 18;
  for (auto _ : st) {
    for (size_t k0 = 0; k0 < n; k0 += block) {
      const size_t m = std::min(block, n - k0);
      const quadsun::AttitudeSet b = quadsun::GenerateAttitudeBlock(sc.attitudes, k0, m);
      const quadsun::SweepResults r = quadsun::RunSweep(sc.sensor, b, sc.seed, 0, true, k0);
      benchmark::DoNotOptimize(r.signals_V.data());
    }
  }
  st.SetItemsProcessed(st.iterations() * int64_t(n));
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (int64_t n : {int64_t{100000}, int64_t{1000000}, int64_t{4000000}}) b->Arg(n);
  if (std::getenv("QUADSUN_BENCH_LARGE"))
    for (int64_t n : {int64_t{10000000}, int64_t{100000000}}) b->Arg(n);
}

BENCHMARK(BM_Compute)->Apply(Sizes)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Command, gzip, "gzip", "float64")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Command, none, "none", "float64")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Command, gzip_float32, "gzip", "float32")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Command, none_float32, "none", "float32")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MapCompute)->Apply(Sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MapCommand)->Apply(Sizes)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(argc, argv, {"BM_Compute/4000000"}, "point");
}
