// The band scatter's AVX2 kernel (band_scatter.h): the baseline kernel's
// operations eight lanes wide, for CPUs that have AVX2 (band_scatter.cpp
// checks once, at run time; the build targets baseline x86-64). The avx2
// target does not enable FMA, so every lane does the scalar code's IEEE
// operations in its order and the kernels give the same bits
// (tests/mesh_band_test.cpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "band_scatter.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>

// Every function from here on is compiled for AVX2; the standard headers and
// band_scatter.h above are not, so no inline function they define gets an
// AVX2 copy that another file could end up calling.
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC target("avx2")
#endif

#include "band_scatter_lanes.h"

namespace vs::mesh_detail {

namespace {

struct F8v {
  __m256 v;
  F8v() : v(_mm256_setzero_ps()) {}
  F8v(__m256 x) : v(x) {}             // NOLINT: the lanes' natural conversion
  F8v(F x) : v(_mm256_set1_ps(x)) {}  // NOLINT
};
inline F8v operator+(F8v a, F8v b) { return _mm256_add_ps(a.v, b.v); }
inline F8v operator-(F8v a, F8v b) { return _mm256_sub_ps(a.v, b.v); }
inline F8v operator*(F8v a, F8v b) { return _mm256_mul_ps(a.v, b.v); }
inline F8v operator/(F8v a, F8v b) { return _mm256_div_ps(a.v, b.v); }

// The Sse traits eight wide: vminps / vmaxps take their operands as minps /
// maxps do, and the comparisons are the same predicates (ordered, but for
// "not greater or equal", which is true for NaN as !(a >= b) is).
struct Avx8 {
  using V = F8v;
  using M = __m256;
  static V splat(F x) { return x; }
  static V min(V a, V b) { return _mm256_min_ps(b.v, a.v); }
  static V max(V a, V b) { return _mm256_max_ps(b.v, a.v); }
  static V clamp01(V a) {
    return _mm256_max_ps(_mm256_setzero_ps(), _mm256_min_ps(_mm256_set1_ps(1.0f), a.v));
  }
  static V sqrt(V a) { return _mm256_sqrt_ps(a.v); }
  static V abs(V a) {
    return _mm256_and_ps(a.v, _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff)));
  }
  static M gt(V a, V b) { return _mm256_cmp_ps(a.v, b.v, _CMP_GT_OS); }
  static M notGe(V a, V b) { return _mm256_cmp_ps(a.v, b.v, _CMP_NGE_US); }
  static M both(M a, M b) { return _mm256_and_ps(a, b); }
  static V select(M m, V a, V b) { return _mm256_blendv_ps(b.v, a.v, m); }
};

// The triangle's terms, broadcast once per slice; the row's, once per row.
struct VoxelTerms8 {
  __m256 n0, m[3], e[3], il[3], ee[3], s[3];
  explicit VoxelTerms8(const TriangleSetup& S) : n0(_mm256_set1_ps(S.n[0])) {
    for (int q = 0; q < 3; ++q) {
      m[q] = _mm256_set1_ps(S.m[q][0]);
      e[q] = _mm256_set1_ps(S.e[q][0]);
      il[q] = _mm256_set1_ps(S.il[q]);
      ee[q] = _mm256_set1_ps(S.ee[q]);
      s[q] = _mm256_set1_ps(S.v[q][0]);
    }
  }
};
struct RowVectors8 {
  __m256 s0, in0[3], g0[3], h0[3];
};

// One group of voxels (x: their coordinates) as scanRowSse's loop body does
// it: __m256 for eight, __m128 (the low halves of the terms) for four.
// Functions, not lambdas: a captureless lambda taking vectors by value would
// have a function-pointer conversion with the baseline ABI.
inline __m256 lowOr(__m256 v, __m256) { return v; }
inline __m128 lowOr(__m256 v, __m128) { return _mm256_castps256_ps128(v); }

inline __m256 add(__m256 a, __m256 b) { return _mm256_add_ps(a, b); }
inline __m256 sub(__m256 a, __m256 b) { return _mm256_sub_ps(a, b); }
inline __m256 mul(__m256 a, __m256 b) { return _mm256_mul_ps(a, b); }
inline __m256 minOf(__m256 a, __m256 b) { return _mm256_min_ps(a, b); }
inline __m256 maxOf(__m256 a, __m256 b) { return _mm256_max_ps(a, b); }
inline __m256 splat8(float a) { return _mm256_set1_ps(a); }
inline __m128 add(__m128 a, __m128 b) { return _mm_add_ps(a, b); }
inline __m128 sub(__m128 a, __m128 b) { return _mm_sub_ps(a, b); }
inline __m128 mul(__m128 a, __m128 b) { return _mm_mul_ps(a, b); }
inline __m128 minOf(__m128 a, __m128 b) { return _mm_min_ps(a, b); }
inline __m128 maxOf(__m128 a, __m128 b) { return _mm_max_ps(a, b); }

// Squared distance to edge q's segment (the seg() of the scalar loop).
template <class V>
inline V segment(const VoxelTerms8& K, const RowVectors8& R, int q, V x, V zero, V one, V two) {
  const V we = add(mul(lowOr(K.e[q], x), x), lowOr(R.g0[q], x));
  V tt = mul(we, lowOr(K.il[q], x));
  tt = minOf(maxOf(tt, zero), one);
  const V wx = sub(x, lowOr(K.s[q], x));
  return sub(add(mul(wx, wx), lowOr(R.h0[q], x)),
             mul(tt, sub(mul(two, we), mul(tt, lowOr(K.ee[q], x)))));
}

// The voxels i0..i1 of a row, eight at a time, then four; returns the first
// voxel left for the scalar loop.
std::int64_t scanRowAvx(const VoxelTerms8& K, const RowVectors8& R, int t, std::int64_t i0,
                        std::int64_t i1, std::int64_t X0, F sx, float* rowD, int* rowT) {
  std::int64_t i = i0;
  {
    const __m256 vsx = _mm256_set1_ps(sx), zero = _mm256_setzero_ps(), one = splat8(1.0f),
                 two = splat8(2.0f);
    const __m256i vt = _mm256_set1_epi32(t), step = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    for (; i + 7 <= i1; i += 8) {
      const __m256 x =
          _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(int(i)), step)), vsx);
      const __m256 sd = add(mul(K.n0, x), R.s0);
      const __m256 in = minOf(minOf(add(mul(K.m[0], x), R.in0[0]), add(mul(K.m[1], x), R.in0[1])),
                              add(mul(K.m[2], x), R.in0[2]));
      const __m256 best =
          minOf(minOf(segment(K, R, 0, x, zero, one, two), segment(K, R, 1, x, zero, one, two)),
                segment(K, R, 2, x, zero, one, two));
      const __m256 dd = _mm256_blendv_ps(best, mul(sd, sd), _mm256_cmp_ps(in, zero, _CMP_GE_OS));
      const __m256 old = _mm256_loadu_ps(rowD + (i - X0));
      const __m256 closer = _mm256_cmp_ps(dd, old, _CMP_LT_OS);
      _mm256_storeu_ps(rowD + (i - X0), _mm256_blendv_ps(old, dd, closer));
      const __m256i oldT = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rowT + (i - X0)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(rowT + (i - X0)),
                          _mm256_blendv_epi8(oldT, vt, _mm256_castps_si256(closer)));
    }
  }
  if (i + 3 <= i1) {
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), two = _mm_set1_ps(2.0f);
    const __m128 x = _mm_mul_ps(
        _mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(int(i)), _mm_setr_epi32(0, 1, 2, 3))),
        _mm_set1_ps(sx));
    auto low = [](__m256 v) { return _mm256_castps256_ps128(v); };
    const __m128 sd = add(mul(low(K.n0), x), low(R.s0));
    const __m128 in = minOf(
        minOf(add(mul(low(K.m[0]), x), low(R.in0[0])), add(mul(low(K.m[1]), x), low(R.in0[1]))),
        add(mul(low(K.m[2]), x), low(R.in0[2])));
    const __m128 best =
        minOf(minOf(segment(K, R, 0, x, zero, one, two), segment(K, R, 1, x, zero, one, two)),
              segment(K, R, 2, x, zero, one, two));
    const __m128 dd = _mm_blendv_ps(best, mul(sd, sd), _mm_cmpge_ps(in, zero));
    const __m128 old = _mm_loadu_ps(rowD + (i - X0));
    const __m128 closer = _mm_cmplt_ps(dd, old);
    _mm_storeu_ps(rowD + (i - X0), _mm_blendv_ps(old, dd, closer));
    const __m128i oldT = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rowT + (i - X0)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(rowT + (i - X0)),
                     _mm_blendv_epi8(oldT, _mm_set1_epi32(t), _mm_castps_si128(closer)));
    i += 4;
  }
  return i;
}

}  // namespace

bool scatterTriangleAvx2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf) {
  static const bool available = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  if (!available) return false;
  if (S.skip) return true;
  const std::int64_t X0 = P.reach.lo[0];
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  const VoxelTerms8 K(S);
  // Eight rows at a time: the lanes are rows j .. j + 7.
  for (std::int64_t j = S.j0; j <= S.j1; j += 8) {
    alignas(32) F ys[8], qlo[8], qhi[8], s0[8], in0[3][8], g0[3][8], h0[3][8];
    alignas(32) std::int32_t lo[8], hi[8];
    for (int l = 0; l < 8; ++l) ys[l] = F(j + l) * sy;
    const RowTerms<Avx8> r = rowTerms<Avx8>(S, F8v(_mm256_load_ps(ys)), z, rb, sx);
    int reached = _mm256_movemask_ps(r.reached);
    if (S.j1 - j < 7) reached &= (1 << (S.j1 - j + 1)) - 1;
    if (reached == 0) continue;
    _mm256_store_ps(qlo, r.qlo.v);
    _mm256_store_ps(qhi, r.qhi.v);
    _mm256_store_ps(s0, r.s0.v);
    for (int q = 0; q < 3; ++q) {
      _mm256_store_ps(in0[q], r.in0[q].v);
      _mm256_store_ps(g0[q], r.g0[q].v);
      _mm256_store_ps(h0[q], r.h0[q].v);
    }
    // Ceiling and floor as ceilIndexOf / floorIndexOf take them; a lane of
    // 1e9 or more (or NaN) takes the scalar path.
    const __m256 limit = _mm256_set1_ps(1e9f);
    const int moderate =
        _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(Avx8::abs(r.qlo).v, limit, _CMP_LT_OS),
                                         _mm256_cmp_ps(Avx8::abs(r.qhi).v, limit, _CMP_LT_OS)));
    const __m256i tl = _mm256_cvttps_epi32(r.qlo.v), th = _mm256_cvttps_epi32(r.qhi.v);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lo),
                       _mm256_sub_epi32(tl, _mm256_castps_si256(_mm256_cmp_ps(
                                                _mm256_cvtepi32_ps(tl), r.qlo.v, _CMP_LT_OS))));
    _mm256_store_si256(reinterpret_cast<__m256i*>(hi),
                       _mm256_add_epi32(th, _mm256_castps_si256(_mm256_cmp_ps(
                                                _mm256_cvtepi32_ps(th), r.qhi.v, _CMP_GT_OS))));
    for (int l = 0; l < 8; ++l) {
      if (!(reached >> l & 1)) continue;
      const bool fast = moderate >> l & 1;
      visitRow(P, buf, j + l, fast ? lo[l] : ceilIndexOf(qlo[l]),
               fast ? hi[l] : floorIndexOf(qhi[l]),
               [&](std::int64_t i0, std::int64_t i1, float* rowD, int* rowT) {
                 RowVectors8 R;
                 R.s0 = _mm256_broadcast_ss(&s0[l]);
                 for (int q = 0; q < 3; ++q) {
                   R.in0[q] = _mm256_broadcast_ss(&in0[q][l]);
                   R.g0[q] = _mm256_broadcast_ss(&g0[q][l]);
                   R.h0[q] = _mm256_broadcast_ss(&h0[q][l]);
                 }
                 const std::int64_t i = scanRowAvx(K, R, t, i0, i1, X0, sx, rowD, rowT);
                 if (i > i1) return;
                 const RowConstants c{s0[l],
                                      {in0[0][l], in0[1][l], in0[2][l]},
                                      {g0[0][l], g0[1][l], g0[2][l]},
                                      {h0[0][l], h0[1][l], h0[2][l]}};
                 scanRowScalar(S, c, t, i, i1, X0, sx, rowD, rowT);
               });
    }
  }
  return true;
}

}  // namespace vs::mesh_detail

#if defined(__clang__)
#pragma clang attribute pop
#endif

#else

namespace vs::mesh_detail {
bool scatterTriangleAvx2(const BandPass&, const TriangleSetup&, int, std::int64_t, SliceBuffers&) {
  return false;
}
}  // namespace vs::mesh_detail

#endif
