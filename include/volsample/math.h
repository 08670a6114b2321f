// Vector math for volsample: thin aliases over glm (double precision for geometry).
#pragma once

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

inline bool allFinite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace vs
