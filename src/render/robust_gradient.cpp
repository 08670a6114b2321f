#include "robust_gradient.h"

#include <cmath>

namespace vs {

namespace {

constexpr int kN = 5;             // voxels per axis, centred on the voxel nearest c
constexpr double kSigma = 0.8;    // Gaussian weight, voxels
constexpr double kScale = 0.08;   // Cauchy residual scale, voxels
constexpr int kReweightings = 2;  // passes after the first fit

// Whether a voxel that counts (weight above 1 %) lies off the plane by more
// than three residual scales: only then is it worth reweighting (a crease
// nearby); rounding alone stays well within.
bool outliers(const float* p, std::int64_t sy, std::int64_t sz, const double (&off)[3][kN],
              const double (&w)[3][kN], double clamp, const double sol[4]) {
  for (int k = 0; k < kN; ++k)
    for (int j = 0; j < kN; ++j) {
      const float* row = p + sy * j + sz * k;
      const double wjk = w[1][j] * w[2][k];
      const double base = sol[0] + sol[2] * off[1][j] + sol[3] * off[2][k];
      for (int i = 0; i < kN; ++i) {
        const double v = row[i];
        if (std::abs(v) >= clamp || w[0][i] * wjk < 0.01) continue;
        if (std::abs(v - base - sol[1] * off[0][i]) > 3.0 * kScale) return true;
      }
    }
  return false;
}

}  // namespace

Vec3 fitPlaneGradient(const float* p6, std::int64_t sy, std::int64_t sz, const Vec3& t,
                      double clamp) {
  // The 5^3 around the voxel nearest c (of the 6^3 passed), the offsets from
  // c and the separable Gaussian weights per axis.
  int shift[3];
  for (int a = 0; a < 3; ++a) shift[a] = t[a] >= 0.5 ? 1 : 0;
  const float* p = p6 + shift[0] + sy * shift[1] + sz * shift[2];
  // exp(-(q - u)^2 / 2s^2) is exp(-q^2 / 2s^2) r^q times a factor of the axis
  // alone (r = exp(u / s^2)), which scales every weight alike and so leaves
  // the fit unchanged: one exp per axis.
  static const double c[kN] = {
      std::exp(-4.0 / (2.0 * kSigma * kSigma)), std::exp(-1.0 / (2.0 * kSigma * kSigma)), 1.0,
      std::exp(-1.0 / (2.0 * kSigma * kSigma)), std::exp(-4.0 / (2.0 * kSigma * kSigma))};
  double off[3][kN], w[3][kN];
  for (int a = 0; a < 3; ++a) {
    const double u = t[a] - double(shift[a]);  // c's offset from the centre voxel, in [-0.5, 0.5)
    const double r = std::exp(u / (kSigma * kSigma));
    const double ri = 1.0 / r;
    const double pw[kN] = {ri * ri, ri, 1.0, r, r * r};
    for (int q = 0; q < kN; ++q) {
      off[a][q] = double(q - 2) - u;
      w[a][q] = c[q] * pw[q];
    }
  }
  double sol[4] = {0.0, 0.0, 0.0, 0.0};
  for (int pass = 0; pass <= kReweightings; ++pass) {
    double M[4][4] = {}, b[4] = {};
    if (pass == 0) {
      // The weights are separable: the moments from 1D sums, the data term
      // row by row, and the clamped voxels taken out again one by one.
      double m[3][3];
      for (int a = 0; a < 3; ++a) {
        m[a][0] = m[a][1] = m[a][2] = 0.0;
        for (int q = 0; q < kN; ++q)
          m[a][0] += w[a][q], m[a][1] += w[a][q] * off[a][q],
              m[a][2] += w[a][q] * off[a][q] * off[a][q];
      }
      // M[r][q] = product over axes of the moment of order (r == axis) + (q == axis).
      for (int r = 0; r < 4; ++r)
        for (int q = r; q < 4; ++q) {
          double v = 1.0;
          for (int a = 0; a < 3; ++a) v *= m[a][(r == a + 1) + (q == a + 1)];
          M[r][q] = v;
        }
      for (int k = 0; k < kN; ++k)
        for (int j = 0; j < kN; ++j) {
          const float* row = p + sy * j + sz * k;
          const double wjk = w[1][j] * w[2][k];
          double s0 = 0.0, s1 = 0.0;
          for (int i = 0; i < kN; ++i) {
            const double v = row[i];
            if (std::abs(v) >= clamp) {
              const double x[4] = {1.0, off[0][i], off[1][j], off[2][k]};
              const double wt = w[0][i] * wjk;
              for (int r = 0; r < 4; ++r)
                for (int q = r; q < 4; ++q) M[r][q] -= wt * x[r] * x[q];
              continue;
            }
            s0 += w[0][i] * v, s1 += w[0][i] * off[0][i] * v;
          }
          b[0] += wjk * s0, b[1] += wjk * s1, b[2] += wjk * off[1][j] * s0,
              b[3] += wjk * off[2][k] * s0;
        }
    } else {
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
              const double r =
                  (v - sol[0] - sol[1] * x[1] - sol[2] * x[2] - sol[3] * x[3]) / kScale;
              wt /= 1.0 + r * r;
            }
            for (int r = 0; r < 4; ++r) {
              b[r] += wt * x[r] * v;
              for (int q = r; q < 4; ++q) M[r][q] += wt * x[r] * x[q];
            }
          }
        }
    }
    for (int r = 0; r < 4; ++r)
      for (int q = 0; q < r; ++q) M[r][q] = M[q][r];
    double x[4];
    if (!solveNormalEquations<4>(M, b, x))
      return pass == 0 ? Vec3(0.0) : Vec3(sol[1], sol[2], sol[3]);
    for (int r = 0; r < 4; ++r) sol[r] = x[r];
    if (pass == 0 && !outliers(p, sy, sz, off, w, clamp, sol)) break;
  }
  return Vec3(sol[1], sol[2], sol[3]);
}

}  // namespace vs
