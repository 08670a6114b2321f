#include "volsample/sampled/field.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_inverse.hpp>

#include "volsample/core/error.h"
#include "volsample/sampled/sampled_shape.h"

namespace vs {

std::string_view interpolationName(Interpolation i) {
  switch (i) {
    case Interpolation::Nearest:
      return "nearest";
    case Interpolation::Trilinear:
      return "trilinear";
    case Interpolation::CatmullRom:
      return "cubic";
  }
  return "?";
}

Interpolation parseInterpolation(std::string_view name) {
  if (name == "nearest") return Interpolation::Nearest;
  if (name == "trilinear") return Interpolation::Trilinear;
  if (name == "cubic" || name == "catmull-rom") return Interpolation::CatmullRom;
  throw Error(
      fmt::format("unknown interpolation '{}' (expected nearest, trilinear or cubic)", name));
}

SampledField::SampledField(std::array<std::int64_t, 3> dims,
                           std::shared_ptr<const std::vector<float>> values,
                           const glm::dmat4& worldFromIndex, Interpolation interpolation,
                           std::string source)
    : dims_(dims),
      values_(std::move(values)),
      worldFromIndex_(worldFromIndex),
      interp_(interpolation),
      source_(std::move(source)) {
  if (!values_) throw Error("sampled field without samples");
  std::uint64_t n = 1;
  for (std::int64_t d : dims_) {
    if (d <= 0) throw Error(fmt::format("sampled field: dimension {} is not positive", d));
    n *= std::uint64_t(d);
  }
  if (n != values_->size())
    throw Error(fmt::format("sampled field: {} samples for {}x{}x{}", values_->size(), dims_[0],
                            dims_[1], dims_[2]));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(worldFromIndex_[c][r]))
        throw Error("placement: the index-to-world matrix has a non-finite entry");
  const double det = glm::determinant(glm::dmat3(worldFromIndex_));
  if (!(std::abs(det) > 1e-300)) throw Error("placement: the index-to-world matrix is singular");
  indexFromWorld_ = glm::inverse(worldFromIndex_);
  // Reach of the kernels beyond the lattice: trilinear and nearest are zero
  // one sample out, Catmull-Rom two.
  const double reach = interp_ == Interpolation::CatmullRom ? 2.0 : 1.0;
  for (int c = 0; c < 8; ++c) {
    const Vec3 ijk((c & 1) ? dims_[0] - 1 + reach : -reach, (c & 2) ? dims_[1] - 1 + reach : -reach,
                   (c & 4) ? dims_[2] - 1 + reach : -reach);
    bounds_.expand(Vec3(worldFromIndex_ * glm::dvec4(ijk, 1.0)));
  }
}

SampledField SampledField::placed(const glm::dmat4& worldFromIndex) const {
  return SampledField(dims_, values_, worldFromIndex, interp_, source_);
}

DensityField::Moved SampledField::moved(const Mat3& rotation, const Vec3& translation) const {
  // The samples stay; their placement gains the motion.
  glm::dmat4 motion(rotation);
  motion[3] = glm::dvec4(translation, 1.0);
  auto field = std::make_shared<const SampledField>(placed(motion * worldFromIndex_));
  return {field, std::make_shared<SampledShape>(field)};
}

float SampledField::sample(std::int64_t i, std::int64_t j, std::int64_t k) const {
  if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) return 0.0f;
  return (*values_)[std::size_t(i + dims_[0] * (j + dims_[1] * k))];
}

namespace {

// floor() without the libm call (x86-64's baseline has no roundsd); exact for
// |x| < 2^62, far beyond any lattice index.
inline double fastFloor(double x) {
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  return t > x ? t - 1.0 : t;
}

inline double snap(double x) {
  const double r = fastFloor(x + 0.5);
  return std::abs(x - r) < 1e-7 ? r : x;
}

// Catmull-Rom weights for taps -1, 0, 1, 2 at fraction t (they sum to 1 and
// reproduce linear functions; at t = 0 they are 0, 1, 0, 0).
void catmullRom(double t, double w[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t + 2.0 * t2 - t3);
  w[1] = 0.5 * (2.0 - 5.0 * t2 + 3.0 * t3);
  w[2] = 0.5 * (t + 4.0 * t2 - 3.0 * t3);
  w[3] = 0.5 * (-t2 + t3);
}

}  // namespace

float SampledField::atIndex(const Vec3& ijkIn) const {
  const Vec3 ijk(snap(ijkIn.x), snap(ijkIn.y), snap(ijkIn.z));
  const double reach = interp_ == Interpolation::CatmullRom ? 2.0 : 1.0;
  for (int a = 0; a < 3; ++a)
    if (!(ijk[a] > -reach && ijk[a] < double(dims_[a] - 1) + reach)) return 0.0f;
  switch (interp_) {
    case Interpolation::Nearest:
      return sample(std::int64_t(fastFloor(ijk.x + 0.5)), std::int64_t(fastFloor(ijk.y + 0.5)),
                    std::int64_t(fastFloor(ijk.z + 0.5)));
    case Interpolation::Trilinear: {
      const double fx = fastFloor(ijk.x), fy = fastFloor(ijk.y), fz = fastFloor(ijk.z);
      const std::int64_t i = std::int64_t(fx), j = std::int64_t(fy), k = std::int64_t(fz);
      const double tx = ijk.x - fx, ty = ijk.y - fy, tz = ijk.z - fz;
      const float* v = values_->data();
      const std::int64_t nx = dims_[0], nxy = dims_[0] * dims_[1];
      double c[2][2][2];
      if (i >= 0 && j >= 0 && k >= 0 && i + 1 < dims_[0] && j + 1 < dims_[1] && k + 1 < dims_[2]) {
        const float* p = v + (i + nx * j + nxy * k);
        c[0][0][0] = p[0], c[0][0][1] = p[1], c[0][1][0] = p[nx], c[0][1][1] = p[nx + 1];
        c[1][0][0] = p[nxy], c[1][0][1] = p[nxy + 1], c[1][1][0] = p[nxy + nx];
        c[1][1][1] = p[nxy + nx + 1];
      } else {
        for (int dz = 0; dz < 2; ++dz)
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) c[dz][dy][dx] = sample(i + dx, j + dy, k + dz);
      }
      // x, then y, then z: with t = 0 on an axis the far taps get weight 0 exactly.
      double cy[2][2];
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          cy[dz][dy] = c[dz][dy][0] + tx * (c[dz][dy][1] - c[dz][dy][0]);
      const double c0 = cy[0][0] + ty * (cy[0][1] - cy[0][0]);
      const double c1 = cy[1][0] + ty * (cy[1][1] - cy[1][0]);
      return static_cast<float>(c0 + tz * (c1 - c0));
    }
    case Interpolation::CatmullRom: {
      const double fx = fastFloor(ijk.x), fy = fastFloor(ijk.y), fz = fastFloor(ijk.z);
      const std::int64_t i = std::int64_t(fx), j = std::int64_t(fy), k = std::int64_t(fz);
      double wx[4], wy[4], wz[4];
      catmullRom(ijk.x - fx, wx);
      catmullRom(ijk.y - fy, wy);
      catmullRom(ijk.z - fz, wz);
      // Away from the lattice's faces the 4x4x4 taps are read straight from
      // memory; at the faces through sample() (0 outside). Same sums either way.
      const bool interior =
          i >= 1 && j >= 1 && k >= 1 && i + 2 < dims_[0] && j + 2 < dims_[1] && k + 2 < dims_[2];
      const std::int64_t nx = dims_[0], nxy = dims_[0] * dims_[1];
      const float* base =
          interior ? values_->data() + (i - 1) + nx * (j - 1) + nxy * (k - 1) : nullptr;
      double sum = 0.0;
      for (int dz = 0; dz < 4; ++dz) {
        if (wz[dz] == 0.0) continue;
        double sy = 0.0;
        for (int dy = 0; dy < 4; ++dy) {
          if (wy[dy] == 0.0) continue;
          double sx = 0.0;
          if (interior) {
            const float* line = base + nx * dy + nxy * dz;
            for (int dx = 0; dx < 4; ++dx)
              if (wx[dx] != 0.0) sx += wx[dx] * line[dx];
          } else {
            for (int dx = 0; dx < 4; ++dx)
              if (wx[dx] != 0.0) sx += wx[dx] * sample(i + dx - 1, j + dy - 1, k + dz - 1);
          }
          sy += wy[dy] * sx;
        }
        sum += wz[dz] * sy;
      }
      // The cubic overshoots at steps (ringing); densities stay in [0, 1].
      return static_cast<float>(std::clamp(sum, 0.0, 1.0));
    }
  }
  return 0.0f;
}

float SampledField::at(const Vec3& world) const {
  return atIndex(Vec3(indexFromWorld_ * glm::dvec4(world, 1.0)));
}

void SampledField::row(const Vec3& p0, const Vec3& step, int n, float* out) const {
  const Vec3 i0(indexFromWorld_ * glm::dvec4(p0, 1.0));
  const Vec3 di(glm::dmat3(indexFromWorld_) * step);
  // A row along the lattice itself (the dataset's own grid): every point
  // snaps to a sample, and every interpolation returns the sample there, so
  // copy them (what atIndex would return, bit for bit, at memory speed).
  const Vec3 r(snap(i0.x), snap(i0.y), snap(i0.z));
  if (std::abs(di.x - 1.0) < 1e-12 && std::abs(di.y) < 1e-12 && std::abs(di.z) < 1e-12 &&
      r.x == std::floor(r.x) && r.y == std::floor(r.y) && r.z == std::floor(r.z) &&
      std::abs(i0.x - r.x) < 1e-9 && std::abs(i0.y - r.y) < 1e-9 && std::abs(i0.z - r.z) < 1e-9 &&
      n <= 4096) {
    const std::int64_t i = std::int64_t(r.x), j = std::int64_t(r.y), k = std::int64_t(r.z);
    if (j < 0 || k < 0 || j >= dims_[1] || k >= dims_[2]) {
      std::fill(out, out + n, 0.0f);
      return;
    }
    const float* line = values_->data() + dims_[0] * (j + dims_[1] * k);
    for (int q = 0; q < n; ++q) {
      const std::int64_t x = i + q;
      out[q] = x >= 0 && x < dims_[0] ? line[x] : 0.0f;
    }
    return;
  }
  for (int i = 0; i < n; ++i) out[i] = atIndex(i0 + di * double(i));
}

std::optional<Grid> SampledField::lattice() const {
  Grid g;
  if (!gridFromMatrix(dims_, worldFromIndex_, g, 1e-6).empty()) return std::nullopt;
  return g;
}

}  // namespace vs
