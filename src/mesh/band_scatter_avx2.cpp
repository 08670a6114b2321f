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

namespace vs::mesh_detail {
namespace {

// The __m256 overloads of band_scatter_lanes.h's register operations
// (declared before it, which writes the row setup and the voxel loop once):
// vminps / vmaxps take their operands as minps / maxps do, the comparisons
// are the same predicates (ordered, but for "not greater or equal", true for
// NaN as !(a >= b) is), and a blend of full lane masks is their and / or.
inline __m256 vSplat(float x, __m256) { return _mm256_set1_ps(x); }
inline __m256 vAdd(__m256 a, __m256 b) { return _mm256_add_ps(a, b); }
inline __m256 vSub(__m256 a, __m256 b) { return _mm256_sub_ps(a, b); }
inline __m256 vMul(__m256 a, __m256 b) { return _mm256_mul_ps(a, b); }
inline __m256 vDiv(__m256 a, __m256 b) { return _mm256_div_ps(a, b); }
inline __m256 vMin(__m256 a, __m256 b) { return _mm256_min_ps(a, b); }
inline __m256 vMax(__m256 a, __m256 b) { return _mm256_max_ps(a, b); }
inline __m256 vSqrt(__m256 a) { return _mm256_sqrt_ps(a); }
inline __m256 vAbs(__m256 a) {
  return _mm256_and_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff)));
}
inline __m256 vGt(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_GT_OS); }
inline __m256 vGe(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_GE_OS); }
inline __m256 vNotGe(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_NGE_US); }
inline __m256 vAnd(__m256 a, __m256 b) { return _mm256_and_ps(a, b); }
inline __m256 vSelect(__m256 m, __m256 a, __m256 b) { return _mm256_blendv_ps(b, a, m); }
inline int vMaskBits(__m256 m) { return _mm256_movemask_ps(m); }
inline __m256 vLoad(const float* p, __m256) { return _mm256_load_ps(p); }
inline void vStore(float* p, __m256 v) { _mm256_store_ps(p, v); }
inline __m256 vBroadcast(const float* p, __m256) { return _mm256_broadcast_ss(p); }
inline __m256 vLow(__m256 w, __m256) { return w; }
inline __m128 vLow(__m256 w, __m128) { return _mm256_castps256_ps128(w); }
inline __m256 vVoxelX(std::int64_t i, float sx, __m256) {
  return _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(
                           _mm256_set1_epi32(int(i)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))),
                       _mm256_set1_ps(sx));
}
inline void vUpdate(__m256 dd, float* d, int* tr, int t) {
  const __m256 old = _mm256_loadu_ps(d);
  const __m256 closer = _mm256_cmp_ps(dd, old, _CMP_LT_OS);
  _mm256_storeu_ps(d, _mm256_blendv_ps(old, dd, closer));
  const __m256i oldT = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tr));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(tr),
                      _mm256_blendv_epi8(oldT, _mm256_set1_epi32(t), _mm256_castps_si256(closer)));
}
inline int vCeilFloor(__m256 qlo, __m256 qhi, std::int32_t* lo, std::int32_t* hi) {
  const __m256 limit = _mm256_set1_ps(1e9f);
  const __m256i tl = _mm256_cvttps_epi32(qlo), th = _mm256_cvttps_epi32(qhi);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lo),
                      _mm256_sub_epi32(tl, _mm256_castps_si256(_mm256_cmp_ps(_mm256_cvtepi32_ps(tl),
                                                                             qlo, _CMP_LT_OS))));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(hi),
                      _mm256_add_epi32(th, _mm256_castps_si256(_mm256_cmp_ps(_mm256_cvtepi32_ps(th),
                                                                             qhi, _CMP_GT_OS))));
  return _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(vAbs(qlo), limit, _CMP_LT_OS),
                                          _mm256_cmp_ps(vAbs(qhi), limit, _CMP_LT_OS)));
}

}  // namespace
}  // namespace vs::mesh_detail

#define VS_BAND_BLENDV 1  // its four-voxel groups blend in one instruction
#include "band_scatter_lanes.h"

namespace vs::mesh_detail {

bool scatterTriangleAvx2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf) {
  static const bool available = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  if (!available) return false;
  if (!S.skip) scatterBlocks<__m256, __m256>(P, S, t, k, buf);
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
