// The whole `quadsun simulate` command against its compute-only path, from 1e5 to 4e6 points (1e7
// and 1e8 with QUADSUN_BENCH_LARGE=1): wall time per point (linear in the size when the memory is
// flat) and the command's peak memory (flat: the sweep streams, sim/sweep_stream.h).
//   Command/<n>/<compression>  build/quadsun simulate on an n-point grid to an HDF5 file in /tmp,
//                              spawned, timed and its peak RSS read with wait4
//   Compute/<n>                the forward model over the same grid block by block in-process,
//                              no output: the reference (what the kernel alone costs)
// build/bench/stream_bench [--benchmark_repetitions=3]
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
#include "sim/scenario.h"
#include "sim/sweep.h"

extern char** environ;

namespace {

const std::string kScenario = QUADSUN_SOURCE_DIR "/scenarios/horyu4.toml";
const std::string kBin = QUADSUN_BINARY;

int Side(int64_t n) { return static_cast<int>(std::lround(std::sqrt(double(n)))); }

void BM_Command(benchmark::State& st, const char* compression) {
  const int side = Side(st.range(0));
  const std::string out = "/tmp/quadsun_stream_bench_" + std::to_string(getpid()) + ".h5";
  const std::string sx = "attitudes.alpha_x_deg.n=" + std::to_string(side),
                    sy = "attitudes.alpha_y_deg.n=" + std::to_string(side);
  std::vector<std::string> a = {kBin, "simulate", kScenario,       "--set",     sx,      "--set",
                                sy,   "--quiet",  "--compression", compression, "--out", out};
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  double rss_mb = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    pid_t pid = 0;
    if (posix_spawn(&pid, kBin.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
      st.SkipWithError("cannot spawn quadsun");
      return;
    }
    int status = 0;
    rusage u{};
    wait4(pid, &status, 0, &u);
    st.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      st.SkipWithError("quadsun simulate failed");
      return;
    }
    rss_mb = u.ru_maxrss / 1024.0;
  }
  std::remove(out.c_str());
  st.counters["peak_rss_MB"] = rss_mb;
  st.counters["bytes_per_point"] = rss_mb * 1048576.0 / (double(side) * side);
  st.SetItemsProcessed(st.iterations() * int64_t{side} * side);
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
BENCHMARK_CAPTURE(BM_Command, gzip, "gzip")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Command, none, "none")
    ->Apply(Sizes)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(argc, argv, {"BM_Compute/4000000"}, "point");
}
