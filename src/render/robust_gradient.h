// The gradient of a rounded distance field (uint8 voxels) at a point: a
// robust, Gaussian-weighted least-squares plane through the 5x5x5 voxels
// around the voxel nearest it (reconstruction.cpp, "distance" on uint8).
//
// Why: 8-bit rounding of D moves each voxel's inverted distance by up to
// 1/(510 H'(s)), so a 4^3 derivative stencil's normals stay noisy (0.31° on
// the r = 40 sphere). The plane fit averages over more voxels (sigma 0.8
// voxel) and leaves out the clamped ones (D at 0 or 1, whose distance is
// only a bound). Where a voxel that counts lies more than 3 residual scales
// off the plane (a crease nearby, which no single plane fits), it reweights
// twice by the residual (Cauchy, scale 0.08 voxel) so that such voxels drop
// out. The first pass is separable (its weights do not depend on the data).
//
// Contract. fitPlaneGradient(p, sy, sz, t, clamp) fits v = a + g.(x - c) to
// the values p[i + sy j + sz k] (i, j, k in 0..5: the voxels from floor(c) - 2
// to floor(c) + 3 on each axis, t = c - floor(c); it reads the 5 of them
// nearest c on each axis) and returns g, d v / d index. Values with
// |v| >= clamp are left out; zero when the rest cannot fix a plane. Exact
// for a linear field; deterministic.
#pragma once

#include <cstdint>

#include "volsample/core/math.h"

namespace vs {

/// Solves the NxN normal equations M x = b of a least-squares fit (symmetric
/// positive definite: Gaussian elimination without pivoting; M and b are
/// overwritten); false when a pivot vanishes (singular).
template <int N>
bool solveNormalEquations(double (&M)[N][N], double (&b)[N], double (&x)[N]) {
  for (int r = 0; r < N; ++r) {
    if (!(M[r][r] > 1e-12)) return false;
    for (int q = r + 1; q < N; ++q) {
      const double m = M[q][r] / M[r][r];
      for (int z = r; z < N; ++z) M[q][z] -= m * M[r][z];
      b[q] -= m * b[r];
    }
  }
  for (int r = N - 1; r >= 0; --r) {
    double v = b[r];
    for (int q = r + 1; q < N; ++q) v -= M[r][q] * x[q];
    x[r] = v / M[r][r];
  }
  return true;
}

Vec3 fitPlaneGradient(const float* p, std::int64_t sy, std::int64_t sz, const Vec3& t,
                      double clamp);

}  // namespace vs
