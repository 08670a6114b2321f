// A shape moved, rotated and uniformly scaled: world = rotation * (scale * local)
// + translation. Rigid motions with uniform scale keep distances exact (times scale).
#pragma once

#include <vector>

#include "volsample/shapes/shape.h"

namespace vs {

/// Rotation by Euler angles in degrees, XYZ order: first about the world x axis
/// by deg.x, then about world y by deg.y, then about world z by deg.z, i.e.
/// R = Rz(deg.z) * Ry(deg.y) * Rx(deg.x) (right-hand rule for positive angles).
Mat3 rotationFromEulerDeg(const Vec3& deg);
/// Rotation by `deg` degrees about `axis` (right-hand rule); throws vs::Error on a
/// zero or non-finite axis or a non-finite angle.
Mat3 rotationFromAxisAngle(const Vec3& axis, double deg);

class TransformedShape final : public ShapeImpl<TransformedShape> {
 public:
  /// Throws vs::Error on a null child, a rotation that is not orthonormal, a
  /// non-finite translation or a non-positive scale.
  TransformedShape(ShapePtr child, const Mat3& rotation, const Vec3& translation,
                   double scale = 1.0);

  const ShapePtr& child() const { return child_; }
  Vec3 toLocal(const Vec3& p) const { return (rotT_ * (p - translation_)) * invScale_; }
  Vec3 toWorld(const Vec3& q) const { return rotation_ * (scale_ * q) + translation_; }

  double sdf(const Vec3& p) const { return scale_ * child_->signedDistance(toLocal(p)); }
  /// The child's hit with the distance scaled; classes are the child's with
  /// lengths (radii, thicknesses) scaled and angles kept.
  EntityHit entity(const Vec3& p) const {
    EntityHit h = child_->nearestEntity(toLocal(p));
    h.distance *= scale_;
    return h;
  }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override { return classes_; }
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  /// The child's triangles moved to the world (turned round under a
  /// reflection, so they stay outward); false when the child has none.
  bool boundaryTriangles(TriangleList& out) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  ShapePtr child_;
  Mat3 rotation_, rotT_;
  Vec3 translation_;
  double scale_, invScale_;
  std::vector<EntityClass> classes_;
};

}  // namespace vs
