#include "volsample/shapes/box.h"

#include <fmt/format.h>

#include <limits>

#include "volsample/shapes/common.h"
#include "volsample/shapes/inlined.h"

namespace vs {

Box::Box(const Vec3& center, const Vec3& halfExtents, const Mat3& rotation)
    : center_(center), half_(halfExtents), rot_(rotation), rotT_(glm::transpose(rotation)) {
  detail::requireFinite(center, "center");
  detail::requireFinite(halfExtents, "half extents");
  for (int a = 0; a < 3; ++a) {
    if (!(halfExtents[a] > 0.0))
      throw Error(fmt::format("box size must be positive on every axis (got {}, {}, {})",
                              2 * halfExtents.x, 2 * halfExtents.y, 2 * halfExtents.z));
  }
  detail::requireOrthonormal(rotation, "rotation");
}

Box Box::fromMinMax(const Vec3& lo, const Vec3& hi) {
  detail::requireFinite(lo, "min");
  detail::requireFinite(hi, "max");
  static constexpr const char* kAxis = "xyz";
  for (int a = 0; a < 3; ++a) {
    if (!(hi[a] > lo[a]))
      throw Error(fmt::format("box max.{0} must exceed min.{0} (got min {1}, max {2})", kAxis[a],
                              lo[a], hi[a]));
  }
  return Box(0.5 * (lo + hi), 0.5 * (hi - lo));
}

int Box::inlinedKernel() const { return inlinedIndex<Box>(); }

Aabb Box::bounds() const {
  // Half-extent along world axis i: sum over local axes of |R_ia| e_a.
  Vec3 e(0.0);
  for (int a = 0; a < 3; ++a) e += glm::abs(rot_[a]) * half_[a];
  return {center_ - e, center_ + e};
}

std::vector<EntityClass> Box::entityClasses() const {
  return {{EntityKind::SolidFace, 0.0, 0.0},
          {EntityKind::SolidEdge, kPi / 2, 0.0},
          {EntityKind::SolidVertex, 0.0, 0.0}};
}

LocalShape Box::localShape(const Vec3& p, double r) const {
  double d = sdf(p);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  Vec3 q = toLocal(p);
  // Signed distances to the two planes of each axis; a plane the ball does not
  // lie fully inside of is "reached".
  int reached = 0, axes[6];
  double dists[6];
  for (int a = 0; a < 3; ++a) {
    for (int s = 0; s < 2; ++s) {
      double dist = (s == 0 ? q[a] : -q[a]) - half_[a];
      if (dist > -r) {
        axes[reached] = a;
        dists[reached++] = dist;
      }
    }
  }
  if (reached == 1) return {LocalShape::Kind::Plane, dists[0]};
  if (reached == 2 && axes[0] == axes[1])
    return {LocalShape::Kind::Slab, std::abs(q[axes[0]]) - half_[axes[0]], 2.0 * half_[axes[0]]};
  if (reached == 2) return {LocalShape::Kind::Wedge, dists[0], dists[1]};  // one edge
  if (reached == 3 && axes[0] != axes[1] && axes[1] != axes[2])            // one corner
    return {LocalShape::Kind::Corner, dists[0], dists[1], dists[2]};
  return {LocalShape::Kind::Complex};
}

void Box::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax, IntervalList& out) const {
  out.clear();
  Vec3 o = toLocal(origin), d = rotT_ * dir;
  double t0 = 0.0, t1 = tmax;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-300) {
      if (std::abs(o[a]) > half_[a]) return;
      continue;
    }
    double ta = (-half_[a] - o[a]) / d[a], tb = (half_[a] - o[a]) / d[a];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t1 > t0) out.push_back({t0, t1});
}

ShapePtr Box::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  return std::make_shared<Box>(rotation * center_ + translation, half_, rotation * rot_);
}

bool Box::boundaryTriangles(TriangleList& out) const {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) {
    const Vec3 s(i & 1 ? 1.0 : -1.0, i & 2 ? 1.0 : -1.0, i & 4 ? 1.0 : -1.0);
    c[i] = center_ + rot_ * (s * half_);
  }
  // Outward in the box's frame; a reflected frame is turned round below.
  static constexpr int kTri[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                                      {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                                      {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  const std::size_t from = out.size();
  for (const auto& t : kTri) out.push_back({c[t[0]], c[t[1]], c[t[2]]});
  detail::orientOutward(out, from);
  return true;
}

}  // namespace vs
