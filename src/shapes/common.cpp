#include "volsample/shapes/common.h"

#include <fmt/format.h>

#include <limits>

namespace vs::detail {

void requireFinite(const Vec3& v, std::string_view what) {
  if (!allFinite(v)) throw Error(fmt::format("non-finite number in {}", what));
}

void requireFinite(double x, std::string_view what) {
  if (!std::isfinite(x)) throw Error(fmt::format("non-finite number in {}", what));
}

void requirePositive(double x, std::string_view what) {
  requireFinite(x, what);
  if (!(x > 0.0)) throw Error(fmt::format("{} must be positive (got {})", what, x));
}

void requireNonNegative(double x, std::string_view what) {
  requireFinite(x, what);
  if (!(x >= 0.0)) throw Error(fmt::format("{} must be >= 0 (got {})", what, x));
}

Vec3 requireDirection(const Vec3& v, std::string_view what) {
  requireFinite(v, what);
  double len = glm::length(v);
  if (!(len > 0.0) || !std::isfinite(len)) throw Error(fmt::format("{} has zero length", what));
  return v / len;
}

void requireOrthonormal(const Mat3& m, std::string_view what) {
  for (int c = 0; c < 3; ++c) requireFinite(m[c], what);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double expect = i == j ? 1.0 : 0.0;
      if (std::abs(glm::dot(m[i], m[j]) - expect) > 1e-6)
        throw Error(fmt::format("{} is not orthonormal", what));
    }
  }
}

void orthonormalFrame(const Vec3& n, Vec3& u, Vec3& v) {
  // Cross with the world axis least aligned with n, so the result is well conditioned.
  Vec3 a = std::abs(n.x) <= std::abs(n.y) && std::abs(n.x) <= std::abs(n.z) ? Vec3(1, 0, 0)
           : std::abs(n.y) <= std::abs(n.z)                                 ? Vec3(0, 1, 0)
                                                                            : Vec3(0, 0, 1);
  u = glm::normalize(glm::cross(a, n));
  v = glm::cross(n, u);
}

bool raySphere(const Vec3& o, const Vec3& d, const Vec3& c, double radius, double& t0, double& t1) {
  // Measure from the closest approach so the discriminant does not cancel.
  Vec3 w = o - c;
  double tc = -glm::dot(w, d);
  Vec3 m = w + tc * d;
  double h2 = radius * radius - glm::dot(m, m);
  if (h2 < 0.0) return false;
  double h = std::sqrt(h2);
  t0 = tc - h;
  t1 = tc + h;
  return true;
}

bool raySlab(const Vec3& o, const Vec3& d, const Vec3& b, const Vec3& n, double s0, double s1,
             double& t0, double& t1) {
  double so = glm::dot(o - b, n);
  double sd = glm::dot(d, n);
  if (std::abs(sd) < 1e-300) {
    if (so < s0 || so > s1) return false;
    t0 = -std::numeric_limits<double>::infinity();
    t1 = std::numeric_limits<double>::infinity();
    return true;
  }
  double ta = (s0 - so) / sd, tb = (s1 - so) / sd;
  t0 = std::min(ta, tb);
  t1 = std::max(ta, tb);
  return true;
}

bool rayCylinder(const Vec3& o, const Vec3& d, const Vec3& b, const Vec3& u, double s0, double s1,
                 double radius, double& t0, double& t1) {
  if (!raySlab(o, d, b, u, s0, s1, t0, t1)) return false;
  Vec3 w = o - b;
  Vec3 wp = w - glm::dot(w, u) * u;
  Vec3 dp = d - glm::dot(d, u) * u;
  double a = glm::dot(dp, dp);
  if (a < 1e-24) {
    // Parallel to the axis: inside for the whole slab or nowhere.
    return glm::dot(wp, wp) <= radius * radius;
  }
  double tc = -glm::dot(wp, dp) / a;
  Vec3 m = wp + tc * dp;
  double h2 = (radius * radius - glm::dot(m, m)) / a;
  if (h2 < 0.0) return false;
  double h = std::sqrt(h2);
  t0 = std::max(t0, tc - h);
  t1 = std::min(t1, tc + h);
  return t1 >= t0;
}

Aabb diskBounds(const Vec3& c, const Vec3& n, double radius) {
  // Extent of a disk along world axis i is radius * sqrt(1 - n_i^2).
  Vec3 e(radius * std::sqrt(std::max(0.0, 1.0 - n.x * n.x)),
         radius * std::sqrt(std::max(0.0, 1.0 - n.y * n.y)),
         radius * std::sqrt(std::max(0.0, 1.0 - n.z * n.z)));
  return {c - e, c + e};
}

void orientOutward(TriangleList& out, std::size_t from) {
  if (from >= out.size()) return;
  const Vec3 o = out[from][0];  // about a point of the set: small terms
  double vol = 0.0;
  for (std::size_t t = from; t < out.size(); ++t)
    vol += glm::dot(out[t][0] - o, glm::cross(out[t][1] - o, out[t][2] - o));
  if (vol < 0.0)
    for (std::size_t t = from; t < out.size(); ++t) std::swap(out[t][1], out[t][2]);
}

}  // namespace vs::detail
