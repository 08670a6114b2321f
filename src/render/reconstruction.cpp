#include "volsample/render/reconstruction.h"

#include <oneapi/tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <functional>

#include "crease_model.h"
#include "cubic_weights.h"
#include "robust_gradient.h"
#include "volsample/core/error.h"
#include "volsample/core/registry.h"
#include "volsample/render/coverage.h"

namespace vs {

namespace {
constexpr ReconstructionInfo kReconstructions[] = {
    {Reconstruction::Trilinear, "trilinear"},
    {Reconstruction::Cubic, "cubic"},
    {Reconstruction::Distance, "distance"},
    {Reconstruction::Creases, "creases"},
};
}  // namespace

std::span<const ReconstructionInfo> reconstructionInfos() { return kReconstructions; }

std::string_view reconstructionName(Reconstruction r) {
  for (const ReconstructionInfo& e : kReconstructions)
    if (e.kind == r) return e.name;
  return "?";
}

Reconstruction parseReconstruction(std::string_view name) {
  return findByName(kReconstructions, name, "reconstruction").kind;
}

namespace {

// In place: samples -> coefficients of the interpolating cubic B-spline on one
// line of n values `stride` apart (Unser's recursive filter, pole sqrt(3) - 2).
// The line's ends continue as constants (the padding holds the field beyond
// the grid, which stays constant outside it), so both initial values are the
// constant-signal ones.
void prefilterLine(float* p, std::int64_t n, std::int64_t stride) {
  const double z = std::sqrt(3.0) - 2.0;
  std::vector<double> c(static_cast<std::size_t>(n));
  double prev = double(p[0]) / (1.0 - z);
  c[0] = prev;
  for (std::int64_t i = 1; i < n; ++i) c[std::size_t(i)] = prev = double(p[i * stride]) + z * prev;
  double next = -z / (1.0 - z) * c[std::size_t(n - 1)];
  p[(n - 1) * stride] = float(6.0 * next);
  for (std::int64_t i = n - 2; i >= 0; --i) {
    next = z * (next - c[std::size_t(i)]);
    p[i * stride] = float(6.0 * next);
  }
}

void prefilter(std::vector<float>& a, std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  using tbb::blocked_range;
  tbb::parallel_for(blocked_range<std::int64_t>(0, nz), [&](const blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k < r.end(); ++k) {
      for (std::int64_t j = 0; j < ny; ++j)
        prefilterLine(&a[std::size_t(nx * (j + ny * k))], nx, 1);
      for (std::int64_t i = 0; i < nx; ++i) prefilterLine(&a[std::size_t(i + nx * ny * k)], ny, nx);
    }
  });
  tbb::parallel_for(blocked_range<std::int64_t>(0, ny), [&](const blocked_range<std::int64_t>& r) {
    for (std::int64_t j = r.begin(); j < r.end(); ++j)
      for (std::int64_t i = 0; i < nx; ++i) prefilterLine(&a[std::size_t(i + nx * j)], nz, nx * ny);
  });
}

}  // namespace

ReconstructedField::ReconstructedField(const Volume& volume, Reconstruction kind,
                                       const DensityTable* profile)
    : volume_(&volume),
      kind_(kind == Reconstruction::Creases ? Reconstruction::Distance : kind),
      H_(profile) {
  const bool creases = kind == Reconstruction::Creases;
  if (kind_ == Reconstruction::Distance && !H_)
    throw Error("distance reconstruction: no density profile");
  if (kind_ == Reconstruction::Trilinear) return;
  const Grid& g = volume.grid();
  const std::int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  px_ = nx + 2 * kPad, py_ = ny + 2 * kPad, pz_ = nz + 2 * kPad;
  // The field per voxel: the density, or minus its inverted distance.
  std::function<float(double)> map = [](double d) { return float(d); };
  if (kind_ == Reconstruction::Distance) {
    const ProfileInverse inv(*H_);
    sMax_ = std::max(std::abs(H_->x0()), std::abs(H_->x1()));
    // A table over the stored values (uint8, uint16); float32 inverts each.
    const int levels = volume.dtype() == DType::UInt8    ? 256
                       : volume.dtype() == DType::UInt16 ? 65536
                                                         : 0;
    for (int q = 0; q < levels; ++q)
      inverse_.push_back(float(-inv.distance(double(q) / double(levels - 1))));
    if (levels)
      map = [this, levels](double d) {
        return inverse_[std::size_t(std::lround(d * double(levels - 1)))];
      };
    else
      map = [inv](double d) { return float(-inv.distance(d)); };
  }
  outside_ = map(0.0);
  smoothNormals_ = volume.dtype() != DType::Float32;
  fitNormals_ = volume.dtype() == DType::UInt8;
  std::vector<float>& a = kind_ == Reconstruction::Distance ? samples_ : coef_;
  a.assign(std::size_t(px_ * py_ * pz_), outside_);
  tbb::parallel_for(std::int64_t(0), nz, [&](std::int64_t k) {
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i)
        a[std::size_t((i + kPad) + px_ * ((j + kPad) + py_ * (k + kPad)))] =
            map(volume.density(g.linear(i, j, k)));
  });
  if (kind_ != Reconstruction::Distance) prefilter(coef_, px_, py_, pz_);
  if (creases) {
    crease_ = std::make_shared<const CreaseModel>(samples_, px_, py_, kPad, g.dims.data(),
                                                  creaseParams(volume.dtype()));
  }
}

CreaseParams ReconstructedField::creaseParams(DType dtype) const {
  CreaseParams p;
  // Exact distances (float32) fit their faces' planes tightly; 8-bit ones
  // within their rounding.
  if (dtype == DType::Float32) p.fitTol = 0.003, p.refitCurvTol = 0.002;
  if (dtype == DType::UInt8) {
    p.kink = 0.15, p.fitTol = 0.04, p.envTol = 0.05, p.mergeTol = 0.05, p.normTol = 0.05;
    // 8-bit rounding alone gives flat faces curvatures of a few hundredths.
    p.minCurvature = 0.04, p.quadraticGain = 1.2, p.curvedOffSide = false;
  }
  {
    // Trusted where one step of the stored value moves s by under 0.03 voxel
    // (float32: a step of 1e-5, the profile table's own flat tails).
    const double step = dtype == DType::UInt8    ? 1.0 / 255.0
                        : dtype == DType::UInt16 ? 1.0 / 65535.0
                                                 : 1e-5;
    const double maxDs = 0.03;
    double lim = sMax_;
    for (double s = 0.0; s < sMax_; s += 0.01) {
      const double slope = std::min(profileAt(-s - 0.01) - profileAt(-s + 0.01),
                                    profileAt(s - 0.01) - profileAt(s + 0.01)) /
                           0.02;
      if (!(step / slope < maxDs)) {
        lim = s;
        break;
      }
    }
    p.valid = std::min(lim, sMax_ - 1e-3);
  }
  const Grid& grid = volume_->grid();
  p.metric = Vec3(grid.voxelUnit()) / grid.spacing;
  return p;
}

float ReconstructedField::raw(const std::vector<float>& a, std::int64_t i, std::int64_t j,
                              std::int64_t k) const {
  return a[std::size_t((i + kPad) + px_ * ((j + kPad) + py_ * (k + kPad)))];
}

namespace {
bool inDomain(const Vec3& c, const Grid& g) {
  return c.x >= -1.0 && c.y >= -1.0 && c.z >= -1.0 && c.x <= double(g.dims[0]) &&
         c.y <= double(g.dims[1]) && c.z <= double(g.dims[2]);
}
}  // namespace

double ReconstructedField::value(const Vec3& c) const {
  if (!inDomain(c, volume_->grid())) return outside_;
  const Vec3 f = glm::floor(c);
  double crease;
  if (crease_ && crease_->findInCell(std::int64_t(f.x), std::int64_t(f.y), std::int64_t(f.z), c,
                                     &crease, nullptr))
    return crease;
  double w[3][4], dw[3][4];
  const bool cr = kind_ == Reconstruction::Distance;
  const std::vector<float>& cf = cr ? samples_ : coef_;
  for (int a = 0; a < 3; ++a)
    cr ? catmullRomWeights(c[a] - f[a], w[a], dw[a]) : bsplineWeights(c[a] - f[a], w[a], dw[a]);
  const auto i0 = static_cast<std::int64_t>(f.x) - 1, j0 = static_cast<std::int64_t>(f.y) - 1,
             k0 = static_cast<std::int64_t>(f.z) - 1;
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    double plane = 0.0;
    for (int j = 0; j < 4; ++j) {
      const float* row =
          &cf[std::size_t((i0 + kPad) + px_ * ((j0 + j + kPad) + py_ * (k0 + k + kPad)))];
      plane +=
          (row[0] * w[0][0] + row[1] * w[0][1] + row[2] * w[0][2] + row[3] * w[0][3]) * w[1][j];
    }
    sum += plane * w[2][k];
  }
  return sum;
}

Vec3 ReconstructedField::gradient(const Vec3& c) const {
  if (!inDomain(c, volume_->grid())) return Vec3(0.0);
  const Vec3 f = glm::floor(c);
  double crease;
  Vec3 creaseGradient;
  if (crease_ && crease_->findInCell(std::int64_t(f.x), std::int64_t(f.y), std::int64_t(f.z), c,
                                     &crease, &creaseGradient))
    return creaseGradient;
  if (kind_ == Reconstruction::Distance && fitNormals_) {
    // 8-bit rounding: the robust plane through the 5^3 voxels around c
    // (robust_gradient.h); the padding (3 a side) holds its reach.
    const auto i = static_cast<std::int64_t>(f.x) - 2, j = static_cast<std::int64_t>(f.y) - 2,
               k = static_cast<std::int64_t>(f.z) - 2;
    return fitPlaneGradient(
        &samples_[std::size_t((i + kPad) + px_ * ((j + kPad) + py_ * (k + kPad)))], px_, px_ * py_,
        c - f, sMax_ - 1e-6);
  }
  double w[3][4], dw[3][4];
  // The distance field's normals: Catmull-Rom's gradient where the voxels are
  // exact (float32), the B-spline approximant's where they are rounded: its
  // wider, positive weights average the rounding (the distance is nearly
  // linear, so the approximant's smoothing bias is tiny).
  const bool cr = kind_ == Reconstruction::Distance && !smoothNormals_;
  const std::vector<float>& cf = kind_ == Reconstruction::Distance ? samples_ : coef_;
  for (int a = 0; a < 3; ++a)
    cr ? catmullRomWeights(c[a] - f[a], w[a], dw[a]) : bsplineWeights(c[a] - f[a], w[a], dw[a]);
  const auto i0 = static_cast<std::int64_t>(f.x) - 1, j0 = static_cast<std::int64_t>(f.y) - 1,
             k0 = static_cast<std::int64_t>(f.z) - 1;
  Vec3 g(0.0);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j) {
      const float* row =
          &cf[std::size_t((i0 + kPad) + px_ * ((j0 + j + kPad) + py_ * (k0 + k + kPad)))];
      double v = 0.0, dv = 0.0;
      for (int i = 0; i < 4; ++i) v += row[i] * w[0][i], dv += row[i] * dw[0][i];
      g.x += dv * w[1][j] * w[2][k];
      g.y += v * dw[1][j] * w[2][k];
      g.z += v * w[1][j] * dw[2][k];
    }
  return g;
}

double ReconstructedField::level(double tau) const {
  if (kind_ != Reconstruction::Distance) return tau;
  return -ProfileInverse(*H_).distance(tau);
}

bool ReconstructedField::creaseEdge(const Vec3& ijk, Vec3* point, Vec3* direction,
                                    Vec3* faceGradients) const {
  return crease_ && crease_->edgeAt(ijk, point, direction, faceGradients);
}

double ReconstructedField::marchDensity(const Vec3& c, bool creases) const {
  // H decreasing and the trilinear distance at least its smallest corner: the
  // result never exceeds the cell's largest voxel density (the skip grid's
  // bound), except in a crease cell.
  if (!inDomain(c, volume_->grid())) return profileAt(-outside_);
  // Most samples of a render come here: the floor is taken once for the
  // trilinear distance and the crease cell alike.
  const Vec3 f = glm::floor(c);
  const auto i = static_cast<std::int64_t>(f.x), j = static_cast<std::int64_t>(f.y),
             k = static_cast<std::int64_t>(f.z);
  const double u = c.x - f.x, v = c.y - f.y, w = c.z - f.z;
  const float* p = &samples_[std::size_t((i + kPad) + px_ * ((j + kPad) + py_ * (k + kPad)))];
  const std::int64_t sy = px_, sz = px_ * py_;
  const double x00 = p[0] + u * (p[1] - p[0]), x10 = p[sy] + u * (p[sy + 1] - p[sy]);
  const double x01 = p[sz] + u * (p[sz + 1] - p[sz]),
               x11 = p[sz + sy] + u * (p[sz + sy + 1] - p[sz + sy]);
  const double y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
  const double t = y0 + w * (y1 - y0);
  // The crease model only near the surface: a crease cell has a corner
  // within 0.9 voxel of it, and its envelope departs from the trilinear
  // distance by a few tenths; 1.5 voxels out, a sample is no crossing, and as
  // a near miss it covers nothing (most march samples are there).
  double crease;
  if (creases && crease_ && std::abs(t) < 1.5 && crease_->findInCell(i, j, k, c, &crease, nullptr))
    return profileAt(-crease);
  return profileAt(-t);
}

}  // namespace vs
