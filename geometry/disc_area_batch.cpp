#include "geometry/disc_area_batch.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "geometry/disc_area.h"

// glibc libmvec's 8-lane AVX-512 acos (<= 4 ulp), GLIBC_2.35+.
extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_acos(__m512d);

namespace quadsun {
namespace {

constexpr int L = kBatchLanes;
constexpr double kPi = std::numbers::pi;

struct BlockConsts {
  double lines[4];
  double hi[9];  // min(pi r^2, cell area), index j * 3 + i
  int piece[9];  // Piece of cell (i, j)
  double inv_r, r2, disc;
};

// ---- AVX-512 path -------------------------------------------------------------------------------
#define QS_AVX512 __attribute__((target("avx512f,avx512dq"), always_inline)) inline

QS_AVX512 __m512d LineTerm512(__m512d w, __m512d& t) {
  const __m512d one = _mm512_set1_pd(1.0);
  const __m512d sq = _mm512_sqrt_pd(_mm512_mul_pd(_mm512_sub_pd(one, w), _mm512_add_pd(one, w)));
  t = _mm512_fnmadd_pd(w, sq, _ZGVeN8v_acos(w));  // T(w) = acos w - w sqrt(1 - w^2)
  return w;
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

__attribute__((target("avx512f,avx512dq"))) void Block512(const BlockConsts& k, const double* cx,
                                                          const double* cy, double* out) {
  const __m512d x = _mm512_loadu_pd(cx), y = _mm512_loadu_pd(cy), inv = _mm512_set1_pd(k.inv_r);
  const __m512d lo = _mm512_set1_pd(-1.0), hi1 = _mm512_set1_pd(1.0);
  __m512d u[4], v[4], tu[4], tv[4];
  for (int l = 0; l < 4; ++l) {
    const __m512d line = _mm512_set1_pd(k.lines[l]);
    u[l] = LineTerm512(
        _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(line, x), inv), lo), hi1), tu[l]);
    v[l] = LineTerm512(
        _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(line, y), inv), lo), hi1), tv[l]);
  }
  __m512d c[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) c[i][j] = Corner512(u[i], tu[i], v[j], tv[j]);
  alignas(64) double a[10][L];
  const __m512d r2 = _mm512_set1_pd(k.r2), zero = _mm512_setzero_pd(),
                disc = _mm512_set1_pd(k.disc);
  __m512d inner = zero;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const __m512d unit = _mm512_add_pd(
          _mm512_sub_pd(_mm512_sub_pd(c[i][j], c[i + 1][j]), c[i][j + 1]), c[i + 1][j + 1]);
      const __m512d area = _mm512_max_pd(
          _mm512_min_pd(_mm512_mul_pd(unit, r2), _mm512_set1_pd(k.hi[j * 3 + i])), zero);
      _mm512_store_pd(a[j * 3 + i], area);
      inner = _mm512_add_pd(inner, area);
    }
  _mm512_store_pd(a[9], _mm512_max_pd(_mm512_min_pd(_mm512_sub_pd(disc, inner), disc), zero));
  for (int lane = 0; lane < L; ++lane) {
    for (int q = 0; q < 9; ++q) out[lane * kNumPieces + k.piece[q]] = a[q][lane];
    out[lane * kNumPieces + static_cast<int>(Piece::kOutside)] = a[9][lane];
  }
}

const bool kHasAvx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");

}  // namespace

void DiscPiecesBatch(size_t n, const double* cx, const double* cy, double r,
                     const DetectorLayout& layout, double* out) {
  if (!kHasAvx512) {
    DiscPiecesBatchPortable(n, cx, cy, r, layout, out);
    return;
  }
  if (!(r > 0)) {
    std::fill(out, out + n * kNumPieces, 0.0);
    return;
  }
  BlockConsts k;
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
  size_t s = 0;
  for (; s + L <= n; s += L) Block512(k, cx + s, cy + s, out + s * kNumPieces);
  if (s < n) {  // pad the last block: every spot goes through the same full-width code
    double px[L], py[L], po[L * kNumPieces];
    for (int lane = 0; lane < L; ++lane) {
      px[lane] = s + lane < n ? cx[s + lane] : cx[s];
      py[lane] = s + lane < n ? cy[s + lane] : cy[s];
    }
    Block512(k, px, py, po);
    std::copy(po, po + (n - s) * kNumPieces, out + s * kNumPieces);
  }
}

void DiscPiecesBatchPortable(size_t n, const double* cx, const double* cy, double r,
                             const DetectorLayout& layout, double* out) {
  for (size_t k = 0; k < n; ++k) {
    const SpotPieces p = DiscPieces(cx[k], cy[k], r, layout);
    std::copy(p.area_mm2.begin(), p.area_mm2.end(), out + k * kNumPieces);
  }
}

}  // namespace quadsun
