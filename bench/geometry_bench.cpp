// Exact-area kernels per geometric regime, against the CGAL oracle measured in the same run.
// Run: build/bench/geometry_bench   (figures quoted in the README are medians of 5 repetitions)
#include <benchmark/benchmark.h>

#include <vector>

#include "bench/bench_report.h"
#include "geometry/cgal_oracle.h"
#include "geometry/disc_area.h"
#include "geometry/disc_area_batch.h"
#include "geometry/spot_shape.h"
#include "tests/test_utils/tolerances.h"

namespace quadsun {
namespace {

struct Spot {
  double x, y;
};

// Regimes: 0 all (uniform over the +-15 deg spot positions of HORYU-IV), 1 inside one element,
// 2 centred (four elements and five gap pieces), 3 on the outer edge.
std::vector<Spot> Spots(int regime, int n) {
  auto g = test::SeededRng(77 + regime);
  std::vector<Spot> s(n);
  for (auto& p : s) {
    switch (regime) {
      case 0:
        p = {test::Uniform(g, -0.85, 0.85), test::Uniform(g, -0.85, 0.85)};
        break;
      case 1:
        p = {test::Uniform(g, 0.56, 0.99), test::Uniform(g, 0.56, 0.99)};
        break;
      case 2:
        p = {test::Uniform(g, -0.2, 0.2), test::Uniform(g, -0.2, 0.2)};
        break;
      default:
        p = {test::Uniform(g, 1.1, 1.9), test::Uniform(g, -0.5, 0.5)};
        break;
    }
  }
  return s;
}

const DetectorLayout kLayout{1.45, 0.1};
constexpr double kR = 0.5;

void BM_DiscPieces(benchmark::State& st) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 4096);
  size_t i = 0;
  for (auto _ : st) {
    const Spot& p = spots[i++ & 4095];
    benchmark::DoNotOptimize(DiscPieces(p.x, p.y, kR, kLayout));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_DiscPieces)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

// The sweep's path: many spots of one radius per call (geometry/disc_area_batch.h), at the
// machine's SIMD width and at AVX2 (4 lanes; what a CPU without AVX-512 runs).
void RunBatch(benchmark::State& st, SimdLevel level) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 4096);
  std::vector<double> x(4096), y(4096), out(4096 * kNumPieces);
  for (int i = 0; i < 4096; ++i) {
    x[i] = spots[i].x;
    y[i] = spots[i].y;
  }
  for (auto _ : st) {
    DiscPiecesBatchAt(level, 4096, x.data(), y.data(), kR, kLayout, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * 4096);
}
void BM_DiscPiecesBatch(benchmark::State& st) { RunBatch(st, ActiveSimd()); }
BENCHMARK(BM_DiscPiecesBatch)->Arg(0)->Arg(1)->Arg(2)->Arg(3);
void BM_DiscPiecesBatchAvx2(benchmark::State& st) { RunBatch(st, SimdLevel::kAvx2); }
BENCHMARK(BM_DiscPiecesBatchAvx2)->Arg(0);

void BM_DiscPiecesScalar(benchmark::State& st) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 4096);
  size_t i = 0;
  for (auto _ : st) {
    const Spot& p = spots[i++ & 4095];
    benchmark::DoNotOptimize(DiscPiecesScalar(p.x, p.y, kR, kLayout));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_DiscPiecesScalar)->Arg(0);

// The thick-mask lens (centres 0.01 mm apart): the general arc-polygon engine (squares, and
// lenses before geometry/lens_area.h) and the lens's own closed form, on the same spots.
void BM_ArcEngine(benchmark::State& st) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 4096);
  const std::array<double, 4> lines = kLayout.Lines();
  size_t i = 0;
  for (auto _ : st) {
    const Spot& p = spots[i++ & 4095];
    const LensSpot l{p.x, p.y, p.x + 0.01, p.y, kR};
    double ax = 0, ay = 0;
    const ArcPolygon<double> poly = ShapeToArcPolygon<double>(SpotShape(l), ax, ay);
    benchmark::DoNotOptimize(RegionPieces<double>(poly, ax, ay, lines, ShapeArea(l)));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_ArcEngine)->Arg(0);

void BM_LensPieces(benchmark::State& st) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 4096);
  size_t i = 0;
  for (auto _ : st) {
    const Spot& p = spots[i++ & 4095];
    benchmark::DoNotOptimize(ShapePieces(LensSpot{p.x, p.y, p.x + 0.01, p.y, kR}, kLayout));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_LensPieces)->Arg(0);

void BM_CgalOracle(benchmark::State& st) {
  const auto spots = Spots(static_cast<int>(st.range(0)), 64);
  size_t i = 0;
  for (auto _ : st) {
    const Spot& p = spots[i++ & 63];
    benchmark::DoNotOptimize(CgalPieces(DiscSpot{p.x, p.y, kR}, kLayout));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_CgalOracle)->Arg(0)->MinTime(0.5);

}  // namespace
}  // namespace quadsun

int main(int argc, char** argv) {
  return quadsun::bench::RunWithRatios(
      argc, argv, {"BM_CgalOracle/0", "BM_DiscPiecesScalar/0", "BM_ArcEngine/0"}, "spot");
}
