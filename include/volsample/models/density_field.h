// What the density models ask of sampled data (a "volume" object): densities
// along a row, and the same data moved rigidly. sampled/field.h implements it,
// so models/ and the voxelizer never include sampled/ (docs/ARCHITECTURE.md).
//
// Sampled data is already a band-limited sampling of its object (Sec. 3,
// Figs. 7, 8): under every model its densities are read, not filtered again.
#pragma once

#include <memory>

#include "volsample/core/math.h"
#include "volsample/shapes/shape.h"

namespace vs {

class DensityField;
using DensityFieldPtr = std::shared_ptr<const DensityField>;

class DensityField {
 public:
  virtual ~DensityField() = default;

  /// out[i] = the density at p0 + step * i, i < n, in [0, 1].
  virtual void row(const Vec3& p0, const Vec3& step, int n, float* out) const = 0;

  /// The field after the rigid motion p -> rotation * p + translation (the
  /// samples shared), and the solid it occupies, for bounds and culling.
  struct Moved {
    DensityFieldPtr field;
    ShapePtr shape;
  };
  virtual Moved moved(const Mat3& rotation, const Vec3& translation) const = 0;

 protected:
  DensityField() = default;
  DensityField(const DensityField&) = default;
  DensityField& operator=(const DensityField&) = default;
};

}  // namespace vs
