#include "geometry/disc_area.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/disc_area_batch.h"
#include "geometry/reference.h"
#include "tests/test_utils/geometry_cases.h"

namespace quadsun {
namespace {

constexpr double kPi = std::numbers::pi;
using test::kAreaRelTol;

void ExpectValidPieces(const SpotPieces& p, double r, const std::string& what) {
  const double disc = DiscArea(r);
  for (int i = 0; i < kNumPieces; ++i) {
    EXPECT_GE(p.area_mm2[i], 0.0) << what << " piece " << PieceName(Piece(i));
    EXPECT_LE(p.area_mm2[i], disc) << what << " piece " << PieceName(Piece(i));
  }
  EXPECT_NEAR(p.Sum(), disc, kAreaRelTol * disc) << what;
}

void ExpectMatchesReference(const test::DiscCase& c, const SpotPieces& p) {
  const SpotPieces ref = ReferencePieces(DiscSpot{c.cx, c.cy, c.r}, c.layout);
  const double tol = kAreaRelTol * kPi * c.r * c.r;
  for (int i = 0; i < kNumPieces; ++i)
    EXPECT_NEAR(p.area_mm2[i], ref.area_mm2[i], tol)
        << c.regime << " piece " << PieceName(Piece(i)) << " cx=" << c.cx << " cy=" << c.cy
        << " r=" << c.r;
}

TEST(DiscArea, SpotInsideOneElementIsWholeDisc) {
  const DetectorLayout L{1.45, 0.1};
  const double r = 0.3;
  const SpotPieces p = DiscPieces(0.8, 0.8, r, L);  // inside B
  EXPECT_DOUBLE_EQ(p[Piece::kB], kPi * r * r);
  EXPECT_EQ(p[Piece::kA], 0.0);
  EXPECT_EQ(p.GapSum(), 0.0);
  EXPECT_EQ(p[Piece::kOutside], 0.0);
}

TEST(DiscArea, CentredSpotGivesFourEqualElements) {
  const DetectorLayout L{1.45, 0.1};
  const double r = 0.5;
  const SpotPieces p = DiscPieces(0, 0, r, L);
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(p.Element(i), p.Element(0), 1e-15);
  EXPECT_NEAR(p[Piece::kGapAB], p[Piece::kGapCD], 1e-15);
  EXPECT_NEAR(p[Piece::kGapBC], p[Piece::kGapDA], 1e-15);
  EXPECT_NEAR(p[Piece::kGapCentre], 0.1 * 0.1, 1e-15);  // the central square is fully covered
  // Each gap strip is half of the band |x| < g/2 minus the central square.
  const double hg = 0.05;
  const double band = 2 * (hg * std::sqrt(r * r - hg * hg) + r * r * std::asin(hg / r));  // |x|<hg
  EXPECT_NEAR(p[Piece::kGapAB], (band - 0.1 * 0.1) / 2, 1e-15);
}

TEST(DiscArea, MirrorSymmetry) {
  const DetectorLayout L{1.45, 0.1};
  const SpotPieces p = DiscPieces(0.21, -0.13, 0.5, L);
  const SpotPieces m = DiscPieces(-0.21, -0.13, 0.5, L);  // mirror x: A<->B, D<->C
  EXPECT_NEAR(p[Piece::kA], m[Piece::kB], 1e-15);
  EXPECT_NEAR(p[Piece::kD], m[Piece::kC], 1e-15);
  EXPECT_NEAR(p[Piece::kGapBC], m[Piece::kGapDA], 1e-15);
  const SpotPieces t = DiscPieces(-0.13, 0.21, 0.5, L);  // transpose x<->y: A<->C... (A stays)
  EXPECT_NEAR(p[Piece::kB], t[Piece::kB], 1e-15);
  EXPECT_NEAR(p[Piece::kA], t[Piece::kC], 1e-15);
}

TEST(DiscArea, HalfPlaneCutMatchesCircularSegment) {
  // Disc cut by one line at distance a from the centre: segment area r^2 acos(a/r) - a
  // sqrt(r^2-a^2).
  const double r = 0.7, a = 0.3;
  const double seg = r * r * std::acos(a / r) - a * std::sqrt(r * r - a * a);
  EXPECT_NEAR(DiscRectArea(0, 0, r, Rect{a, 10, -10, 10}), seg, 1e-15);
  EXPECT_NEAR(DiscRectArea(0, 0, r, Rect{-10, a, -10, 10}), kPi * r * r - seg, 1e-15);
}

TEST(DiscArea, SmallOffsetGivesLinearSlope) {
  // For a zero-gap detector, d(B+C - A-D)/dx at the centre = 2 * chord length 2r = 4r.
  const DetectorLayout L{1.45, 0.0};
  const double r = 0.5, h = 1e-6;
  auto diff = [&](double x) {
    const SpotPieces p = DiscPieces(x, 0, r, L);
    return p[Piece::kB] + p[Piece::kC] - p[Piece::kA] - p[Piece::kD];
  };
  EXPECT_NEAR((diff(h) - diff(-h)) / (2 * h), 4 * r, 1e-6);
}

TEST(DiscArea, AdversarialCasesAgreeWithReference) {
  for (const auto& c : test::AdversarialDiscCases()) {
    const SpotPieces p = DiscPieces(c.cx, c.cy, c.r, c.layout);
    ExpectValidPieces(p, c.r, c.regime);
    ExpectMatchesReference(c, p);
  }
}

TEST(DiscArea, SeededRandomCasesAgreeWithReference) {
  for (const auto& c : test::RandomDiscCases(20261214, 20000)) {
    const SpotPieces p = DiscPieces(c.cx, c.cy, c.r, c.layout);
    ExpectValidPieces(p, c.r, c.regime);
    ExpectMatchesReference(c, p);
    if (HasFailure()) break;
  }
}

// The vectorised sweep kernel under the same contract as DiscPieces: validity, sum, reference.
TEST(DiscAreaBatch, AdversarialAndSeededCasesAgreeWithReference) {
  auto cases = test::AdversarialDiscCases();
  const auto random = test::RandomDiscCases(20261214, 20000);
  cases.insert(cases.end(), random.begin(), random.end());
  for (const auto& c : cases) {
    // A batch of 11 identical spots (a full block and a padded one) of each case.
    // Every width: the machine's, AVX2 (4 lanes; the widest the CPU has when it lacks AVX2) and
    // the portable path.
    std::vector<double> x(11, c.cx), y(11, c.cy), out(11 * kNumPieces), port(11 * kNumPieces),
        avx2(11 * kNumPieces);
    DiscPiecesBatch(11, x.data(), y.data(), c.r, c.layout, out.data());
    DiscPiecesBatchAt(SimdLevel::kAvx2, 11, x.data(), y.data(), c.r, c.layout, avx2.data());
    DiscPiecesBatchPortable(11, x.data(), y.data(), c.r, c.layout, port.data());
    for (const auto* v : {&out, &avx2, &port})
      for (int b : {0, 10}) {
        SpotPieces p;
        std::copy(v->begin() + b * kNumPieces, v->begin() + (b + 1) * kNumPieces,
                  p.area_mm2.begin());
        ExpectValidPieces(p, c.r, c.regime);
        ExpectMatchesReference(c, p);
      }
    if (HasFailure()) break;
  }
}

TEST(DiscAreaBatch, ResultDoesNotDependOnPositionInTheBatch) {
  const auto cases = test::RandomDiscCases(99, 37);
  const DetectorLayout L{1.45, 0.1};
  std::vector<double> x, y;
  for (const auto& c : cases) {
    x.push_back(c.cx);
    y.push_back(c.cy);
  }
  for (SimdLevel level : {SimdLevel::kAvx512, SimdLevel::kAvx2}) {
    std::vector<double> all(37 * kNumPieces);
    DiscPiecesBatchAt(level, 37, x.data(), y.data(), 0.5, L, all.data());
    for (size_t start : {1u, 5u, 13u}) {  // the same spots at other offsets within blocks
      std::vector<double> part((37 - start) * kNumPieces);
      DiscPiecesBatchAt(level, 37 - start, x.data() + start, y.data() + start, 0.5, L, part.data());
      for (size_t k = 0; k < part.size(); ++k)
        ASSERT_EQ(part[k], all[start * kNumPieces + k]) << SimdName(level);
    }
  }
}

TEST(DiscArea, ScalarReferenceAgreesWithSharedCornerKernel) {
  for (const auto& c : test::RandomDiscCases(7, 5000)) {
    const SpotPieces a = DiscPieces(c.cx, c.cy, c.r, c.layout);
    const SpotPieces b = DiscPiecesScalar(c.cx, c.cy, c.r, c.layout);
    for (int i = 0; i < kNumPieces; ++i)
      ASSERT_NEAR(a.area_mm2[i], b.area_mm2[i], kAreaRelTol * kPi * c.r * c.r);
  }
}

TEST(DiscArea, MonotoneInRadius) {
  const DetectorLayout L{1.45, 0.1};
  double prev = 0;
  for (double r = 0.01; r < 3; r += 0.01) {
    const SpotPieces p = DiscPieces(0.3, -0.2, r, L);
    EXPECT_GE(p[Piece::kB] + p[Piece::kC] + p[Piece::kA] + p[Piece::kD],
              prev - kAreaRelTol * DiscArea(r));
    prev = p[Piece::kB] + p[Piece::kC] + p[Piece::kA] + p[Piece::kD];
  }
}

TEST(DiscArea, MonteCarloAgrees) {
  // Independent of both closed form and reference: hit-or-miss with 4e6 seeded points.
  const DetectorLayout L{1.45, 0.1};
  const double cx = 0.17, cy = -0.11, r = 0.5;
  auto rng = test::SeededRng(99);
  const int n = 4000000;
  int hits[kNumPieces] = {};
  int inside = 0;
  for (int k = 0; k < n; ++k) {
    const double x = test::Uniform(rng, -r, r), y = test::Uniform(rng, -r, r);
    if (x * x + y * y > r * r) continue;
    ++inside;
    const double px = cx + x, py = cy + y;
    const auto l = L.Lines();
    auto bin = [&](double v) { return v < l[1] ? 0 : (v < l[2] ? 1 : 2); };
    if (std::abs(px) > l[3] || std::abs(py) > l[3]) {
      ++hits[static_cast<int>(Piece::kOutside)];
    } else {
      ++hits[static_cast<int>(DetectorLayout::CellPiece(bin(px), bin(py)))];
    }
  }
  const SpotPieces p = DiscPieces(cx, cy, r, L);
  const double box = 4 * r * r;
  for (int i = 0; i < kNumPieces; ++i) {
    const double est = box * hits[i] / n;
    const double sigma = box * std::sqrt(std::max(1, hits[i])) / n;
    EXPECT_NEAR(p.area_mm2[i], est, 5 * sigma) << PieceName(Piece(i));
  }
  EXPECT_NEAR(box * inside / n, kPi * r * r, 5 * box * std::sqrt(inside) / n);
}

TEST(DiscArea, ZeroRadiusGivesZeroAreas) {
  const SpotPieces p = DiscPieces(0.1, 0.1, 0.0, DetectorLayout{});
  EXPECT_EQ(p.Sum(), 0.0);
}

}  // namespace
}  // namespace quadsun
