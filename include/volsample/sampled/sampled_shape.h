// A sampled field seen as a Shape, so a dataset is an object like any other:
// it has bounds, sits in CSG trees and goes through the voxelizer.
//
// A scan has no surface the Shape queries could describe exactly, so this
// shape answers only what the voxelizer and the CSG bounds need, soundly:
//   - bounds():  the field's support box (the field is 0 outside it);
//   - sdf():     the distance to that box outside it and 0 inside, so brick
//                culling skips bricks far outside and never takes a brick as
//                "deep inside" (filled with 1): every voxel within the box is
//                evaluated from the data. In CSG trees the min/max bounds
//                stay sound (docs/SAMPLED.md);
//   - rayIntervals(): the ray's span inside the box (a superset of where the
//                field is non-zero).
// The densities themselves come from the field (ObjectDensity's sampled leaf),
// under every model: the data are already sampled.
#pragma once

#include "volsample/sampled/field.h"
#include "volsample/shapes/shape.h"

namespace vs {

class SampledShape final : public ShapeImpl<SampledShape> {
 public:
  explicit SampledShape(SampledFieldPtr field);

  const SampledFieldPtr& field() const { return field_; }

  double sdf(const Vec3& p) const;
  EntityHit entity(const Vec3& p) const { return {0, sdf(p)}; }

  Aabb bounds() const override { return field_->bounds(); }
  /// One class, a solid face, so the paper model's surface density is 0.5.
  std::vector<EntityClass> entityClasses() const override { return {EntityClass{}}; }
  /// Outside when the ball misses the support box; otherwise Complex.
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  SampledFieldPtr field_;
};

}  // namespace vs
