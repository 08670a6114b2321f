// Boolean combinations of solids with set semantics.
#pragma once

#include <vector>

#include "volsample/shapes/shape.h"

namespace vs {

class CsgShape final : public ShapeImpl<CsgShape> {
 public:
  /// Difference is the first child minus the union of the others. Throws
  /// vs::Error without children or with a null child.
  CsgShape(CsgOp op, std::vector<ShapePtr> children);

  CsgOp op() const { return op_; }
  const std::vector<ShapePtr>& children() const { return children_; }

  /// min / max / max(a, -min(rest)): a bound with the true sign, exact outside a
  /// union and inside an intersection.
  double sdf(const Vec3& p) const;
  /// Classes: the children's, concatenated. The hit is that of the child that
  /// decides the sdf; a subtracted child's signed distances are negated.
  EntityHit entity(const Vec3& p) const;

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override { return classes_; }
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  // Decides the sdf: the child index and its distance.
  int decisive(const Vec3& p, double& d) const;

  CsgOp op_;
  std::vector<ShapePtr> children_;
  std::vector<int> classOffset_;
  std::vector<EntityClass> classes_;
  std::vector<bool> flip_;  // per class: negate the distance (subtracted signed kinds)
};

}  // namespace vs
