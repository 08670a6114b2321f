// Vector math for volsample: thin aliases over glm (double precision for geometry).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/glm.hpp>

namespace vs {

using Vec3 = glm::dvec3;
using Vec2 = glm::dvec2;
using Mat3 = glm::dmat3;
using Index3 = std::array<long long, 3>;

inline constexpr double kPi = 3.14159265358979323846;

/// Axis-aligned bounding box in world units. An empty box has lo > hi.
struct Aabb {
  Vec3 lo{std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity()};

  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  void expand(const Vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void expand(const Aabb& b) {
    lo = glm::min(lo, b.lo);
    hi = glm::max(hi, b.hi);
  }
  Aabb dilated(double r) const { return {lo - Vec3(r), hi + Vec3(r)}; }
};

/// The slab test: narrows [t0, t1] to where origin + t dir lies in `box`.
/// False when the ray runs parallel to a face and outside it; otherwise the
/// caller compares t0 and t1 (an empty range is t0 > t1).
inline bool clipToBox(const Vec3& origin, const Vec3& dir, const Aabb& box, double& t0,
                      double& t1) {
  for (int a = 0; a < 3; ++a) {
    if (dir[a] == 0.0) {
      if (origin[a] < box.lo[a] || origin[a] > box.hi[a]) return false;
      continue;
    }
    double ta = (box.lo[a] - origin[a]) / dir[a], tb = (box.hi[a] - origin[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return true;
}

inline bool allFinite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace vs
