// Geometry under attack: 10^7 seeded cases (10 shards of 10^6, run in parallel by ctest) across
// scales, tangencies built from exactly representable numbers, r -> 0, spots far off the detector,
// spots far larger than it, huge and tiny gaps. For the scalar closed form (DiscPieces) and the
// batch kernel (DiscPiecesBatch, AVX-512 where present, and its portable path): no piece below 0 or
// above pi r^2, and the ten pieces sum to pi r^2 within 1e-12 pi r^2.
// QUADSUN_ATTACK_CASES_PER_SHARD overrides the 10^6 per shard (docs/reliability.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "geometry/disc_area.h"
#include "geometry/disc_area_batch.h"

namespace quadsun {
namespace {

constexpr int kShards = 10;
constexpr int kGroup = 8;  // cases sharing radius and layout (one batch-kernel block)
constexpr double kSumTol = 1e-12;

uint64_t Mix(uint64_t x) {  // splitmix64: case k of the attack is a pure function of k
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
struct Draw {
  uint64_t s;
  double U(double lo, double hi) {
    s = Mix(s);
    return lo + (hi - lo) * double(s >> 11) * 0x1.0p-53;
  }
  uint64_t I(uint64_t n) {
    s = Mix(s);
    return s % n;
  }
};

struct Group {
  DetectorLayout layout;
  double r;
  double cx[kGroup], cy[kGroup];
};

// Family f of group g.
Group MakeGroup(uint64_t g) {
  Draw d{Mix(g * 0x2545f4914f6cdd1dull + 12345)};
  Group G;
  const int family = static_cast<int>(g % 6);
  auto near_lines = [&](Group& q, double spread) {
    const auto lines = q.layout.Lines();
    for (int k = 0; k < kGroup; ++k) {
      q.cx[k] = lines[d.I(4)] + d.U(-spread, spread);
      q.cy[k] = d.I(2) ? lines[d.I(4)] + d.U(-spread, spread)
                       : d.U(-1.5 * q.layout.HalfSize(), 1.5 * q.layout.HalfSize());
    }
  };
  switch (family) {
    case 0: {  // across scales: element 10^[-3, 1] mm, gap 0 or 10^[-12, 0.5] x element, r
               // 10^[-9, 1.3]
      const double s = std::pow(10.0, d.U(-3, 1));
      G.layout = {s, d.I(8) == 0 ? 0.0 : s * std::pow(10.0, d.U(-12, 0.5))};
      G.r = std::pow(10.0, d.U(-9, 1.3));
      near_lines(G, 1.2 * G.r);
      if (d.I(2))
        for (int k = 0; k < kGroup; ++k) {
          const double span = 1.5 * G.layout.HalfSize() + G.r;
          G.cx[k] = d.U(-span, span);
          G.cy[k] = d.U(-span, span);
        }
      break;
    }
    case 1: {  // tangencies from dyadic numbers: lines +-g/2, +-(g/2 + s), centre line +- r exactly
      const double s = std::ldexp(1.0 + double(d.I(64)), -int(d.I(8))),
                   gap = std::ldexp(double(d.I(16)), -int(4 + d.I(8)));
      G.layout = {s, gap};
      G.r = std::ldexp(1.0 + double(d.I(32)), -int(d.I(12)));
      const auto lines = G.layout.Lines();
      for (int k = 0; k < kGroup; ++k) {
        const double sx = d.I(2) ? 1.0 : -1.0, sy = d.I(2) ? 1.0 : -1.0;
        if (k % 2 == 0) {  // edge tangency
          G.cx[k] = lines[d.I(4)] + sx * G.r;
          G.cy[k] = lines[d.I(4)] + std::ldexp(double(d.I(64)), -6) * sy;
        } else {  // corner at distance exactly r: (3, 4, 5) scaled by r / 5 (dyadic when r is)
          G.cx[k] = lines[d.I(4)] + sx * 0.6 * G.r;
          G.cy[k] = lines[d.I(4)] + sy * 0.8 * G.r;
        }
      }
      break;
    }
    case 2: {  // r -> 0, down to 1e-150 mm (pi r^2 stays a normal number)
      G.layout = {d.U(0.1, 3), d.U(0, 0.3)};
      G.r = std::pow(10.0, -d.U(6, 150));
      near_lines(G, 2 * G.r);
      break;
    }
    case 3: {  // far off the detector: 10^[1, 8] detector sizes away
      G.layout = {d.U(0.1, 3), d.U(0, 0.3)};
      G.r = d.U(0.01, 2);
      for (int k = 0; k < kGroup; ++k) {
        const double far = G.layout.HalfSize() * std::pow(10.0, d.U(1, 8)), a = d.U(0, 6.283185307);
        G.cx[k] = far * std::cos(a);
        G.cy[k] = far * std::sin(a);
      }
      break;
    }
    case 4: {  // huge gaps (1-1000 x element) and tiny gaps (1e-15-1e-6 x element)
      const double s = d.U(0.1, 3);
      G.layout = {s, s * (d.I(2) ? std::pow(10.0, d.U(0, 3)) : std::pow(10.0, d.U(-15, -6)))};
      G.r = G.layout.HalfSize() * std::pow(10.0, d.U(-3, 0.3));
      near_lines(G, 1.2 * G.r);
      break;
    }
    default: {  // spot far larger than the detector (the detector inside the spot)
      G.layout = {d.U(0.1, 3), d.U(0, 0.3)};
      G.r = G.layout.HalfSize() * std::pow(10.0, d.U(0.2, 6));
      for (int k = 0; k < kGroup; ++k) {
        G.cx[k] = d.U(-0.5, 0.5) * G.r;
        G.cy[k] = d.U(-0.5, 0.5) * G.r;
      }
    }
  }
  return G;
}

struct Tally {
  uint64_t cases = 0, bad = 0;
  double worst_sum = 0;
  std::string first;
};

void Check(const double* a, const Group& G, int k, const char* path, Tally& t) {
  const double full = DiscArea(G.r);
  double sum = 0;
  bool ok = true;
  for (int p = 0; p < kNumPieces; ++p) {
    ok = ok && a[p] >= 0 && a[p] <= full;
    sum += a[p];
  }
  const double rel = std::abs(sum - full) / full;
  t.worst_sum = std::max(t.worst_sum, rel);
  ok = ok && rel <= kSumTol;
  ++t.cases;
  if (!ok && t.bad++ == 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: s=%.17g g=%.17g r=%.17g c=(%.17g, %.17g) sum rel %.3g",
                  path, G.layout.element_size_mm, G.layout.gap_mm, G.r, G.cx[k], G.cy[k], rel);
    t.first = buf;
  }
}

class Attack : public ::testing::TestWithParam<int> {};

TEST_P(Attack, PiecesStayInRangeAndSumToTheDisc) {
  uint64_t per_shard = 1000000;
  if (const char* e = std::getenv("QUADSUN_ATTACK_CASES_PER_SHARD"))
    per_shard = std::strtoull(e, nullptr, 10);
  const uint64_t groups = per_shard / kGroup, g0 = uint64_t(GetParam()) * groups;
  Tally scalar, batch, avx2, portable;
  double areas[kNumPieces * kGroup];
  for (uint64_t g = g0; g < g0 + groups; ++g) {
    const Group G = MakeGroup(g);
    for (int k = 0; k < kGroup; ++k) {
      const SpotPieces p = DiscPieces(G.cx[k], G.cy[k], G.r, G.layout);
      Check(p.area_mm2.data(), G, k, "DiscPieces", scalar);
    }
    DiscPiecesBatch(kGroup, G.cx, G.cy, G.r, G.layout, areas);
    for (int k = 0; k < kGroup; ++k) Check(areas + k * kNumPieces, G, k, "DiscPiecesBatch", batch);
    if (g % 4 == 0) {  // the AVX2 width (on an AVX-512 machine: sampled)
      DiscPiecesBatchAt(SimdLevel::kAvx2, kGroup, G.cx, G.cy, G.r, G.layout, areas);
      for (int k = 0; k < kGroup; ++k)
        Check(areas + k * kNumPieces, G, k, "DiscPiecesBatch avx2", avx2);
    }
    if (g % 16 == 0) {  // the portable path is DiscPieces per spot: sampled
      DiscPiecesBatchPortable(kGroup, G.cx, G.cy, G.r, G.layout, areas);
      for (int k = 0; k < kGroup; ++k)
        Check(areas + k * kNumPieces, G, k, "DiscPiecesBatchPortable", portable);
    }
  }
  std::printf(
      "shard %d: %llu cases; worst |sum - pi r^2| / pi r^2: scalar %.3g, batch %.3g, avx2 %.3g, "
      "portable %.3g\n",
      GetParam(), (unsigned long long)scalar.cases, scalar.worst_sum, batch.worst_sum,
      avx2.worst_sum, portable.worst_sum);
  EXPECT_EQ(scalar.bad, 0u) << scalar.first;
  EXPECT_EQ(batch.bad, 0u) << batch.first;
  EXPECT_EQ(avx2.bad, 0u) << avx2.first;
  EXPECT_EQ(portable.bad, 0u) << portable.first;
}

INSTANTIATE_TEST_SUITE_P(TenMillion, Attack, ::testing::Range(0, kShards));

}  // namespace
}  // namespace quadsun
