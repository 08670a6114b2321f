#include "band_scatter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "band_scatter_lanes.h"

namespace vs::mesh_detail {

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

void scatterTriangle(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                     SliceBuffers& buf) {
  if (!scatterTriangleAvx2(P, S, t, k, buf)) scatterTriangleSse2(P, S, t, k, buf);
}

void scatterTriangleSse2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf) {
  if (S.skip) return;
#if defined(__SSE2__)
  // The same operations, four voxels per instruction (GCC does not vectorize
  // the loop by itself, and a loop it vectorizes pays more per call than a
  // row of a few voxels takes); SSE2 is part of x86-64. Without FMA
  // contraction (-std=c++20 implies -ffp-contract=off) lanes equal the
  // scalar code.
  scatterBlocks<M128x2, __m128>(P, S, t, k, buf);
#else
  scatterTriangleOneByOne(P, S, t, k, buf);
#endif
}

void scatterTriangleOneByOne(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                             SliceBuffers& buf) {
  if (S.skip) return;
  const std::int64_t X0 = P.reach.lo[0];
  const F rb = P.rb, sx = F(P.scale.x), sy = F(P.scale.y);
  const F z = F(k) * F(P.scale.z);
  for (std::int64_t j = S.j0; j <= S.j1; ++j) {
    const RowTerms<Scalar> r = rowTerms<Scalar>(S, F(j) * sy, z, rb, sx);
    if (!r.reached) continue;
    const RowConstants c{r.s0,
                         {r.in0[0], r.in0[1], r.in0[2]},
                         {r.g0[0], r.g0[1], r.g0[2]},
                         {r.h0[0], r.h0[1], r.h0[2]}};
    visitRow(P, buf, j, ceilIndexOf(r.qlo), floorIndexOf(r.qhi),
             [&](std::int64_t i0, std::int64_t i1, float* rowD, int* rowT) {
               scanRowScalar(S, c, t, i0, i1, X0, sx, rowD, rowT);
             });
  }
}

}  // namespace vs::mesh_detail
