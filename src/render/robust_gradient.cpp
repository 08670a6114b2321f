#include "robust_gradient.h"

#include <cmath>

namespace vs {

namespace {

constexpr int kN = 6;             // voxels per axis
constexpr double kSigma = 0.8;    // Gaussian weight, voxels
constexpr double kScale = 0.08;   // Cauchy residual scale, voxels
constexpr int kReweightings = 2;  // passes after the first fit

}  // namespace

bool solveNormalEquations4(double M[4][4], double b[4], double x[4]) {
  for (int r = 0; r < 4; ++r) {
    if (!(M[r][r] > 1e-12)) return false;
    for (int q = r + 1; q < 4; ++q) {
      const double m = M[q][r] / M[r][r];
      for (int z = r; z < 4; ++z) M[q][z] -= m * M[r][z];
      b[q] -= m * b[r];
    }
  }
  for (int r = 3; r >= 0; --r) {
    double v = b[r];
    for (int q = r + 1; q < 4; ++q) v -= M[r][q] * x[q];
    x[r] = v / M[r][r];
  }
  return true;
}

Vec3 fitPlaneGradient(const float* p, std::int64_t sy, std::int64_t sz, const Vec3& t,
                      double clamp) {
  // Offsets from c and the separable Gaussian weights per axis.
  double off[3][kN], w[3][kN];
  for (int a = 0; a < 3; ++a)
    for (int q = 0; q < kN; ++q) {
      off[a][q] = double(q - 2) - t[a];
      w[a][q] = std::exp(-off[a][q] * off[a][q] / (2.0 * kSigma * kSigma));
    }
  double sol[4] = {0.0, 0.0, 0.0, 0.0};
  for (int pass = 0; pass <= kReweightings; ++pass) {
    double M[4][4] = {}, b[4] = {};
    for (int k = 0; k < kN; ++k)
      for (int j = 0; j < kN; ++j) {
        const float* row = p + sy * j + sz * k;
        const double wjk = w[1][j] * w[2][k];
        for (int i = 0; i < kN; ++i) {
          const double v = row[i];
          if (std::abs(v) >= clamp) continue;  // clamped: only a bound
          const double x[4] = {1.0, off[0][i], off[1][j], off[2][k]};
          double wt = w[0][i] * wjk;
          if (pass > 0) {
            const double r = (v - sol[0] - sol[1] * x[1] - sol[2] * x[2] - sol[3] * x[3]) / kScale;
            wt /= 1.0 + r * r;
          }
          for (int r = 0; r < 4; ++r) {
            b[r] += wt * x[r] * v;
            for (int q = r; q < 4; ++q) M[r][q] += wt * x[r] * x[q];
          }
        }
      }
    for (int r = 0; r < 4; ++r)
      for (int q = 0; q < r; ++q) M[r][q] = M[q][r];
    double x[4];
    if (!solveNormalEquations4(M, b, x))
      return pass == 0 ? Vec3(0.0) : Vec3(sol[1], sol[2], sol[3]);
    for (int r = 0; r < 4; ++r) sol[r] = x[r];
  }
  return Vec3(sol[1], sol[2], sol[3]);
}

}  // namespace vs
