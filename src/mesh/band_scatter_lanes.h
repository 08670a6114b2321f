// The mesh band scatter's lane types and row setup (band_scatter.cpp), shared
// by its baseline kernel and its AVX2 kernel (band_scatter_avx2.cpp, which
// includes this after `#pragma GCC target("avx2")`): everything here has
// internal linkage, so each kernel has its own copy compiled for its target
// and no inline function is shared between them. Include the standard
// headers and band_scatter.h before this one.
#pragma once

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

// One row of reach: its voxels from the ceiling `lo` to the floor `hi` of the
// row's trimmed x range, rounded to whole groups of four where the row
// allows (a voxel beyond the trimmed range just gets this triangle's true
// distance as a candidate, never a band voxel's minimum, so the band does not
// depend on where the range was clipped); `scan(i0, i1, rowD, rowT)` does the
// voxels, then the chunks touched are marked.
template <class Scan>
inline void visitRow(const BandPass& P, SliceBuffers& buf, std::int64_t j, std::int64_t lo,
                     std::int64_t hi, Scan&& scan) {
  const std::int64_t X0 = P.reach.lo[0], X1 = P.reach.hi[0], Y0 = P.reach.lo[1], W = X1 - X0;
  const std::int64_t i0 = std::max<std::int64_t>(X0, lo);
  std::int64_t i1 = std::min<std::int64_t>(X1 - 1, hi);
  if (i0 > i1) return;
  i1 = std::min<std::int64_t>(X1 - 1, i0 + ((i1 - i0) / 4) * 4 + 3);
  scan(i0, i1, buf.d2.data() + (j - Y0) * W, buf.tri.data() + (j - Y0) * W);
  std::uint64_t* const rowBits = buf.touched.data() + std::size_t(j - Y0) * buf.words;
  for (std::int64_t ch = (i0 - X0) / kChunk; ch <= (i1 - X0) / kChunk; ++ch)
    rowBits[ch / 64] |= std::uint64_t(1) << (ch % 64);
}

}  // namespace
}  // namespace vs::mesh_detail
