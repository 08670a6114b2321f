// What the shape test files share: a seeded random source of points and
// directions, and an L-shaped polygon.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "volsample/shapes/all.h"

namespace vs::test {

class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen_); }
  Vec3 unit() {
    std::normal_distribution<double> n;
    Vec3 v(n(gen_), n(gen_), n(gen_));
    return glm::normalize(v);
  }
  Vec3 inBox(const Aabb& b) {
    return {uniform(b.lo.x, b.hi.x), uniform(b.lo.y, b.hi.y), uniform(b.lo.z, b.hi.z)};
  }
  Vec3 inBall(double r) { return unit() * (r * std::cbrt(uniform(0.0, 1.0))); }

 private:
  std::mt19937_64 gen_;
};

/// An L-shaped hexagon (one reflex vertex) in the plane z.
inline std::vector<Vec3> lShape(double z = 0.0) {
  return {{0, 0, z}, {2, 0, z}, {2, 1, z}, {1, 1, z}, {1, 2, z}, {0, 2, z}};
}

}  // namespace vs::test
