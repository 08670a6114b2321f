// Oriented solid box: six faces, twelve right-angle edges, eight corners.
#pragma once

#include <algorithm>
#include <cmath>

#include "volsample/shapes/shape.h"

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

  double sdf(const Vec3& p) const { return sdfLanes(p.x, p.y, p.z); }
  /// Classes: 0 {SolidFace}, 1 {SolidEdge, pi/2}, 2 {SolidVertex, 0}. The number
  /// of axes on which p is beyond the box picks face, edge or corner.
  EntityHit entity(const Vec3& p) const {
    double q[3];
    offsetsLanes(p.x, p.y, p.z, q);
    return entityFromOffsets(q[0], q[1], q[2]);
  }

  // The queries above for D = double or a SIMD pack of doubles (the density
  // models' inlined loops, shapes/inlined.h): one definition, so every lane
  // equals sdf() / entity() bit for bit. D needs +, -, * and abs, min, max,
  // sqrt found by argument-dependent lookup with std::'s semantics
  // (max(a, b) = a < b ? b : a, min(a, b) = b < a ? b : a).

  /// q = |toLocal(p)| - halfExtents: how far p is beyond each pair of faces.
  template <class D>
  void offsetsLanes(const D& x, const D& y, const D& z, D q[3]) const {
    using std::abs;
    const D vx = x - D(center_.x), vy = y - D(center_.y), vz = z - D(center_.z);
    for (int a = 0; a < 3; ++a)  // rotT_ * v in glm's order
      q[a] = abs(D(rotT_[0][a]) * vx + D(rotT_[1][a]) * vy + D(rotT_[2][a]) * vz) - D(half_[a]);
  }
  template <class D>
  D sdfLanes(const D& x, const D& y, const D& z) const {
    using std::max, std::min, std::sqrt;
    D q[3];
    offsetsLanes(x, y, z, q);
    const D zero(0.0);
    const D inside = min(max(q[0], max(q[1], q[2])), zero);
    const D ox = max(q[0], zero), oy = max(q[1], zero), oz = max(q[2], zero);
    return sqrt(ox * ox + oy * oy + oz * oz) + inside;  // glm::length's order
  }
  static EntityHit entityFromOffsets(double qx, double qy, double qz) {
    const int beyond = int(qx > 0.0) + int(qy > 0.0) + int(qz > 0.0);
    if (beyond <= 1) return {0, std::max(qx, std::max(qy, qz))};
    const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0), oz = std::max(qz, 0.0);
    return {beyond - 1, std::sqrt(ox * ox + oy * oy + oz * oz)};
  }

  // The inlined kernel (shapes/inlined.h): sdfLanes(), entity(), the two
  // steps above for the paper model's blocks, and these (not round: no roundSolid()).
  static constexpr EntityLanes kEntityLanes = EntityLanes::Offsets;
  int inlinedKernel() const override;

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override;
  /// Inside / Outside; Plane when the ball crosses exactly one face plane and is
  /// inside the other five half-spaces; Slab when it crosses both planes of one
  /// axis and is inside the other four; else Complex.
  ShapePtr movedNatively(const Mat3& rotation, const Vec3& translation) const override;
  /// Its 12 triangles (two per face), outward.
  bool boundaryTriangles(TriangleList& out) const override;
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;

 private:
  Vec3 center_, half_;
  Mat3 rot_, rotT_;
};

}  // namespace vs
