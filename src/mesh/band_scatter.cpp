#include "band_scatter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs::mesh_detail {

namespace {

using F = float;

// The same for a float, without the round trip through double where the
// value is moderate: truncation, then one step (a float of magnitude 2^24 or
// more is an integer, below that the truncated integer is a float exactly).
std::int64_t floorIndexOf(F v) {
  if (!(std::abs(v) < 1e9f)) return floorIndex(double(v));
  const auto i = static_cast<std::int64_t>(v);
  return F(i) > v ? i - 1 : i;
}
std::int64_t ceilIndexOf(F v) {
  if (!(std::abs(v) < 1e9f)) return ceilIndex(double(v));
  const auto i = static_cast<std::int64_t>(v);
  return F(i) < v ? i + 1 : i;
}

// The row setup is written once, for a lane type V: F (one row) or F4 (four
// rows in SSE lanes). The helpers keep std::min / std::max / std::clamp's
// operand order, so that equal values and signed zeros come out the same in
// both.
struct Scalar {
  using V = F;
  using M = bool;
  static V splat(F x) { return x; }
  static V min(V a, V b) { return std::min(a, b); }
  static V max(V a, V b) { return std::max(a, b); }
  static V clamp01(V a) { return std::clamp(a, 0.0f, 1.0f); }
  static V sqrt(V a) { return std::sqrt(a); }
  static V abs(V a) { return std::abs(a); }
  static M gt(V a, V b) { return a > b; }
  static M notGe(V a, V b) { return !(a >= b); }
  static M both(M a, M b) { return a && b; }
  static V select(M m, V a, V b) { return m ? a : b; }
};

#if defined(__SSE2__)
struct F4 {
  __m128 v;
  F4() : v(_mm_setzero_ps()) {}
  F4(__m128 x) : v(x) {}          // NOLINT: the lanes' natural conversion
  F4(F x) : v(_mm_set1_ps(x)) {}  // NOLINT
};
inline F4 operator+(F4 a, F4 b) { return _mm_add_ps(a.v, b.v); }
inline F4 operator-(F4 a, F4 b) { return _mm_sub_ps(a.v, b.v); }
inline F4 operator*(F4 a, F4 b) { return _mm_mul_ps(a.v, b.v); }
inline F4 operator/(F4 a, F4 b) { return _mm_div_ps(a.v, b.v); }

struct Sse {
  using V = F4;
  using M = __m128;
  static V splat(F x) { return x; }
  // minps(x, y) is x < y ? x : y, so std::min(a, b) = b < a ? b : a is minps(b, a).
  static V min(V a, V b) { return _mm_min_ps(b.v, a.v); }
  // maxps(x, y) is x > y ? x : y, so std::max(a, b) = a < b ? b : a is maxps(b, a).
  static V max(V a, V b) { return _mm_max_ps(b.v, a.v); }
  // std::clamp(a, 0, 1) = a < 0 ? 0 : (1 < a ? 1 : a): the inner choice is
  // minps(1, a); it is below 0 exactly when a is.
  static V clamp01(V a) { return _mm_max_ps(_mm_setzero_ps(), _mm_min_ps(_mm_set1_ps(1.0f), a.v)); }
  static V sqrt(V a) { return _mm_sqrt_ps(a.v); }
  static V abs(V a) { return _mm_and_ps(a.v, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))); }
  static M gt(V a, V b) { return _mm_cmpgt_ps(a.v, b.v); }
  static M notGe(V a, V b) { return _mm_cmpnge_ps(a.v, b.v); }
  static M both(M a, M b) { return _mm_and_ps(a, b); }
  static V select(M m, V a, V b) { return _mm_or_ps(_mm_and_ps(m, a.v), _mm_andnot_ps(m, b.v)); }
};

// Eight rows as two SSE halves in lockstep: the row setup is a chain of
// divisions and a square root, and two independent chains hide each other's
// latency (a triangle a few voxels across reaches about seven rows).
struct F8 {
  F4 lo, hi;
  F8() = default;
  F8(F4 a, F4 b) : lo(a), hi(b) {}
  F8(F x) : lo(x), hi(x) {}  // NOLINT
};
inline F8 operator+(F8 a, F8 b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline F8 operator-(F8 a, F8 b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline F8 operator*(F8 a, F8 b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline F8 operator/(F8 a, F8 b) { return {a.lo / b.lo, a.hi / b.hi}; }
struct M8 {
  __m128 lo, hi;
};

struct Sse8 {
  using V = F8;
  using M = M8;
  static V splat(F x) { return x; }
  static V min(V a, V b) { return {Sse::min(a.lo, b.lo), Sse::min(a.hi, b.hi)}; }
  static V max(V a, V b) { return {Sse::max(a.lo, b.lo), Sse::max(a.hi, b.hi)}; }
  static V clamp01(V a) { return {Sse::clamp01(a.lo), Sse::clamp01(a.hi)}; }
  static V sqrt(V a) { return {Sse::sqrt(a.lo), Sse::sqrt(a.hi)}; }
  static V abs(V a) { return {Sse::abs(a.lo), Sse::abs(a.hi)}; }
  static M gt(V a, V b) { return {Sse::gt(a.lo, b.lo), Sse::gt(a.hi, b.hi)}; }
  static M notGe(V a, V b) { return {Sse::notGe(a.lo, b.lo), Sse::notGe(a.hi, b.hi)}; }
  static M both(M a, M b) { return {Sse::both(a.lo, b.lo), Sse::both(a.hi, b.hi)}; }
  static V select(M m, V a, V b) {
    return {Sse::select(m.lo, a.lo, b.lo), Sse::select(m.hi, a.hi, b.hi)};
  }
};
#endif

// One row's (or four rows') terms: whether it is within reach, its x range
// in grid units (to round to voxels), and the per-edge constants of the voxel
// loop.
template <class L>
struct RowTerms {
  typename L::M reached;
  typename L::V qlo, qhi;  // x range / sx
  typename L::V s0;        // n . (p - a) at x = 0
  typename L::V in0[3], g0[3], h0[3];
};

template <class L>
RowTerms<L> rowTerms(const TriangleSetup& S, typename L::V y, F z, F rb, F sx) {
  using V = typename L::V;
  RowTerms<L> r;
  const F rb2 = rb * rb;
  // The triangle seen along x (projected onto the yz plane): a row is within
  // rb of the triangle only if its (y, z) is within rb of the projection, and
  // then only over the triangle's x extent widened by sqrt(rb^2 - d^2). This
  // trims the box to about the true rb-neighbourhood (a ball for a small
  // triangle: half the box).
  V best = L::splat(std::numeric_limits<F>::infinity());
  typename L::M inside{};
  for (int q = 0; q < 3; ++q) {
    const F ex = S.e[q][1], ez = S.e[q][2];
    const V wx = y - L::splat(S.v[q][1]);
    const F wz = z - S.v[q][2];
    const F l2 = ex * ex + ez * ez;
    const V tt = l2 > 0.0f ? L::clamp01((wx * ex + L::splat(wz * ez)) / l2) : L::splat(0.0f);
    const V dx = wx - tt * ex, dz = L::splat(wz) - tt * ez;
    best = L::min(best, dx * dx + dz * dz);
    const typename L::M side = L::gt((L::splat(ex * wz) - ez * wx) * S.area2, L::splat(0.0f));
    inside = q == 0 ? side : L::both(inside, side);
  }
  const V d2yz = L::select(inside, L::splat(0.0f), best);
  r.reached = L::notGe(d2yz, rb2);
  const V widen = L::sqrt(rb2 - d2yz);
  // The x range: the box, trimmed as above and to the slab |n . (p - a)| < rb.
  V xlo = L::max(L::splat(S.xlo0), S.txlo - widen), xhi = L::min(L::splat(S.xhi0), S.txhi + widen);
  const V s0 = (V(S.n[1]) * (y - S.v[0][1]) + L::splat(S.n[2] * (z - S.v[0][2]))) -
               L::splat(S.n[0] * S.v[0][0]);
  if (std::abs(S.n[0]) > 1e-3f) {
    const V x1 = (L::splat(-rb) - s0) / S.n[0], x2 = (L::splat(rb) - s0) / S.n[0];
    xlo = L::max(xlo, L::min(x1, x2));
    xhi = L::min(xhi, L::max(x1, x2));
  } else {
    r.reached = L::both(r.reached, L::notGe(L::abs(s0), rb));
  }
  r.s0 = s0;
  // x / 1 is x exactly: the common isotropic grid skips the divisions.
  r.qlo = sx == 1.0f ? xlo : xlo / sx;
  r.qhi = sx == 1.0f ? xhi : xhi / sx;
  for (int q = 0; q < 3; ++q) {
    const V wy = y - S.v[q][1];
    const F wz = z - S.v[q][2];
    r.in0[q] = (V(S.m[q][1]) * wy + L::splat(S.m[q][2] * wz)) - L::splat(S.m[q][0] * S.v[q][0]);
    r.g0[q] = (V(S.e[q][1]) * wy + L::splat(S.e[q][2] * wz)) - L::splat(S.e[q][0] * S.v[q][0]);
    r.h0[q] = wy * wy + L::splat(wz * wz);
  }
  return r;
}

// The voxels i..i1 of one row (rowD[i - X0], rowT[i - X0]): the
// point-triangle squared distance, every term affine or quadratic in x with
// the row's constants.
struct RowConstants {
  F s0, in0[3], g0[3], h0[3];
};

// The scalar loop (tails of rows, and builds without SSE2).
void scanRowScalar(const TriangleSetup& S, const RowConstants& c, int t, std::int64_t i,
                   std::int64_t i1, std::int64_t X0, F sx, float* rowD, int* rowT) {
  auto seg = [&](int q, F x) {
    const F we = S.e[q][0] * x + c.g0[q];
    F tt = we * S.il[q];
    tt = tt < 0.0f ? 0.0f : tt;
    tt = tt > 1.0f ? 1.0f : tt;
    const F wx = x - S.v[q][0];
    return wx * wx + c.h0[q] - tt * (2.0f * we - tt * S.ee[q]);
  };
  for (; i <= i1; ++i) {
    const F x = F(i) * sx;
    const F sd = S.n[0] * x + c.s0;
    F in = S.m[0][0] * x + c.in0[0];
    const F inB = S.m[1][0] * x + c.in0[1], inC = S.m[2][0] * x + c.in0[2];
    in = in < inB ? in : inB;
    in = in < inC ? in : inC;
    const F da = seg(0, x), db = seg(1, x), dc = seg(2, x);
    F best = da < db ? da : db;
    best = best < dc ? best : dc;
    const F dd = in >= 0.0f ? sd * sd : best;
    if (dd < rowD[i - X0]) rowD[i - X0] = dd, rowT[i - X0] = t;
  }
}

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
  const std::int64_t X0 = P.reach.lo[0], X1 = P.reach.hi[0], Y0 = P.reach.lo[1], W = X1 - X0;
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  float* const d2 = buf.d2.data();
  int* const tri = buf.tri.data();
  // One row of reach: its voxels, rounded to whole groups of four where the
  // row allows (a voxel beyond the trimmed range just gets this triangle's
  // true distance as a candidate, never a band voxel's minimum, so the band
  // does not depend on where the range was clipped), then the chunks touched.
  // `lo` and `hi` are the ceiling and floor of the row's trimmed x range;
  // `scan(i0, i1, rowD, rowT)` does the voxels.
  auto row = [&](std::int64_t j, std::int64_t lo, std::int64_t hi, auto&& scan) {
    const std::int64_t i0 = std::max<std::int64_t>(X0, lo);
    std::int64_t i1 = std::min<std::int64_t>(X1 - 1, hi);
    if (i0 > i1) return;
    i1 = std::min<std::int64_t>(X1 - 1, i0 + ((i1 - i0) / 4) * 4 + 3);
    scan(i0, i1, d2 + (j - Y0) * W, tri + (j - Y0) * W);
    std::uint64_t* const rowBits = buf.touched.data() + std::size_t(j - Y0) * buf.words;
    for (std::int64_t ch = (i0 - X0) / kChunk; ch <= (i1 - X0) / kChunk; ++ch)
      rowBits[ch / 64] |= std::uint64_t(1) << (ch % 64);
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
  if (!S.skip) scatterRows<true>(P, S, t, k, buf);
}

void scatterTriangleOneByOne(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                             SliceBuffers& buf) {
  if (!S.skip) scatterRows<false>(P, S, t, k, buf);
}

}  // namespace vs::mesh_detail
