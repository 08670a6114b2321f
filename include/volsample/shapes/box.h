// Oriented solid box: six faces, twelve right-angle edges, eight corners.
#pragma once

#include <algorithm>

#include "volsample/shape.h"

namespace vs {

class Box final : public ShapeImpl<Box> {
 public:
  /// `rotation`'s columns are the box's local axes in world space (orthonormal);
  /// the box is |local_a| <= halfExtents_a. Throws vs::Error on bad input.
  Box(const Vec3& center, const Vec3& halfExtents, const Mat3& rotation = Mat3(1.0));
  /// Axis-aligned box [lo, hi]; throws unless hi > lo on every axis.
  static Box fromMinMax(const Vec3& lo, const Vec3& hi);

  const Vec3& center() const { return center_; }
  const Vec3& halfExtents() const { return half_; }
  const Mat3& rotation() const { return rot_; }
  Vec3 toLocal(const Vec3& p) const { return rotT_ * (p - center_); }

  double sdf(const Vec3& p) const {
    Vec3 q = glm::abs(toLocal(p)) - half_;
    double inside = std::min(std::max(q.x, std::max(q.y, q.z)), 0.0);
    return glm::length(glm::max(q, Vec3(0.0))) + inside;
  }
  /// Classes: 0 {SolidFace}, 1 {SolidEdge, pi/2}, 2 {SolidVertex, 0}. The number
  /// of axes on which p is beyond the box picks face, edge or corner.
  EntityHit entity(const Vec3& p) const {
    Vec3 q = glm::abs(toLocal(p)) - half_;
    int beyond = int(q.x > 0.0) + int(q.y > 0.0) + int(q.z > 0.0);
    if (beyond <= 1) return {0, std::max(q.x, std::max(q.y, q.z))};
    return {beyond - 1, glm::length(glm::max(q, Vec3(0.0)))};
  }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside; Plane when the ball crosses exactly one face plane and is
  /// inside the other five half-spaces; Slab when it crosses both planes of one
  /// axis and is inside the other four; else Complex.
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_, half_;
  Mat3 rot_, rotT_;
};

}  // namespace vs
