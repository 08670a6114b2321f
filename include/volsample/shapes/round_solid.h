// A sphere or a capsule as the rows of voxels meet it, grown by a radius rho:
// what the inlined round primitives (sphere, capsule) tell the density models
// about themselves (roundSolid(), shapes/inlined.h), so the voxelizer's band
// rows for them (models/row_spans.h) name no shape. A row is the line
// (t, y, z), t along x; the terms of a plane z are computed once (Plane), so
// a row is a few multiplies, one or two square roots and no call.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "volsample/core/math.h"

namespace vs {

/// A sphere (a == b, length 0) or a capsule (the segment a -> b) of `radius`.
struct RoundSolid {
  Vec3 a{0.0}, b{0.0};
  Vec3 axis{1.0, 0.0, 0.0};  // unit, a -> b (capsules)
  double length = 0.0;
  double radius = 0.0;
  bool capsule = false;
  // 1 / axis.x, 1 / axis.z and 1 / (2 (1 - axis.x^2)), 0 where they do not exist.
  double invUx = 0.0, invUz = 0.0, inv2A = 0.0;

  static RoundSolid sphere(const Vec3& c, double r) {
    RoundSolid s;
    s.a = s.b = c;
    s.radius = r;
    return s;
  }
  static RoundSolid segment(const Vec3& a, const Vec3& b, const Vec3& axis, double length,
                            double r) {
    RoundSolid s;
    s.a = a, s.b = b, s.axis = axis, s.length = length, s.radius = r, s.capsule = true;
    const double A = 1.0 - axis.x * axis.x;
    s.invUx = std::abs(axis.x) > 1e-12 ? 1.0 / axis.x : 0.0;
    s.invUz = std::abs(axis.z) > 1e-12 ? 1.0 / axis.z : 0.0;
    s.inv2A = A > 1e-12 ? 0.5 / A : 0.0;
    return s;
  }

  /// The terms of one plane z for the solid grown to radius rho (> 0); rows
  /// widen their ends by pad * (1 + |x0| + |x1|) (pad < 0 narrows them).
  class Plane {
   public:
    /// rho = 0: a plane that no row meets, at no cost.
    Plane(const RoundSolid& s, double rho, double pad, double z)
        : s_(s), rho2_(rho * rho), pad_(pad) {
      if (rho <= 0.0) {
        capsule_ = false;
        return;
      }
      capsule_ = s.capsule;
      qa_ = rho2_ - (z - s.a.z) * (z - s.a.z);
      qb_ = rho2_ - (z - s.b.z) * (z - s.b.z);
      if (!s.capsule) {
        if (qa_ >= 0.0) {
          const double h = std::sqrt(qa_);
          y0_ = s.a.y - h, y1_ = s.a.y + h;
        }
        return;
      }
      z_ = z, rho_ = rho;
      wuZ_ = -s.a.x * s.axis.x + (z - s.a.z) * s.axis.z;
      cZ_ = s.a.x * s.a.x + (z - s.a.z) * (z - s.a.z) - rho2_;
    }

    /// The y range of the rows that can meet the solid (false: none), padded.
    bool rows(double& y0, double& y1) const {
      const RoundSolid& s = s_;
      double lo = y0_, hi = y1_;
      if (capsule_) {
        // The segment's points within rho of the plane, their y widened by
        // rho (a point within rho of the segment is within rho of its
        // nearest point in y and in z).
        double s0 = 0.0, s1 = s.length;
        if (s.invUz != 0.0) {
          double t0 = (z_ - rho_ - s.a.z) * s.invUz, t1 = (z_ + rho_ - s.a.z) * s.invUz;
          if (t0 > t1) std::swap(t0, t1);
          s0 = std::max(s0, t0), s1 = std::min(s1, t1);
        } else if (std::abs(z_ - s.a.z) > rho_) {
          s1 = -1.0;
        }
        if (!(s0 <= s1)) return false;
        const double ya = s.a.y + s0 * s.axis.y, yb = s.a.y + s1 * s.axis.y;
        lo = std::min(ya, yb) - rho_, hi = std::max(ya, yb) + rho_;
      }
      if (!(lo <= hi)) return false;
      const double p = std::abs(pad_) * (1.0 + std::abs(lo) + std::abs(hi));
      y0 = lo - p, y1 = hi + p;
      return true;
    }

    /// false when the row (., y, z) misses; else [x0, x1] where it meets.
    bool row(double y, double& x0, double& x1) const {
      const RoundSolid& s = s_;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      const auto hull = [&](double p, double q) { lo = std::min(lo, p), hi = std::max(hi, q); };
      const double ya = y - s.a.y, qa = qa_ - ya * ya;
      if (qa >= 0.0) {
        const double h = std::sqrt(qa);
        hull(s.a.x - h, s.a.x + h);
      }
      if (capsule_) {
        const double yb = y - s.b.y, qb = qb_ - yb * yb;
        if (qb >= 0.0) {
          const double h = std::sqrt(qb);
          hull(s.b.x - h, s.b.x + h);
        }
        // The cylinder between the end planes: with w(t) = (t, y, z) - a and
        // the unit axis u, |w|^2 - (w.u)^2 <= rho^2 and 0 <= w.u <= L.
        const Vec3& u = s.axis;
        const double wu = wuZ_ + ya * u.y, L = s.length;
        double s0 = -std::numeric_limits<double>::infinity(), s1 = -s0;  // the end planes' slab
        if (s.invUx != 0.0) {
          s0 = -wu * s.invUx, s1 = (L - wu) * s.invUx;
          if (s0 > s1) std::swap(s0, s1);
        } else if (wu < 0.0 || wu > L) {
          s0 = 1.0, s1 = 0.0;
        }
        if (s0 <= s1) {
          const double B = 2.0 * (-s.a.x - wu * u.x), C = cZ_ + ya * ya - wu * wu;
          if (s.inv2A != 0.0) {
            const double disc = B * B - 4.0 * (1.0 - u.x * u.x) * C;
            if (disc >= 0.0) {
              const double sq = std::sqrt(disc);
              const double t0 = std::max(s0, (-B - sq) * s.inv2A),
                           t1 = std::min(s1, (-B + sq) * s.inv2A);
              if (t0 <= t1) hull(t0, t1);
            }
          } else if (C <= 0.0) {
            hull(s0, s1);  // along the axis, inside the cylinder's radius
          }
        }
      }
      if (!(lo <= hi)) return false;
      const double p = pad_ * (1.0 + std::abs(lo) + std::abs(hi));
      x0 = lo - p, x1 = hi + p;
      return x0 <= x1;
    }

   private:
    const RoundSolid& s_;
    double rho2_, pad_;
    bool capsule_ = false;
    double qa_ = -1.0, qb_ = -1.0;  // rho^2 - (z - end.z)^2
    double wuZ_ = 0.0, cZ_ = 0.0;   // capsules: the z and x terms of w.u and |w|^2 - rho^2
    double z_ = 0.0, rho_ = 0.0;
    double y0_ = 1.0, y1_ = 0.0;  // spheres: the rows that meet it
  };
};

}  // namespace vs
