// Capsules: points within `radius` of a segment (the scene's "segment"), and
// polylines, the union of the capsules of consecutive points.
#pragma once

#include <algorithm>
#include <vector>

#include "volsample/shapes/shape.h"

namespace vs {

struct RoundSolid;  // shapes/round_solid.h

class Capsule final : public ShapeImpl<Capsule> {
 public:
  /// Throws vs::Error when a and b coincide, on a non-positive radius or non-finite input.
  Capsule(const Vec3& a, const Vec3& b, double radius);

  const Vec3& a() const { return a_; }
  Vec3 b() const { return a_ + length_ * axis_; }
  const Vec3& axis() const { return axis_; }  // unit, a -> b
  double length() const { return length_; }
  double radius() const { return radius_; }

  double sdf(const Vec3& p) const { return sdfLanes(p.x, p.y, p.z); }
  /// sdf() for D = double or a SIMD pack of doubles (the density models'
  /// inlined loops, shapes/inlined.h), in glm's order of operations (dot: (x + y) + z) and
  /// std::clamp's (max then min, equal for every non-NaN input), so every lane
  /// equals sdf() bit for bit.
  template <class D>
  D sdfLanes(const D& x, const D& y, const D& z) const {
    using std::max, std::min, std::sqrt;
    const D wx = x - D(a_.x), wy = y - D(a_.y), wz = z - D(a_.z);
    const D ax(axis_.x), ay(axis_.y), az(axis_.z);
    const D s = min(max(wx * ax + wy * ay + wz * az, D(0.0)), D(length_));
    const D vx = wx - s * ax, vy = wy - s * ay, vz = wz - s * az;
    return sqrt(vx * vx + vy * vy + vz * vz) - D(radius_);
  }
  /// Classes: 0 {Tube, radius} where the axial parameter is within [0, L],
  /// 1 {Sphere, radius} beyond the ends; the distance is the signed distance.
  EntityHit entity(const Vec3& p) const {
    Vec3 w = p - a_;
    double s = glm::dot(w, axis_);
    double sc = std::clamp(s, 0.0, length_);
    return {sc == s ? 0 : 1, glm::length(w - sc * axis_) - radius_};
  }

  // The inlined kernel (shapes/inlined.h): sdfLanes(), entity() and these.
  // The tube / end-ball choice stays per voxel (entity()) under the paper model.
  static constexpr EntityLanes kEntityLanes = EntityLanes::Scalar;
  RoundSolid roundSolid() const;  // the segment a -> b of the radius
  int inlinedKernel() const override;

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside; Tube{rho, radius} when the ball's axial extent lies within
  /// [0, L]; Sphere{|p - end|, radius} when it lies beyond an end plane; else Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 a_, axis_;
  double length_, radius_;
};

class Polyline final : public ShapeImpl<Polyline> {
 public:
  /// At least 2 points, no two consecutive ones equal; throws vs::Error otherwise.
  Polyline(const std::vector<Vec3>& points, double radius);

  double radius() const { return radius_; }
  size_t segmentCount() const { return segs_.size(); }

  /// Exact: the minimum over the capsules (pruned by a bounding-box hierarchy).
  double sdf(const Vec3& p) const { return segs_[nearestSegment(p)].sdf(p); }
  /// The nearest capsule's hit: 0 {Tube, radius}, 1 {Sphere, radius}.
  EntityHit entity(const Vec3& p) const { return segs_[nearestSegment(p)].entity(p); }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Outside / Inside; when only one capsule reaches the ball, that capsule's
  /// answer; else Complex.
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  struct Node {
    Aabb box;       // of the capsules below, dilated by the radius
    int left = -1;  // children, or -1 for a leaf
    int right = -1;
    int first = 0;  // leaf: segments [first, first + count) of order_
    int count = 0;
  };
  size_t nearestSegment(const Vec3& p) const;
  // Calls visit(segment) for every capsule whose box is within `reach` of p.
  template <class Visit>
  void forNear(const Vec3& p, double reach, const Visit& visit) const;
  int build(int first, int count, std::vector<Vec3>& centers);

  std::vector<Capsule> segs_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  double radius_;
};

}  // namespace vs
