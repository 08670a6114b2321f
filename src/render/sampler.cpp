#include "volsample/render/sampler.h"

#include <cmath>

#include "cubic_weights.h"

namespace vs {

VolumeSampler::VolumeSampler(const Volume& volume)
    : volume_(&volume),
      grid_(volume.grid()),
      aligned_(grid_.axisAligned()),
      nx_(grid_.dims[0]),
      ny_(grid_.dims[1]),
      nz_(grid_.dims[2]) {
  switch (volume.dtype()) {
    case DType::UInt8:
      scale_ = 1.0 / 255.0;
      break;
    case DType::UInt16:
      scale_ = 1.0 / 65535.0;
      break;
    case DType::Float32:
      scale_ = 1.0;
      break;
  }
}

double VolumeSampler::voxel(std::int64_t i, std::int64_t j, std::int64_t k) const {
  if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) return 0.0;
  return volume_->density(grid_.linear(i, j, k));
}

Aabb VolumeSampler::domainIndex() const {
  return {Vec3(-1.0), Vec3(double(nx_), double(ny_), double(nz_))};
}

template <class T>
double VolumeSampler::trilinear(const T* data, const Vec3& ijk) const {
  const double fx = std::floor(ijk.x), fy = std::floor(ijk.y), fz = std::floor(ijk.z);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy),
             k = static_cast<std::int64_t>(fz);
  const double u = ijk.x - fx, v = ijk.y - fy, w = ijk.z - fz;
  double c[8];
  if (i >= 0 && j >= 0 && k >= 0 && i + 1 < nx_ && j + 1 < ny_ && k + 1 < nz_) {
    // Interior: the eight corners without bounds checks.
    const T* p = data + (i + nx_ * (j + ny_ * k));
    const std::int64_t sy = nx_, sz = nx_ * ny_;
    c[0] = p[0], c[1] = p[1], c[2] = p[sy], c[3] = p[sy + 1];
    c[4] = p[sz], c[5] = p[sz + 1], c[6] = p[sz + sy], c[7] = p[sz + sy + 1];
  } else {
    if (i < -1 || j < -1 || k < -1 || i >= nx_ || j >= ny_ || k >= nz_) return 0.0;
    for (int n = 0; n < 8; ++n) {
      const std::int64_t a = i + (n & 1), b = j + ((n >> 1) & 1), d = k + ((n >> 2) & 1);
      c[n] = (a < 0 || b < 0 || d < 0 || a >= nx_ || b >= ny_ || d >= nz_)
                 ? 0.0
                 : double(data[a + nx_ * (b + ny_ * d)]);
    }
  }
  const double x00 = c[0] + u * (c[1] - c[0]), x10 = c[2] + u * (c[3] - c[2]);
  const double x01 = c[4] + u * (c[5] - c[4]), x11 = c[6] + u * (c[7] - c[6]);
  const double y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
  return (y0 + w * (y1 - y0)) * scale_;
}

double VolumeSampler::atIndex(const Vec3& ijk) const {
  switch (volume_->dtype()) {
    case DType::UInt8:
      return trilinear(volume_->as<std::uint8_t>(), ijk);
    case DType::UInt16:
      return trilinear(volume_->as<std::uint16_t>(), ijk);
    case DType::Float32:
      return trilinear(volume_->as<float>(), ijk);
  }
  return 0.0;
}

Vec3 VolumeSampler::gradientCentral(const Vec3& world) const {
  // Sec. 3: central differences of six trilinear samples one voxel away.
  const Vec3 c = grid_.indexFromWorld(world);
  Vec3 g;
  for (int a = 0; a < 3; ++a) {
    Vec3 e(0.0);
    e[a] = 1.0;
    g[a] = (atIndex(c + e) - atIndex(c - e)) / (2.0 * grid_.spacing[a]);
  }
  // Along the grid's axes so far: an oriented grid turns them into the world's.
  return grid_.axisAligned() ? g : grid_.directions * g;
}

namespace {

// The weights of one of the two cubic kernels (cubic_weights.h).
void cubicWeights(double t, bool bspline, double w[4], double dw[4]) {
  bspline ? bsplineWeights(t, w, dw) : catmullRomWeights(t, w, dw);
}

}  // namespace

Vec3 VolumeSampler::gradientCubic(const Vec3& world, bool bspline) const {
  // Analytic gradient of the separable tricubic reconstruction over 4x4x4 voxels.
  const Vec3 c = grid_.indexFromWorld(world);
  const Vec3 f = glm::floor(c);
  double w[3][4], dw[3][4];
  for (int a = 0; a < 3; ++a) cubicWeights(c[a] - f[a], bspline, w[a], dw[a]);
  const auto i0 = static_cast<std::int64_t>(f.x) - 1, j0 = static_cast<std::int64_t>(f.y) - 1,
             k0 = static_cast<std::int64_t>(f.z) - 1;
  Vec3 g(0.0);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        const double v = voxel(i0 + i, j0 + j, k0 + k);
        if (v == 0.0) continue;
        g.x += v * dw[0][i] * w[1][j] * w[2][k];
        g.y += v * w[0][i] * dw[1][j] * w[2][k];
        g.z += v * w[0][i] * w[1][j] * dw[2][k];
      }
  return grid_.worldGradientFromIndex(g);
}

double VolumeSampler::cubicAtIndex(const Vec3& c, bool bspline) const {
  const Vec3 f = glm::floor(c);
  double w[3][4], dw[3][4];
  for (int a = 0; a < 3; ++a) cubicWeights(c[a] - f[a], bspline, w[a], dw[a]);
  const auto i0 = static_cast<std::int64_t>(f.x) - 1, j0 = static_cast<std::int64_t>(f.y) - 1,
             k0 = static_cast<std::int64_t>(f.z) - 1;
  double sum = 0.0;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j) {
      double row = 0.0;
      for (int i = 0; i < 4; ++i) row += voxel(i0 + i, j0 + j, k0 + k) * w[0][i];
      sum += row * w[1][j] * w[2][k];
    }
  return sum;
}

Vec3 VolumeSampler::gradient(const Vec3& world, GradientMethod method) const {
  switch (method) {
    case GradientMethod::Central:
      return gradientCentral(world);
    case GradientMethod::CatmullRom:
      return gradientCubic(world, false);
    case GradientMethod::BSpline:
      return gradientCubic(world, true);
  }
  return gradientCentral(world);
}

}  // namespace vs
