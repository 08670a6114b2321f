// Helpers shared by the primitives: input validation (throwing vs::Error with a
// short message and no location, which the scene parser adds), frames, and the
// convex ray pieces several primitives are made of.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/math.h"
#include "volsample/shapes/shape.h"

namespace vs::detail {

/// Throws "non-finite number in <what>" unless every component is finite.
void requireFinite(const Vec3& v, std::string_view what);
void requireFinite(double x, std::string_view what);
/// Throws "<what> must be positive (got x)" (also for non-finite x).
void requirePositive(double x, std::string_view what);
/// Throws "<what> must be >= 0 (got x)" (also for non-finite x).
void requireNonNegative(double x, std::string_view what);
/// Returns v normalized; throws "<what> has zero length" or for non-finite input.
Vec3 requireDirection(const Vec3& v, std::string_view what);
/// Throws unless m's columns are orthonormal (to 1e-6) and finite.
void requireOrthonormal(const Mat3& m, std::string_view what);

/// Two unit vectors u, v with (u, v, n) a right-handed orthonormal frame (n unit).
void orthonormalFrame(const Vec3& n, Vec3& u, Vec3& v);

/// Reverses the triangles out[from..] when they enclose a negative signed
/// volume, so a closed set appended by boundaryTriangles() faces outward
/// whatever the handedness of the frame it was built in.
void orientOutward(TriangleList& out, std::size_t from);

/// Exact SDF of a capped cylinder (or any extrusion) from the radial excess dr
/// and the axial excess dz (both negative inside).
inline double cappedSdf(double dr, double dz) {
  double inside = std::min(std::max(dr, dz), 0.0);
  double ox = std::max(dr, 0.0), oz = std::max(dz, 0.0);
  return inside + std::sqrt(ox * ox + oz * oz);
}

/// Parameter range [t0, t1] where o + t d lies in the ball |x - c| <= radius
/// (d unit). False when the line misses.
bool raySphere(const Vec3& o, const Vec3& d, const Vec3& c, double radius, double& t0, double& t1);

/// Range where s0 <= dot(o + t d - b, n) <= s1 (n unit); may be infinite.
bool raySlab(const Vec3& o, const Vec3& d, const Vec3& b, const Vec3& n, double s0, double s1,
             double& t0, double& t1);

/// Range inside the capped cylinder with axis point b, unit axis u, axial
/// range [s0, s1] and radius `radius`.
bool rayCylinder(const Vec3& o, const Vec3& d, const Vec3& b, const Vec3& u, double s0, double s1,
                 double radius, double& t0, double& t1);

/// Appends [t0, t1] ∩ [0, tmax] to out when it is non-empty.
inline void appendClipped(IntervalList& out, double t0, double t1, double tmax) {
  t0 = std::max(t0, 0.0);
  t1 = std::min(t1, tmax);
  if (t1 > t0) out.push_back({t0, t1});
}

/// Box containing the disk of radius `radius` around c perpendicular to unit n.
Aabb diskBounds(const Vec3& c, const Vec3& n, double radius);

/// Root of f in the bracket [a, b] where f(a) and f(b) have opposite signs
/// (fa is f(a)): Newton steps, falling back to bisection when they leave the
/// bracket, so it always converges; `scale` sets the stopping tolerance.
template <class F, class DF>
double solveBracketed(const F& f, const DF& df, double a, double b, double fa, double scale) {
  const double tol = 1e-15 * scale;
  double x = 0.5 * (a + b);
  for (int it = 0; it < 200; ++it) {
    double fx = f(x);
    if (fx == 0.0) return x;
    if ((fx < 0.0) == (fa < 0.0)) {
      a = x;
    } else {
      b = x;
    }
    double xn = x - fx / df(x);
    if (!(xn > a && xn < b)) xn = 0.5 * (a + b);  // also catches NaN
    if (std::abs(xn - x) <= tol || b - a <= tol) return xn;
    x = xn;
  }
  return x;
}

}  // namespace vs::detail
