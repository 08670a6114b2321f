#include "band_scatter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "band_scatter_lanes.h"

namespace vs::mesh_detail {

namespace {

#if defined(__SSE2__)
// The same operations, four voxels at a time (GCC does not vectorize the
// loop by itself, and a loop it vectorizes pays more per call than a row of a
// few voxels takes); SSE2 is part of x86-64. Without FMA contraction
// (-std=c++20 implies -ffp-contract=off) lanes equal the scalar code. The
// triangle's terms are broadcast once per slice (VoxelTerms), the row's once
// per row (RowVectors), not per group of voxels.
struct VoxelTerms {
  __m128 n0, m[3], e[3], il[3], ee[3], s[3];
  explicit VoxelTerms(const TriangleSetup& S) : n0(_mm_set1_ps(S.n[0])) {
    for (int q = 0; q < 3; ++q) {
      m[q] = _mm_set1_ps(S.m[q][0]);
      e[q] = _mm_set1_ps(S.e[q][0]);
      il[q] = _mm_set1_ps(S.il[q]);
      ee[q] = _mm_set1_ps(S.ee[q]);
      s[q] = _mm_set1_ps(S.v[q][0]);
    }
  }
};
struct RowVectors {
  __m128 s0, in0[3], g0[3], h0[3];
};

// Returns the first voxel left for the scalar loop.
std::int64_t scanRowSse(const VoxelTerms& K, const RowVectors& R, int t, std::int64_t i0,
                        std::int64_t i1, std::int64_t X0, F sx, float* rowD, int* rowT) {
  const __m128 vsx = _mm_set1_ps(sx), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f),
               two = _mm_set1_ps(2.0f);
  const __m128i vt = _mm_set1_epi32(t), step = _mm_setr_epi32(0, 1, 2, 3);
  auto seg = [&](int q, __m128 x) {
    const __m128 we = _mm_add_ps(_mm_mul_ps(K.e[q], x), R.g0[q]);
    __m128 tt = _mm_mul_ps(we, K.il[q]);
    tt = _mm_min_ps(_mm_max_ps(tt, zero), one);
    const __m128 wx = _mm_sub_ps(x, K.s[q]);
    return _mm_sub_ps(_mm_add_ps(_mm_mul_ps(wx, wx), R.h0[q]),
                      _mm_mul_ps(tt, _mm_sub_ps(_mm_mul_ps(two, we), _mm_mul_ps(tt, K.ee[q]))));
  };
  auto affine = [](__m128 x, __m128 a1, __m128 b1) { return _mm_add_ps(_mm_mul_ps(a1, x), b1); };
  std::int64_t i = i0;
  for (; i + 3 <= i1; i += 4) {
    const __m128 x = _mm_mul_ps(_mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(int(i)), step)), vsx);
    const __m128 sd = affine(x, K.n0, R.s0);
    const __m128 in =
        _mm_min_ps(_mm_min_ps(affine(x, K.m[0], R.in0[0]), affine(x, K.m[1], R.in0[1])),
                   affine(x, K.m[2], R.in0[2]));
    const __m128 best = _mm_min_ps(_mm_min_ps(seg(0, x), seg(1, x)), seg(2, x));
    const __m128 inside = _mm_cmpge_ps(in, zero);
    const __m128 dd =
        _mm_or_ps(_mm_and_ps(inside, _mm_mul_ps(sd, sd)), _mm_andnot_ps(inside, best));
    const __m128 old = _mm_loadu_ps(rowD + (i - X0));
    const __m128 closer = _mm_cmplt_ps(dd, old);
    _mm_storeu_ps(rowD + (i - X0), _mm_or_ps(_mm_and_ps(closer, dd), _mm_andnot_ps(closer, old)));
    const __m128i oldT = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rowT + (i - X0)));
    const __m128i mask = _mm_castps_si128(closer);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(rowT + (i - X0)),
                     _mm_or_si128(_mm_and_si128(mask, vt), _mm_andnot_si128(mask, oldT)));
  }
  return i;
}

// Lane L of every row vector, broadcast.
template <int L>
RowVectors laneOf(const RowTerms<Sse8>& r) {
  auto b = [](const F8& v) {
    const __m128 h = L < 4 ? v.lo.v : v.hi.v;
    return _mm_shuffle_ps(h, h, _MM_SHUFFLE(L % 4, L % 4, L % 4, L % 4));
  };
  RowVectors out;
  out.s0 = b(r.s0);
  for (int q = 0; q < 3; ++q)
    out.in0[q] = b(r.in0[q]), out.g0[q] = b(r.g0[q]), out.h0[q] = b(r.h0[q]);
  return out;
}
#endif

}  // namespace

TriangleSetup setupTriangle(const BandPass& P, const glm::vec3& A, const glm::vec3& B,
                            const glm::vec3& C) {
  TriangleSetup S{};
  const F rb = P.rb, sy = F(P.scale.y);
  const F a[3] = {F(A.x), F(A.y), F(A.z)}, b[3] = {F(B.x), F(B.y), F(B.z)},
          c[3] = {F(C.x), F(C.y), F(C.z)};
  for (int d = 0; d < 3; ++d) {
    S.v[0][d] = a[d], S.v[1][d] = b[d], S.v[2][d] = c[d];
    S.e[0][d] = b[d] - a[d], S.e[1][d] = c[d] - b[d], S.e[2][d] = a[d] - c[d];
  }
  const auto& e = S.e;
  // Normal N = e0 x (c - a) = -(e0 x e2).
  const F N[3] = {-(e[0][1] * e[2][2] - e[0][2] * e[2][1]),
                  -(e[0][2] * e[2][0] - e[0][0] * e[2][2]),
                  -(e[0][0] * e[2][1] - e[0][1] * e[2][0])};
  const F nlen = std::sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
  S.skip = !(nlen > 0.0f);
  if (S.skip) return S;
  for (int d = 0; d < 3; ++d) S.n[d] = N[d] / nlen;
  for (int q = 0; q < 3; ++q) {
    // Inward edge normal N x e_q.
    S.m[q][0] = N[1] * e[q][2] - N[2] * e[q][1];
    S.m[q][1] = N[2] * e[q][0] - N[0] * e[q][2];
    S.m[q][2] = N[0] * e[q][1] - N[1] * e[q][0];
    S.ee[q] = e[q][0] * e[q][0] + e[q][1] * e[q][1] + e[q][2] * e[q][2];
    S.il[q] = 1.0f / S.ee[q];
  }
  const F ylo = std::min({a[1], b[1], c[1]}) - rb, yhi = std::max({a[1], b[1], c[1]}) + rb;
  S.xlo0 = std::min({a[0], b[0], c[0]}) - rb;
  S.xhi0 = std::max({a[0], b[0], c[0]}) + rb;
  S.txlo = std::min({a[0], b[0], c[0]});
  S.txhi = std::max({a[0], b[0], c[0]});
  S.j0 = std::max<std::int64_t>(P.reach.lo[1], ceilIndex(ylo / sy));
  S.j1 = std::min<std::int64_t>(P.reach.hi[1] - 1, floorIndex(yhi / sy));
  S.area2 = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
  return S;
}

namespace {

// kVector: rows eight at a time and voxels four at a time (SSE2); else one
// by one, the reference the vector path equals.
template <bool kVector>
void scatterRows(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                 SliceBuffers& buf) {
  const std::int64_t X0 = P.reach.lo[0];
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  auto row = [&](std::int64_t j, std::int64_t lo, std::int64_t hi, auto&& scan) {
    visitRow(P, buf, j, lo, hi, scan);
  };
  std::int64_t j = S.j0;
#if defined(__SSE2__)
  if constexpr (kVector) {
    // Eight rows at a time: the lanes are rows j .. j + 7.
    const VoxelTerms K(S);
    for (; j <= S.j1; j += 8) {
      alignas(16) F ys[8], qlo[8], qhi[8];
      for (int l = 0; l < 8; ++l) ys[l] = F(j + l) * sy;
      const RowTerms<Sse8> r =
          rowTerms<Sse8>(S, F8(_mm_load_ps(ys), _mm_load_ps(ys + 4)), z, rb, sx);
      int reached = _mm_movemask_ps(r.reached.lo) | _mm_movemask_ps(r.reached.hi) << 4;
      if (S.j1 - j < 7) reached &= (1 << (S.j1 - j + 1)) - 1;
      if (reached == 0) continue;
      // Ceiling and floor as ceilIndexOf / floorIndexOf take them, four
      // lanes at a time; a lane of 1e9 or more (or NaN) takes the scalar path.
      alignas(16) std::int32_t lo[8], hi[8];
      int moderate = 0;
      for (int h = 0; h < 2; ++h) {
        const __m128 ql = h == 0 ? r.qlo.lo.v : r.qlo.hi.v, qh = h == 0 ? r.qhi.lo.v : r.qhi.hi.v;
        _mm_store_ps(qlo + 4 * h, ql);
        _mm_store_ps(qhi + 4 * h, qh);
        const __m128 limit = _mm_set1_ps(1e9f);
        moderate |= _mm_movemask_ps(_mm_and_ps(_mm_cmplt_ps(Sse::abs(ql).v, limit),
                                               _mm_cmplt_ps(Sse::abs(qh).v, limit)))
                    << (4 * h);
        const __m128i tl = _mm_cvttps_epi32(ql), th = _mm_cvttps_epi32(qh);
        // Truncation, then one step: up where it fell below, down where above.
        _mm_store_si128(reinterpret_cast<__m128i*>(lo + 4 * h),
                        _mm_sub_epi32(tl, _mm_castps_si128(_mm_cmplt_ps(_mm_cvtepi32_ps(tl), ql))));
        _mm_store_si128(reinterpret_cast<__m128i*>(hi + 4 * h),
                        _mm_add_epi32(th, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(th), qh))));
      }
      auto lane = [&]<int L>() {
        if (!(reached >> L & 1)) return;
        const bool fast = moderate >> L & 1;
        row(j + L, fast ? lo[L] : ceilIndexOf(qlo[L]), fast ? hi[L] : floorIndexOf(qhi[L]),
            [&](std::int64_t i0, std::int64_t i1, float* rowD, int* rowT) {
              const RowVectors R = laneOf<L>(r);
              const std::int64_t i = scanRowSse(K, R, t, i0, i1, X0, sx, rowD, rowT);
              if (i > i1) return;
              const RowConstants c{
                  _mm_cvtss_f32(R.s0),
                  {_mm_cvtss_f32(R.in0[0]), _mm_cvtss_f32(R.in0[1]), _mm_cvtss_f32(R.in0[2])},
                  {_mm_cvtss_f32(R.g0[0]), _mm_cvtss_f32(R.g0[1]), _mm_cvtss_f32(R.g0[2])},
                  {_mm_cvtss_f32(R.h0[0]), _mm_cvtss_f32(R.h0[1]), _mm_cvtss_f32(R.h0[2])}};
              scanRowScalar(S, c, t, i, i1, X0, sx, rowD, rowT);
            });
      };
      lane.template operator()<0>();
      lane.template operator()<1>();
      lane.template operator()<2>();
      lane.template operator()<3>();
      lane.template operator()<4>();
      lane.template operator()<5>();
      lane.template operator()<6>();
      lane.template operator()<7>();
    }
  }
#endif
  for (; j <= S.j1; ++j) {
    const F y = F(j) * sy;
    const RowTerms<Scalar> r = rowTerms<Scalar>(S, y, z, rb, sx);
    if (!r.reached) continue;
    const RowConstants c{r.s0,
                         {r.in0[0], r.in0[1], r.in0[2]},
                         {r.g0[0], r.g0[1], r.g0[2]},
                         {r.h0[0], r.h0[1], r.h0[2]}};
    row(j, ceilIndexOf(r.qlo), floorIndexOf(r.qhi),
        [&](std::int64_t i0, std::int64_t i1, float* rowD, int* rowT) {
          scanRowScalar(S, c, t, i0, i1, X0, sx, rowD, rowT);
        });
  }
}

}  // namespace

void scatterTriangle(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                     SliceBuffers& buf) {
  if (!scatterTriangleAvx2(P, S, t, k, buf)) scatterTriangleSse2(P, S, t, k, buf);
}

void scatterTriangleSse2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf) {
  if (!S.skip) scatterRows<true>(P, S, t, k, buf);
}

void scatterTriangleOneByOne(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                             SliceBuffers& buf) {
  if (!S.skip) scatterRows<false>(P, S, t, k, buf);
}

}  // namespace vs::mesh_detail
