#include "geometry/disc_area_batch.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "geometry/disc_area.h"

// glibc libmvec's 8-lane AVX-512 acos (<= 4 ulp), GLIBC_2.35+.
extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_acos(__m512d);
// and its 4-lane AVX2 acos.
extern "C" __attribute__((target("avx2"))) __m256d _ZGVdN4v_acos(__m256d);

namespace quadsun {
namespace {

constexpr int L = kBatchLanes;
constexpr double kPi = std::numbers::pi;

struct BlockConsts {
  bool skip_clamped;
  double lines[4];
  double hi[9];  // min(pi r^2, cell area), index j * 3 + i
  int piece[9];  // Piece of cell (i, j)
  double inv_r, r2, disc;
};

// ---- AVX-512 path -------------------------------------------------------------------------------
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_*() as their pass-through operand, which
// -Wuninitialized and -Wmaybe-uninitialized report at every inlined call (GCC bug 105593, fixed in
// GCC 13): silenced for the AVX-512 functions of this file only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define QS_AVX512 __attribute__((target("avx512f,avx512dq"), always_inline)) inline

// Whether libmvec's acos gives +0 at 1 and the double nearest pi at -1 (checked once at start-up,
// per width): then T(+-1) is exactly +0 or pi and a line every lane of which lies outside the disc
// needs no acos (the same bits as computing it). v: acos of (-1, 1, -1, 1, ...), n values.
bool ExactAtPlusMinusOne(const double* v, int n) {
  const double zero = 0.0, pi = kPi;
  for (int i = 0; i < n; ++i)
    if (std::memcmp(&v[i], i % 2 ? &zero : &pi, sizeof(double)) != 0) return false;
  return true;
}

__attribute__((target("avx512f"))) bool Acos512ExactAtPlusMinusOne() {
  alignas(64) double v[8];
  _mm512_store_pd(v, _ZGVeN8v_acos(_mm512_set_pd(1, -1, 1, -1, 1, -1, 1, -1)));
  return ExactAtPlusMinusOne(v, 8);
}

// T(w) = acos w - w sqrt(1 - w^2) of one line's 8 lanes. Returns whether every lane lies outside
// the disc (|w| == 1 after the clamp): then T is exactly +0 (w = 1) or pi (w = -1), so with
// skip_clamped no acos is needed (the same bits as computing it), and no corner on the line is
// inside the disc (u^2 + v^2 >= 1).
QS_AVX512 bool LineTerm512(__m512d w, __m512d& t, bool skip_clamped) {
  const __m512d one = _mm512_set1_pd(1.0);
  const bool clamped = _mm512_cmp_pd_mask(_mm512_abs_pd(w), one, _CMP_EQ_OQ) == 0xFF;
  if (skip_clamped && clamped) {
    t = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(w, _mm512_setzero_pd(), _CMP_LT_OQ),
                            _mm512_set1_pd(kPi));
    return true;
  }
  const __m512d sq = _mm512_sqrt_pd(_mm512_mul_pd(_mm512_sub_pd(one, w), _mm512_add_pd(one, w)));
  t = _mm512_fnmadd_pd(w, sq, _ZGVeN8v_acos(w));
  return clamped;
}

// The corner outside the disc: half-plane terms.
QS_AVX512 __m512d CornerOut512(__m512d u, __m512d tu, __m512d v, __m512d tv) {
  const __m512d zero = _mm512_setzero_pd();
  const __mmask8 nu = _mm512_cmp_pd_mask(u, zero, _CMP_LT_OQ),
                 nv = _mm512_cmp_pd_mask(v, zero, _CMP_LT_OQ);
  return _mm512_sub_pd(_mm512_add_pd(_mm512_maskz_mov_pd(nu, tv), _mm512_maskz_mov_pd(nv, tu)),
                       _mm512_maskz_mov_pd(nu & nv, _mm512_set1_pd(kPi)));
}

// Unit-disc area of {X >= u, Y >= v}: formula inside the disc, half-plane terms outside.
QS_AVX512 __m512d Corner512(__m512d u, __m512d tu, __m512d v, __m512d tv) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d uv2 = _mm512_mul_pd(_mm512_add_pd(u, u), v);
  const __m512d in = _mm512_mul_pd(
      _mm512_set1_pd(0.5),
      _mm512_add_pd(_mm512_add_pd(tu, tv), _mm512_sub_pd(uv2, _mm512_set1_pd(0.5 * kPi))));
  const __mmask8 nu = _mm512_cmp_pd_mask(u, zero, _CMP_LT_OQ),
                 nv = _mm512_cmp_pd_mask(v, zero, _CMP_LT_OQ);
  const __m512d out =
      _mm512_sub_pd(_mm512_add_pd(_mm512_maskz_mov_pd(nu, tv), _mm512_maskz_mov_pd(nv, tu)),
                    _mm512_maskz_mov_pd(nu & nv, _mm512_set1_pd(kPi)));
  const __mmask8 inside = _mm512_cmp_pd_mask(_mm512_fmadd_pd(u, u, _mm512_mul_pd(v, v)),
                                             _mm512_set1_pd(1.0), _CMP_LT_OQ);
  return _mm512_mask_blend_pd(inside, out, in);
}

// The 8 spots' rows of 10 pieces from the 10 piece vectors: pieces 0-7 by an 8 x 8 transpose in
// registers (data movement only), the last two lane by lane.
QS_AVX512 void StoreRows512(const __m512d (&p)[kNumPieces], double* out) {
  static_assert(kNumPieces == 10);
  __m512d a[8], b[8];
  for (int q = 0; q < 4; ++q) {  // a[2q] = lanes 0,2,4,6 of rows 2q, 2q+1 interleaved; a[2q+1] odd
    a[2 * q] = _mm512_unpacklo_pd(p[2 * q], p[2 * q + 1]);
    a[2 * q + 1] = _mm512_unpackhi_pd(p[2 * q], p[2 * q + 1]);
  }
  const __m512i lo2 = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0),
                hi2 = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
  for (int h = 0; h < 2; ++h)      // rows 0-3 (h = 0) and 4-7 (h = 1)
    for (int o = 0; o < 2; ++o) {  // even (o = 0) or odd lanes
      const __m512d x = a[4 * h + o], y = a[4 * h + 2 + o];
      b[4 * h + 2 * o] = _mm512_permutex2var_pd(x, lo2, y);      // lanes 0/4 (or 1/5)
      b[4 * h + 2 * o + 1] = _mm512_permutex2var_pd(x, hi2, y);  // lanes 2/6 (or 3/7)
    }
  const __m512i lo4 = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0),
                hi4 = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
  // b[0]: lanes 0/4, b[1]: 2/6, b[2]: 1/5, b[3]: 3/7 (rows 0-3); b[4..7] the same for rows 4-7
  const int lane_of[4] = {0, 2, 1, 3};
  for (int q = 0; q < 4; ++q) {
    const int lane = lane_of[q];
    _mm512_storeu_pd(out + lane * kNumPieces, _mm512_permutex2var_pd(b[q], lo4, b[4 + q]));
    _mm512_storeu_pd(out + (lane + 4) * kNumPieces, _mm512_permutex2var_pd(b[q], hi4, b[4 + q]));
  }
  alignas(64) double last[2][L];
  _mm512_store_pd(last[0], p[8]);
  _mm512_store_pd(last[1], p[9]);
  for (int lane = 0; lane < L; ++lane) {
    out[lane * kNumPieces + 8] = last[0][lane];
    out[lane * kNumPieces + 9] = last[1][lane];
  }
}

__attribute__((target("avx512f,avx512dq"))) void Block512(const BlockConsts& k, const double* cx,
                                                          const double* cy, double* out) {
  const __m512d x = _mm512_loadu_pd(cx), y = _mm512_loadu_pd(cy), inv = _mm512_set1_pd(k.inv_r);
  const __m512d lo = _mm512_set1_pd(-1.0), hi1 = _mm512_set1_pd(1.0);
  __m512d u[4], v[4], tu[4], tv[4];
  bool out_u[4], out_v[4];
  for (int l = 0; l < 4; ++l) {
    const __m512d line = _mm512_set1_pd(k.lines[l]);
    u[l] = _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(line, x), inv), lo), hi1);
    out_u[l] = LineTerm512(u[l], tu[l], k.skip_clamped);
    v[l] = _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(line, y), inv), lo), hi1);
    out_v[l] = LineTerm512(v[l], tv[l], k.skip_clamped);
  }
  __m512d c[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      c[i][j] = out_u[i] || out_v[j] ? CornerOut512(u[i], tu[i], v[j], tv[j])
                                     : Corner512(u[i], tu[i], v[j], tv[j]);
  const __m512d r2 = _mm512_set1_pd(k.r2), zero = _mm512_setzero_pd(),
                disc = _mm512_set1_pd(k.disc);
  __m512d p[kNumPieces];  // by Piece, each over the 8 spots
  __m512d inner = zero;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const __m512d unit = _mm512_add_pd(
          _mm512_sub_pd(_mm512_sub_pd(c[i][j], c[i + 1][j]), c[i][j + 1]), c[i + 1][j + 1]);
      const __m512d area = _mm512_max_pd(
          _mm512_min_pd(_mm512_mul_pd(unit, r2), _mm512_set1_pd(k.hi[j * 3 + i])), zero);
      p[k.piece[j * 3 + i]] = area;
      inner = _mm512_add_pd(inner, area);
    }
  p[static_cast<int>(Piece::kOutside)] =
      _mm512_max_pd(_mm512_min_pd(_mm512_sub_pd(disc, inner), disc), zero);
  StoreRows512(p, out);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// ---- AVX2 path: the same formulas 4 lanes at a time (libmvec's 4-lane AVX2 acos) -------------
#define QS_AVX2 __attribute__((target("avx2,fma"), always_inline)) inline

QS_AVX2 bool LineTerm256(__m256d w, __m256d& t, bool skip_clamped) {
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), w);
  const bool clamped = _mm256_movemask_pd(_mm256_cmp_pd(abs, one, _CMP_EQ_OQ)) == 0xF;
  if (skip_clamped && clamped) {
    t = _mm256_and_pd(_mm256_cmp_pd(w, _mm256_setzero_pd(), _CMP_LT_OQ), _mm256_set1_pd(kPi));
    return true;
  }
  const __m256d sq = _mm256_sqrt_pd(_mm256_mul_pd(_mm256_sub_pd(one, w), _mm256_add_pd(one, w)));
  t = _mm256_fnmadd_pd(w, sq, _ZGVdN4v_acos(w));
  return clamped;
}

QS_AVX2 __m256d CornerOut256(__m256d u, __m256d tu, __m256d v, __m256d tv) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d nu = _mm256_cmp_pd(u, zero, _CMP_LT_OQ), nv = _mm256_cmp_pd(v, zero, _CMP_LT_OQ);
  return _mm256_sub_pd(_mm256_add_pd(_mm256_and_pd(nu, tv), _mm256_and_pd(nv, tu)),
                       _mm256_and_pd(_mm256_and_pd(nu, nv), _mm256_set1_pd(kPi)));
}

QS_AVX2 __m256d Corner256(__m256d u, __m256d tu, __m256d v, __m256d tv) {
  const __m256d uv2 = _mm256_mul_pd(_mm256_add_pd(u, u), v);
  const __m256d in = _mm256_mul_pd(
      _mm256_set1_pd(0.5),
      _mm256_add_pd(_mm256_add_pd(tu, tv), _mm256_sub_pd(uv2, _mm256_set1_pd(0.5 * kPi))));
  const __m256d out = CornerOut256(u, tu, v, tv);
  const __m256d inside =
      _mm256_cmp_pd(_mm256_fmadd_pd(u, u, _mm256_mul_pd(v, v)), _mm256_set1_pd(1.0), _CMP_LT_OQ);
  return _mm256_blendv_pd(out, in, inside);
}

__attribute__((target("avx2,fma"))) void Half256(const BlockConsts& k, const double* cx,
                                                 const double* cy, double* out) {
  const __m256d x = _mm256_loadu_pd(cx), y = _mm256_loadu_pd(cy), inv = _mm256_set1_pd(k.inv_r);
  const __m256d lo = _mm256_set1_pd(-1.0), hi1 = _mm256_set1_pd(1.0);
  __m256d u[4], v[4], tu[4], tv[4];
  bool out_u[4], out_v[4];
  for (int l = 0; l < 4; ++l) {
    const __m256d line = _mm256_set1_pd(k.lines[l]);
    u[l] = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(line, x), inv), lo), hi1);
    out_u[l] = LineTerm256(u[l], tu[l], k.skip_clamped);
    v[l] = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(line, y), inv), lo), hi1);
    out_v[l] = LineTerm256(v[l], tv[l], k.skip_clamped);
  }
  __m256d c[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      c[i][j] = out_u[i] || out_v[j] ? CornerOut256(u[i], tu[i], v[j], tv[j])
                                     : Corner256(u[i], tu[i], v[j], tv[j]);
  const __m256d r2 = _mm256_set1_pd(k.r2), zero = _mm256_setzero_pd(),
                disc = _mm256_set1_pd(k.disc);
  alignas(32) double a[kNumPieces][4];
  __m256d inner = zero;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const __m256d unit = _mm256_add_pd(
          _mm256_sub_pd(_mm256_sub_pd(c[i][j], c[i + 1][j]), c[i][j + 1]), c[i + 1][j + 1]);
      const __m256d area = _mm256_max_pd(
          _mm256_min_pd(_mm256_mul_pd(unit, r2), _mm256_set1_pd(k.hi[j * 3 + i])), zero);
      _mm256_store_pd(a[k.piece[j * 3 + i]], area);
      inner = _mm256_add_pd(inner, area);
    }
  _mm256_store_pd(a[static_cast<int>(Piece::kOutside)],
                  _mm256_max_pd(_mm256_min_pd(_mm256_sub_pd(disc, inner), disc), zero));
  for (int lane = 0; lane < 4; ++lane)
    for (int q = 0; q < kNumPieces; ++q) out[lane * kNumPieces + q] = a[q][lane];
}

// Eight spots as two 4-lane halves (the block the driver pads to).
void Block256(const BlockConsts& k, const double* cx, const double* cy, double* out) {
  Half256(k, cx, cy, out);
  Half256(k, cx + 4, cy + 4, out + 4 * kNumPieces);
}

__attribute__((target("avx2,fma"))) bool Acos256ExactAtPlusMinusOne() {
  alignas(32) double v[4];
  _mm256_store_pd(v, _ZGVdN4v_acos(_mm256_set_pd(1, -1, 1, -1)));
  return ExactAtPlusMinusOne(v, 4);
}
const bool kSkipClamped512 = SupportedSimd() >= SimdLevel::kAvx512 && Acos512ExactAtPlusMinusOne();
const bool kSkipClamped256 = SupportedSimd() >= SimdLevel::kAvx2 && Acos256ExactAtPlusMinusOne();

using BlockFn = void (*)(const BlockConsts&, const double*, const double*, double*);

void RunBlocks(BlockFn block, const BlockConsts& k, size_t n, const double* cx, const double* cy,
               double* out) {
  size_t s = 0;
  for (; s + L <= n; s += L) block(k, cx + s, cy + s, out + s * kNumPieces);
  if (s < n) {  // pad the last block: every spot goes through the same full-width code
    double px[L], py[L], po[L * kNumPieces];
    for (int lane = 0; lane < L; ++lane) {
      px[lane] = s + lane < n ? cx[s + lane] : cx[s];
      py[lane] = s + lane < n ? cy[s + lane] : cy[s];
    }
    block(k, px, py, po);
    std::copy(po, po + (n - s) * kNumPieces, out + s * kNumPieces);
  }
}

}  // namespace

void DiscPiecesBatch(size_t n, const double* cx, const double* cy, double r,
                     const DetectorLayout& layout, double* out) {
  DiscPiecesBatchAt(ActiveSimd(), n, cx, cy, r, layout, out);
}

void DiscPiecesBatchAt(SimdLevel level, size_t n, const double* cx, const double* cy, double r,
                       const DetectorLayout& layout, double* out) {
  level = std::min(level, SupportedSimd());
  const bool avx512 = level == SimdLevel::kAvx512;
  if (level == SimdLevel::kBaseline) {
    DiscPiecesBatchPortable(n, cx, cy, r, layout, out);
    return;
  }
  if (!(r > 0)) {
    std::fill(out, out + n * kNumPieces, 0.0);
    return;
  }
  BlockConsts k;
  k.skip_clamped = avx512 ? kSkipClamped512 : kSkipClamped256;
  const auto lines = layout.Lines();
  k.disc = DiscArea(r);
  for (int l = 0; l < 4; ++l) k.lines[l] = lines[l];
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      k.hi[j * 3 + i] = std::min(k.disc, (lines[i + 1] - lines[i]) * (lines[j + 1] - lines[j]));
      k.piece[j * 3 + i] = static_cast<int>(DetectorLayout::CellPiece(i, j));
    }
  k.inv_r = 1.0 / r;
  k.r2 = r * r;
  RunBlocks(avx512 ? Block512 : Block256, k, n, cx, cy, out);
}

void DiscPiecesBatchPortable(size_t n, const double* cx, const double* cy, double r,
                             const DetectorLayout& layout, double* out) {
  for (size_t k = 0; k < n; ++k) {
    const SpotPieces p = DiscPieces(cx[k], cy[k], r, layout);
    std::copy(p.area_mm2.begin(), p.area_mm2.end(), out + k * kNumPieces);
  }
}

}  // namespace quadsun
