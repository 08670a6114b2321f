// Reconstruction of a vs::Volume at arbitrary world positions: the continuous
// scalar field the discrete ray tracer thresholds (Sec. 3, Fig. 4) and whose
// gradient gives normals.
//
// Voxels outside the grid read as 0, so a solid cut by the grid's faces is
// closed there and every field value is defined everywhere; the field is zero
// outside the index box [-1, dims] (domainIndex()).
//
// Gradient estimators (GradientMethod), all returning dD/dworld:
//   Central     the paper's: central differences of six trilinear samples one
//               voxel away along each axis (Sec. 3, after Hoehne & Bernstein).
//   CatmullRom  analytic gradient of the tricubic Catmull-Rom interpolant
//               (4x4x4 voxels): interpolating, C1, exact for quadratics, so
//               it follows the smooth filtered profile more closely.
//   BSpline     analytic gradient of the tricubic uniform B-spline
//               approximant (4x4x4): smooths, so quantization noise of uint8
//               voxels is averaged over a larger neighbourhood (the "larger
//               neighbourhood" the paper's Sec. 4 suggests).
#pragma once

#include <cstdint>

#include "volsample/core/grid.h"
#include "volsample/core/volume.h"

namespace vs {

enum class GradientMethod { Central, CatmullRom, BSpline };

class VolumeSampler {
 public:
  /// Keeps a reference: the volume must outlive the sampler. Densities are read
  /// in the stored type (no float copy): uint8 / 255, uint16 / 65535, float32.
  explicit VolumeSampler(const Volume& volume);

  const Grid& grid() const { return grid_; }
  const Volume& volume() const { return *volume_; }

  /// One voxel's density, 0 outside the grid.
  double voxel(std::int64_t i, std::int64_t j, std::int64_t k) const;

  /// Trilinear density at a fractional voxel index (Fig. 4's Trilinear_Interpolate).
  double atIndex(const Vec3& ijk) const;
  /// Trilinear density at a world position.
  double at(const Vec3& world) const { return atIndex(indexOf(world)); }

  /// Tricubic density (Catmull-Rom, interpolating; or the B-spline
  /// approximant) over 4x4x4 voxels at a fractional voxel index.
  double cubicAtIndex(const Vec3& ijk, bool bspline = false) const;
  double cubicAt(const Vec3& world, bool bspline = false) const {
    return cubicAtIndex(indexOf(world), bspline);
  }

  /// Gradient dD/dworld at a world position by the chosen estimator.
  Vec3 gradient(const Vec3& world, GradientMethod method) const;
  Vec3 gradientCentral(const Vec3& world) const;
  Vec3 gradientCubic(const Vec3& world, bool bspline) const;

  /// The index-space box outside which the field is exactly 0: [-1, dims].
  Aabb domainIndex() const;

 private:
  template <class T>
  double trilinear(const T* data, const Vec3& ijk) const;
  // grid_.indexFromWorld with its axis test made once (this is per sample).
  Vec3 indexOf(const Vec3& world) const {
    return aligned_ ? (world - grid_.origin) / grid_.spacing : grid_.indexFromWorld(world);
  }

  const Volume* volume_;
  Grid grid_;
  bool aligned_;
  std::int64_t nx_, ny_, nz_;
  double scale_;  // stored value -> density
};

}  // namespace vs
