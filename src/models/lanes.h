// SIMD lanes for the models' inlined loops (shapes/inlined.h) and their
// run-time AVX2 dispatch: the signed distances of a block of voxels, two per
// instruction with SSE2 (part of x86-64), four where the CPU has AVX2. Each
// lane carries the IEEE operations of the scalar code in the same order, so
// every value equals the shape's sdf() bit for bit on every machine.
#pragma once

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs::lanes {

#if defined(__SSE2__)
// Two doubles in one SSE2 register, for the shapes' sdfLanes() templates.
struct D2 {
  __m128d v;
  D2() = default;
  D2(__m128d r) : v(r) {}
  explicit D2(double a) : v(_mm_set1_pd(a)) {}
  static D2 load(const double* p) { return {_mm_loadu_pd(p)}; }
  void store(double* p) const { _mm_storeu_pd(p, v); }
};
inline D2 operator+(D2 a, D2 b) { return {_mm_add_pd(a.v, b.v)}; }
inline D2 operator-(D2 a, D2 b) { return {_mm_sub_pd(a.v, b.v)}; }
inline D2 operator*(D2 a, D2 b) { return {_mm_mul_pd(a.v, b.v)}; }
inline D2 sqrt(D2 a) { return {_mm_sqrt_pd(a.v)}; }
inline D2 abs(D2 a) { return {_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)}; }  // std::abs (fabs)
// maxpd(x, y) is x > y ? x : y, so these are std::max / std::min exactly, NaNs included.
inline D2 max(D2 a, D2 b) { return {_mm_max_pd(b.v, a.v)}; }
inline D2 min(D2 a, D2 b) { return {_mm_min_pd(b.v, a.v)}; }
#endif

#if defined(__GNUC__) && defined(__x86_64__)
// Four doubles per instruction where the CPU has AVX2 (checked once, at run
// time: the build targets baseline x86-64). The compiler vectorizes these
// scalar loops with the IEEE operations of the scalar code lane by lane, and
// the avx2 target does not enable FMA, so the values are the SSE2 path's on
// every machine.
#define VS_AVX2_KERNELS 1
inline bool hasAvx2() {
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return yes;
}
template <class S>
[[gnu::target("avx2")]] void sdfBlockAvx2(const S& s, const double* x, double y, double z, int n,
                                          double* out) {
  for (int i = 0; i < n; ++i) out[i] = s.sdfLanes(x[i], y, z);
}
template <class S>
[[gnu::target("avx2")]] void sdfPointsAvx2(const S& s, const double* x, const double* y,
                                           const double* z, int n, double* out) {
  for (int i = 0; i < n; ++i) out[i] = s.sdfLanes(x[i], y[i], z[i]);
}
#endif

/// Signed distances of the voxels (x[i], y, z), i < n: the same values as s.sdf().
template <class S>
void sdfBlock(const S& s, const double* x, double y, double z, int n, double* out) {
#if defined(VS_AVX2_KERNELS)
  if (hasAvx2()) return sdfBlockAvx2(s, x, y, z, n, out);
#endif
  int i = 0;
#if defined(__SSE2__)
  const D2 yy(y), zz(z);
  for (; i + 2 <= n; i += 2) s.sdfLanes(D2::load(x + i), yy, zz).store(out + i);
#endif
  for (; i < n; ++i) out[i] = s.sdfLanes(x[i], y, z);
}

/// sdfBlock at points of their own y and z: (x[i], y[i], z[i]).
template <class S>
void sdfPoints(const S& s, const double* x, const double* y, const double* z, int n, double* out) {
#if defined(VS_AVX2_KERNELS)
  if (hasAvx2()) return sdfPointsAvx2(s, x, y, z, n, out);
#endif
  int i = 0;
#if defined(__SSE2__)
  for (; i + 2 <= n; i += 2)
    s.sdfLanes(D2::load(x + i), D2::load(y + i), D2::load(z + i)).store(out + i);
#endif
  for (; i < n; ++i) out[i] = s.sdfLanes(x[i], y[i], z[i]);
}

}  // namespace vs::lanes
