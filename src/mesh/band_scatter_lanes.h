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

// The row setup is written once, for a lane type V: F (one row) or a
// register of rows (Lanes below). The helpers keep std::min / std::max / std::clamp's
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
// The registers' operations, one overload set per register type: __m128
// here, a pair of them (eight rows in lockstep) below, and __m256 in
// band_scatter_avx2.cpp, declared before it includes this file. vMin / vMax
// are minps / maxps as they are (x < y ? x : y, x > y ? x : y); the lane
// traits below turn them into std::min / std::max's operand order.
inline __m128 vSplat(F x, __m128) { return _mm_set1_ps(x); }
inline __m128 vAdd(__m128 a, __m128 b) { return _mm_add_ps(a, b); }
inline __m128 vSub(__m128 a, __m128 b) { return _mm_sub_ps(a, b); }
inline __m128 vMul(__m128 a, __m128 b) { return _mm_mul_ps(a, b); }
inline __m128 vDiv(__m128 a, __m128 b) { return _mm_div_ps(a, b); }
inline __m128 vMin(__m128 a, __m128 b) { return _mm_min_ps(a, b); }
inline __m128 vMax(__m128 a, __m128 b) { return _mm_max_ps(a, b); }
inline __m128 vSqrt(__m128 a) { return _mm_sqrt_ps(a); }
inline __m128 vAbs(__m128 a) { return _mm_and_ps(a, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))); }
inline __m128 vGt(__m128 a, __m128 b) { return _mm_cmpgt_ps(a, b); }
inline __m128 vGe(__m128 a, __m128 b) { return _mm_cmpge_ps(a, b); }
inline __m128 vLt(__m128 a, __m128 b) { return _mm_cmplt_ps(a, b); }
inline __m128 vNotGe(__m128 a, __m128 b) { return _mm_cmpnge_ps(a, b); }
inline __m128 vAnd(__m128 a, __m128 b) { return _mm_and_ps(a, b); }
// A blend of full lane masks: SSE2's and / or, or one blendv where the file
// is built for SSE4.1 and above (the AVX2 kernel defines VS_BAND_BLENDV).
inline __m128 vSelect(__m128 m, __m128 a, __m128 b) {
#if defined(VS_BAND_BLENDV)
  return _mm_blendv_ps(b, a, m);
#else
  return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b));
#endif
}
inline int vMaskBits(__m128 m) { return _mm_movemask_ps(m); }
inline __m128 vLoad(const F* p, __m128) { return _mm_load_ps(p); }
inline void vStore(F* p, __m128 v) { _mm_store_ps(p, v); }
inline __m128 vBroadcast(const F* p, __m128) { return _mm_load1_ps(p); }
inline __m128 vLow(__m128 w, __m128) { return w; }
// The x of voxels i .. i + 3.
inline __m128 vVoxelX(std::int64_t i, F sx, __m128) {
  return _mm_mul_ps(
      _mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(int(i)), _mm_setr_epi32(0, 1, 2, 3))),
      _mm_set1_ps(sx));
}
// The voxels' smallest distance so far and its triangle, where dd is closer.
inline void vUpdate(__m128 dd, float* d, int* tr, int t) {
  const __m128 old = _mm_loadu_ps(d);
  const __m128 closer = _mm_cmplt_ps(dd, old);
  _mm_storeu_ps(d, vSelect(closer, dd, old));
  const __m128i oldT = _mm_loadu_si128(reinterpret_cast<const __m128i*>(tr));
  const __m128i mask = _mm_castps_si128(closer);
#if defined(VS_BAND_BLENDV)
  _mm_storeu_si128(reinterpret_cast<__m128i*>(tr), _mm_blendv_epi8(oldT, _mm_set1_epi32(t), mask));
#else
  _mm_storeu_si128(
      reinterpret_cast<__m128i*>(tr),
      _mm_or_si128(_mm_and_si128(mask, _mm_set1_epi32(t)), _mm_andnot_si128(mask, oldT)));
#endif
}
// Ceiling of qlo and floor of qhi as ceilIndexOf / floorIndexOf take them
// (truncation, then one step), into lo and hi; the bits of the lanes where
// both are below 1e9 (the others, NaN too, take the scalar functions).
inline int vCeilFloor(__m128 qlo, __m128 qhi, std::int32_t* lo, std::int32_t* hi) {
  const __m128 limit = _mm_set1_ps(1e9f);
  const __m128i tl = _mm_cvttps_epi32(qlo), th = _mm_cvttps_epi32(qhi);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(lo),
                   _mm_sub_epi32(tl, _mm_castps_si128(_mm_cmplt_ps(_mm_cvtepi32_ps(tl), qlo))));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(hi),
                   _mm_add_epi32(th, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(th), qhi))));
  return _mm_movemask_ps(
      _mm_and_ps(_mm_cmplt_ps(vAbs(qlo), limit), _mm_cmplt_ps(vAbs(qhi), limit)));
}

// Eight rows as two SSE halves in lockstep: the row setup is a chain of
// divisions and a square root, and two independent chains hide each other's
// latency (a triangle a few voxels across reaches about seven rows).
struct M128x2 {
  __m128 lo, hi;
};
inline M128x2 vSplat(F x, M128x2) { return {_mm_set1_ps(x), _mm_set1_ps(x)}; }
#define VS_PAIRWISE(name) \
  inline M128x2 name(M128x2 a, M128x2 b) { return {name(a.lo, b.lo), name(a.hi, b.hi)}; }
VS_PAIRWISE(vAdd)
VS_PAIRWISE(vSub)
VS_PAIRWISE(vMul)
VS_PAIRWISE(vDiv)
VS_PAIRWISE(vMin)
VS_PAIRWISE(vMax)
VS_PAIRWISE(vGt)
VS_PAIRWISE(vNotGe)
VS_PAIRWISE(vAnd)
#undef VS_PAIRWISE
inline M128x2 vSqrt(M128x2 a) { return {vSqrt(a.lo), vSqrt(a.hi)}; }
inline M128x2 vAbs(M128x2 a) { return {vAbs(a.lo), vAbs(a.hi)}; }
inline M128x2 vSelect(M128x2 m, M128x2 a, M128x2 b) {
  return {vSelect(m.lo, a.lo, b.lo), vSelect(m.hi, a.hi, b.hi)};
}
inline int vMaskBits(M128x2 m) { return vMaskBits(m.lo) | vMaskBits(m.hi) << 4; }
inline M128x2 vLoad(const F* p, M128x2) { return {_mm_load_ps(p), _mm_load_ps(p + 4)}; }
inline void vStore(F* p, M128x2 v) { _mm_store_ps(p, v.lo), _mm_store_ps(p + 4, v.hi); }
inline int vCeilFloor(M128x2 qlo, M128x2 qhi, std::int32_t* lo, std::int32_t* hi) {
  return vCeilFloor(qlo.lo, qhi.lo, lo, hi) | vCeilFloor(qlo.hi, qhi.hi, lo + 4, hi + 4) << 4;
}
#endif

#if defined(__SSE2__)
// A register of lanes with arithmetic, for the row setup written once below.
template <class W>
struct Vec {
  W v;
  Vec() : v(vSplat(0.0f, W{})) {}
  Vec(W x) : v(x) {}               // NOLINT: the lanes' natural conversion
  Vec(F x) : v(vSplat(x, W{})) {}  // NOLINT
};
// Function templates, not hidden friends: GCC gives friends defined in a
// class template no `#pragma GCC target`, and the AVX2 kernel's would be
// baseline code. A float operand is broadcast.
#define VS_VEC_OPERATOR(op, fn)                   \
  template <class W>                              \
  inline Vec<W> operator op(Vec<W> a, Vec<W> b) { \
    return fn(a.v, b.v);                          \
  }                                               \
  template <class W>                              \
  inline Vec<W> operator op(F a, Vec<W> b) {      \
    return fn(vSplat(a, W{}), b.v);               \
  }                                               \
  template <class W>                              \
  inline Vec<W> operator op(Vec<W> a, F b) {      \
    return fn(a.v, vSplat(b, W{}));               \
  }
VS_VEC_OPERATOR(+, vAdd)
VS_VEC_OPERATOR(-, vSub)
VS_VEC_OPERATOR(*, vMul)
VS_VEC_OPERATOR(/, vDiv)
#undef VS_VEC_OPERATOR

// The Scalar traits on a register: minps(x, y) is x < y ? x : y, so
// std::min(a, b) = b < a ? b : a is vMin(b, a), and std::max(a, b) is
// vMax(b, a); std::clamp(a, 0, 1) = a < 0 ? 0 : (1 < a ? 1 : a): the inner
// choice is vMin(1, a), below 0 exactly when a is.
template <class W>
struct Lanes {
  using V = Vec<W>;
  using M = W;
  static V splat(F x) { return x; }
  static V min(V a, V b) { return vMin(b.v, a.v); }
  static V max(V a, V b) { return vMax(b.v, a.v); }
  static V clamp01(V a) { return vMax(vSplat(0.0f, W{}), vMin(vSplat(1.0f, W{}), a.v)); }
  static V sqrt(V a) { return vSqrt(a.v); }
  static V abs(V a) { return vAbs(a.v); }
  static M gt(V a, V b) { return vGt(a.v, b.v); }
  static M notGe(V a, V b) { return vNotGe(a.v, b.v); }
  static M both(M a, M b) { return vAnd(a, b); }
  static V select(M m, V a, V b) { return vSelect(m, a.v, b.v); }
};
#endif

// One row's (or a register of rows') terms: whether it is within reach, its x range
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

#if defined(__SSE2__)
// The voxel loop's terms: the triangle's broadcast once per slice, the row's
// once per row (W: the widest register the kernel's voxel loop takes).
template <class W>
struct VoxelTermsOf {
  W n0, m[3], e[3], il[3], ee[3], s[3];
  explicit VoxelTermsOf(const TriangleSetup& S) : n0(vSplat(S.n[0], W{})) {
    for (int q = 0; q < 3; ++q) {
      m[q] = vSplat(S.m[q][0], W{});
      e[q] = vSplat(S.e[q][0], W{});
      il[q] = vSplat(S.il[q], W{});
      ee[q] = vSplat(S.ee[q], W{});
      s[q] = vSplat(S.v[q][0], W{});
    }
  }
};
template <class W>
struct RowVectorsOf {
  W s0, in0[3], g0[3], h0[3];
};

// scanRowScalar's dd for a group of voxels at x (a register V: W, or the
// low half of W for four voxels), with the same operations per lane.
template <class V, class W>
inline V groupDistances(const VoxelTermsOf<W>& K, const RowVectorsOf<W>& R, V x) {
  const V zero = vSplat(0.0f, V{}), one = vSplat(1.0f, V{}), two = vSplat(2.0f, V{});
  V dist[3];
  for (int q = 0; q < 3; ++q) {
    const V we = vAdd(vMul(vLow(K.e[q], x), x), vLow(R.g0[q], x));
    V tt = vMul(we, vLow(K.il[q], x));
    tt = vMin(vMax(tt, zero), one);
    const V wx = vSub(x, vLow(K.s[q], x));
    dist[q] = vSub(vAdd(vMul(wx, wx), vLow(R.h0[q], x)),
                   vMul(tt, vSub(vMul(two, we), vMul(tt, vLow(K.ee[q], x)))));
  }
  auto affine = [&](const W& a, const W& b) { return vAdd(vMul(vLow(a, x), x), vLow(b, x)); };
  const V sd = affine(K.n0, R.s0);
  const V in =
      vMin(vMin(affine(K.m[0], R.in0[0]), affine(K.m[1], R.in0[1])), affine(K.m[2], R.in0[2]));
  return vSelect(vGe(in, zero), vMul(sd, sd), vMin(vMin(dist[0], dist[1]), dist[2]));
}

// The voxels i0..i1 of a row in groups: of eight where W is wider than SSE,
// then of four; returns the first voxel left for the scalar loop.
template <class W>
std::int64_t scanRowVec(const VoxelTermsOf<W>& K, const RowVectorsOf<W>& R, int t, std::int64_t i0,
                        std::int64_t i1, std::int64_t X0, F sx, float* rowD, int* rowT) {
  std::int64_t i = i0;
  auto four = [&] {
    vUpdate(groupDistances(K, R, vVoxelX(i, sx, __m128{})), rowD + (i - X0), rowT + (i - X0), t);
    i += 4;
  };
  if constexpr (sizeof(W) > sizeof(__m128)) {
    for (; i + 7 <= i1; i += 8)
      vUpdate(groupDistances(K, R, vVoxelX(i, sx, W{})), rowD + (i - X0), rowT + (i - X0), t);
    if (i + 3 <= i1) four();  // at most one group of four is left
  } else {
    while (i + 3 <= i1) four();
  }
  return i;
}

// Step 2 for one triangle on slice k, eight rows per setup (RowReg: a
// register of eight rows) and the voxels in registers of VoxReg.
template <class RowReg, class VoxReg>
void scatterBlocks(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                   SliceBuffers& buf) {
  using L = Lanes<RowReg>;
  const std::int64_t X0 = P.reach.lo[0];
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  const VoxelTermsOf<VoxReg> K(S);
  for (std::int64_t j = S.j0; j <= S.j1; j += 8) {
    alignas(32) F ys[8], qlo[8], qhi[8], s0[8], in0[3][8], g0[3][8], h0[3][8];
    alignas(32) std::int32_t lo[8], hi[8];
    for (int l = 0; l < 8; ++l) ys[l] = F(j + l) * sy;
    const RowTerms<L> r = rowTerms<L>(S, Vec<RowReg>(vLoad(ys, RowReg{})), z, rb, sx);
    int reached = vMaskBits(r.reached);
    if (S.j1 - j < 7) reached &= (1 << (S.j1 - j + 1)) - 1;
    if (reached == 0) continue;
    vStore(qlo, r.qlo.v);
    vStore(qhi, r.qhi.v);
    vStore(s0, r.s0.v);
    for (int q = 0; q < 3; ++q) {
      vStore(in0[q], r.in0[q].v);
      vStore(g0[q], r.g0[q].v);
      vStore(h0[q], r.h0[q].v);
    }
    const int moderate = vCeilFloor(r.qlo.v, r.qhi.v, lo, hi);
    for (int l = 0; l < 8; ++l) {
      if (!(reached >> l & 1)) continue;
      const bool fast = moderate >> l & 1;
      visitRow(P, buf, j + l, fast ? lo[l] : ceilIndexOf(qlo[l]),
               fast ? hi[l] : floorIndexOf(qhi[l]),
               [&](std::int64_t i0, std::int64_t i1, float* rowD, int* rowT) {
                 RowVectorsOf<VoxReg> R;
                 R.s0 = vBroadcast(&s0[l], VoxReg{});
                 for (int q = 0; q < 3; ++q) {
                   R.in0[q] = vBroadcast(&in0[q][l], VoxReg{});
                   R.g0[q] = vBroadcast(&g0[q][l], VoxReg{});
                   R.h0[q] = vBroadcast(&h0[q][l], VoxReg{});
                 }
                 const std::int64_t i = scanRowVec(K, R, t, i0, i1, X0, sx, rowD, rowT);
                 if (i > i1) return;
                 const RowConstants c{s0[l],
                                      {in0[0][l], in0[1][l], in0[2][l]},
                                      {g0[0][l], g0[1][l], g0[2][l]},
                                      {h0[0][l], h0[1][l], h0[2][l]}};
                 scanRowScalar(S, c, t, i, i1, X0, sx, rowD, rowT);
               });
    }
  }
}
#endif

}  // namespace
}  // namespace vs::mesh_detail
