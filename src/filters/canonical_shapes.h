// The canonical entity shapes whose Eq. 1 tables Eq1Tables integrates
// numerically (eq1_tables.cpp, entity()): an intersection of half-spaces (a
// wedge, a box corner, a plate's edge or vertex) and a cone's apex. Only what
// the integrator needs is real (signed distance, rays); PlaneSetShape also
// integrates itself with its rays cast inline (density()), bit for bit what
// Eq1Integrator::density gives for it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "eq1_integrator_impl.h"
#include "volsample/filters/density_table.h"
#include "volsample/shapes/shape.h"

namespace vs::canonical {

// Canonical entity geometry for the paper model's edge and vertex tables: an
// intersection of half-spaces n·x <= c. Only what the integrator needs is real.
class PlaneSetShape final : public Shape {
 public:
  struct Plane {
    Vec3 n;
    double c;
  };
  explicit PlaneSetShape(std::vector<Plane> planes) : planes_(std::move(planes)) {}
  Aabb bounds() const override { return {Vec3(-1e300), Vec3(1e300)}; }
  double signedDistance(const Vec3& p) const override {
    double d = -std::numeric_limits<double>::infinity();
    for (const Plane& pl : planes_) d = std::max(d, glm::dot(pl.n, p) - pl.c);
    return d;
  }
  std::vector<EntityClass> entityClasses() const override { return {{}}; }
  EntityHit nearestEntity(const Vec3& p) const override { return {0, signedDistance(p)}; }
  LocalShape localShape(const Vec3&, double) const override { return {}; }
  // integrator.density(*this, o, 1.0), bit for bit: the same rays, cast
  // inline, with each plane's offset from o computed once instead of per ray.
  double density(const Eq1Integrator& integrator, const Vec3& o, double R) const {
    std::vector<double> num(planes_.size());
    for (std::size_t k = 0; k < planes_.size(); ++k)
      num[k] = planes_[k].c - glm::dot(planes_[k].n, o);
    return integrator.densityWith(*this, o, 1.0,
                                  RayMass{planes_, num.data(), R, integrator.radialMass()});
  }

  // The radial mass along rays from o (RayMass(d): rayIntervals, then
  // intervalMass). pair() is two of them, the planes' arithmetic in SSE2
  // lanes: each lane the scalar operations (minpd / maxpd are std::min /
  // std::max with their operands as below), so the values are the same.
  struct RayMass {
    const std::vector<Plane>& planes;
    const double* num;  // c - n·o per plane
    double R;
    const DensityTable& M;

    double finish(double t0, double t1) const {
      double m = 0.0;
      if (t1 > t0) m += M(std::min(t1, R)) - M(t0);
      return m;
    }
    double operator()(const Vec3& d) const {
      double t0 = 0.0, t1 = R;
      for (std::size_t k = 0; k < planes.size(); ++k) {
        const double denom = glm::dot(planes[k].n, d);
        if (std::abs(denom) < 1e-300) {
          if (num[k] < 0.0) return 0.0;
        } else if (denom > 0.0) {
          t1 = std::min(t1, num[k] / denom);
        } else {
          t0 = std::max(t0, num[k] / denom);
        }
      }
      return finish(t0, t1);
    }
#if defined(__SSE2__)
    void pair(const Vec3& a, const Vec3& b, double* out) const {
      const __m128d dx = _mm_setr_pd(a.x, b.x), dy = _mm_setr_pd(a.y, b.y),
                    dz = _mm_setr_pd(a.z, b.z), zero = _mm_setzero_pd(), tiny = _mm_set1_pd(1e-300),
                    sign = _mm_set1_pd(-0.0);
      __m128d t0 = zero, t1 = _mm_set1_pd(R), empty = zero;
      auto select = [](__m128d mask, __m128d yes, __m128d no) {
        return _mm_or_pd(_mm_and_pd(mask, yes), _mm_andnot_pd(mask, no));
      };
      for (std::size_t k = 0; k < planes.size(); ++k) {
        const Vec3& n = planes[k].n;
        // glm::dot's order: (n.x d.x + n.y d.y) + n.z d.z.
        const __m128d denom = _mm_add_pd(
            _mm_add_pd(_mm_mul_pd(_mm_set1_pd(n.x), dx), _mm_mul_pd(_mm_set1_pd(n.y), dy)),
            _mm_mul_pd(_mm_set1_pd(n.z), dz));
        const __m128d parallel = _mm_cmplt_pd(_mm_andnot_pd(sign, denom), tiny);
        if (num[k] < 0.0) empty = _mm_or_pd(empty, parallel);
        const __m128d q = _mm_div_pd(_mm_set1_pd(num[k]), denom);
        const __m128d up = _mm_cmpgt_pd(denom, zero);
        // t1 = std::min(t1, q) where denom > 0, t0 = std::max(t0, q) elsewhere.
        t1 = select(_mm_andnot_pd(parallel, up), _mm_min_pd(q, t1), t1);
        t0 = select(_mm_andnot_pd(parallel, _mm_andnot_pd(up, _mm_cmpeq_pd(zero, zero))),
                    _mm_max_pd(q, t0), t0);
      }
      double lo[2], hi[2];
      _mm_storeu_pd(lo, t0);
      _mm_storeu_pd(hi, t1);
      const int isEmpty = _mm_movemask_pd(empty);
      out[0] = isEmpty & 1 ? 0.0 : finish(lo[0], hi[0]);
      out[1] = isEmpty & 2 ? 0.0 : finish(lo[1], hi[1]);
    }
#endif
  };

  void rayIntervals(const Vec3& o, const Vec3& d, double tmax, IntervalList& out) const override {
    out.clear();
    double t0 = 0.0, t1 = tmax;
    for (const Plane& pl : planes_) {
      const double denom = glm::dot(pl.n, d), num = pl.c - glm::dot(pl.n, o);
      if (std::abs(denom) < 1e-300) {
        if (num < 0.0) return;
      } else if (denom > 0.0) {
        t1 = std::min(t1, num / denom);
      } else {
        t0 = std::max(t0, num / denom);
      }
    }
    if (t1 > t0) out.push_back({t0, t1});
  }

 private:
  std::vector<Plane> planes_;
};

// The solid infinite cone {x : angle(x, -z) <= beta}, apex at the origin.
class ConeApexShape final : public Shape {
 public:
  explicit ConeApexShape(double beta) : cosB_(std::cos(beta)), sinB_(std::sin(beta)) {}
  Aabb bounds() const override { return {Vec3(-1e300), Vec3(1e300)}; }
  double signedDistance(const Vec3& p) const override {
    // 2D problem in (rho, h = -z): distance to the ray at angle beta from the h axis.
    const double rho = std::hypot(p.x, p.y), h = -p.z;
    const double along = rho * sinB_ + h * cosB_;
    const double across = rho * cosB_ - h * sinB_;  // > 0 outside the lateral surface
    if (along <= 0.0) return std::hypot(rho, h) * (across > 0.0 || h < 0.0 ? 1.0 : -1.0);
    return across;
  }
  std::vector<EntityClass> entityClasses() const override { return {{}}; }
  EntityHit nearestEntity(const Vec3& p) const override { return {0, signedDistance(p)}; }
  LocalShape localShape(const Vec3&, double) const override { return {}; }
  void rayIntervals(const Vec3& o, const Vec3& d, double tmax, IntervalList& out) const override {
    out.clear();
    // Inside: -z >= cosB |x|, i.e. f(t) = (cos²B)|x|² - z² <= 0 and z <= 0.
    const double c2 = cosB_ * cosB_;
    const double A = c2 * glm::dot(d, d) - d.z * d.z;
    const double B = 2.0 * (c2 * glm::dot(o, d) - o.z * d.z);
    const double C = c2 * glm::dot(o, o) - o.z * o.z;
    auto inside = [&](double t) {
      const Vec3 x = o + d * t;
      return x.z <= 0.0 && c2 * glm::dot(x, x) - x.z * x.z <= 0.0;
    };
    std::vector<double> ts = {0.0, tmax};
    if (std::abs(A) > 1e-300) {
      const double disc = B * B - 4 * A * C;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        ts.push_back((-B - sq) / (2 * A));
        ts.push_back((-B + sq) / (2 * A));
      }
    } else if (std::abs(B) > 1e-300) {
      ts.push_back(-C / B);
    }
    if (std::abs(d.z) > 1e-300) ts.push_back(-o.z / d.z);
    std::sort(ts.begin(), ts.end());
    for (std::size_t i = 0; i + 1 < ts.size(); ++i) {
      const double a = std::max(0.0, ts[i]), b = std::min(tmax, ts[i + 1]);
      if (b <= a) continue;
      if (!inside(0.5 * (a + b))) continue;
      if (!out.empty() && std::abs(out.back().t1 - a) < 1e-15) {
        out.back().t1 = b;
      } else {
        out.push_back({a, b});
      }
    }
  }

 private:
  double cosB_, sinB_;
};

}  // namespace vs::canonical
