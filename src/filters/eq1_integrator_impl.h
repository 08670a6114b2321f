// Eq1Integrator::densityWith, the integral itself (eq1_integrator.h), for the
// files that integrate with a mass function of their own: density() here and
// the entity tables' canonical shapes (eq1_tables.cpp), whose rays are cast
// without a virtual call. One template, so every caller sums the same terms
// in the same order: the value depends only on the masses.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include "volsample/core/math.h"
#include "volsample/filters/eq1_integrator.h"

namespace vs {

namespace eq1_detail {
// An orthonormal frame (e1, e2) perpendicular to unit n.
inline void perpendicularFrame(const Vec3& n, Vec3& e1, Vec3& e2) {
  const Vec3 a = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  e1 = glm::normalize(glm::cross(n, a));
  e2 = glm::cross(n, e1);
}

// x / unit, without the division for the tables' unit 1 (x / 1 is x).
inline double inUnits(double x, double unit) { return unit == 1.0 ? x : x / unit; }

// The radial mass inside the intervals: Σ M(min(t1, Rw)) - M(t0), in voxel units.
inline double intervalMass(const DensityTable& M, const IntervalList& intervals, double Rw,
                           double unit) {
  double m = 0.0;
  for (const Interval& iv : intervals)
    m += M(inUnits(std::min(iv.t1, Rw), unit)) - M(inUnits(iv.t0, unit));
  return m;
}
}  // namespace eq1_detail

template <class Mass>
double Eq1Integrator::densityWith(const Shape& shape, const Vec3& p, double voxelUnit,
                                  Mass&& mass) const {
  // Local frame: n = normalized sdf gradient (outward normal of the nearest
  // surface), and the sdf Laplacian, whose value 2/rho gives the distance rho to
  // the centre of the osculating sphere (mean curvature).
  const double sw = shape.signedDistance(p);
  const double hstep = 1e-3 * voxelUnit;
  double fp[3], fm[3];
  for (int a = 0; a < 3; ++a) {
    Vec3 e(0.0);
    e[a] = hstep;
    fp[a] = shape.signedDistance(p + e);
    fm[a] = shape.signedDistance(p - e);
  }
  const Vec3 g(fp[0] - fm[0], fp[1] - fm[1], fp[2] - fm[2]);
  const double laplacian =
      (fp[0] + fm[0] + fp[1] + fm[1] + fp[2] + fm[2] - 6.0 * sw) / (hstep * hstep);
  const double gl = glm::length(g);
  const Vec3 n = gl > 1e-12 ? g / gl : Vec3(0, 0, 1);
  Vec3 e1, e2;
  eq1_detail::perpendicularFrame(n, e1, e2);

  const double s = sw / voxelUnit;  // voxel units
  // Break the u = ω·n integral where the integrand has kinks: the tangent
  // plane's horizon u* = -s/R, and, outside a convex curved surface, the
  // silhouette cone of the osculating sphere (centre rho away, radius rho - s),
  // where the chord length has a square-root edge.
  std::array<double, 4> breaks = {-1.0, std::clamp(-s / radius_, -1.0, 1.0), 1.0, 0.0};
  std::size_t nBreaks = 3;
  if (s > 0.0 && laplacian > 1e-9) {
    const double rho = 2.0 / (laplacian * voxelUnit);  // voxel units
    const double a = rho - s;
    if (a > 0.0 && rho > a)
      breaks[nBreaks++] = -std::sqrt(std::max(0.0, 1.0 - (a * a) / (rho * rho)));
  }
  std::sort(breaks.begin(), breaks.begin() + nBreaks);

  // The ring's masses: on the stack for the rules in use (nPhi <= 256).
  std::array<double, 256> ringStack;
  std::vector<double> ringHeap;
  double* ring = ringStack.data();
  if (nPhi_ > static_cast<int>(ringStack.size())) {
    ringHeap.resize(static_cast<std::size_t>(nPhi_));
    ring = ringHeap.data();
  }
  constexpr bool kPairs = requires(std::remove_reference_t<Mass> & m, const Vec3& d, double* out) {
    m.pair(d, d, out);
  };
  constexpr double kJump = 0.1;  // a jump in radial mass between azimuth neighbours
  double correction = 0.0;
  for (std::size_t b = 0; b + 1 < nBreaks; ++b) {
    const double half = 0.5 * (breaks[b + 1] - breaks[b]);
    if (half <= 0.0) continue;
    const double mid = 0.5 * (breaks[b + 1] + breaks[b]);
    for (const auto& [x, w] : gl_) {
      const double u = mid + half * x;
      const double ringWeight = w * half / (2.0 * nPhi_);  // Σ over the sphere = 1
      const double st = std::sqrt(std::max(0.0, 1.0 - u * u));
      // The plane's contribution along this cone of directions (same for every phi).
      double plane = 0.0;
      if (u > 0.0) {
        if (s < 0.0) plane = radialMass_(std::min(radius_, -s / u));
      } else if (u < 0.0) {
        const double t0 = std::max(0.0, -s / u);
        if (t0 < radius_) plane = 1.0 - radialMass_(t0);
      } else if (s < 0.0) {
        plane = 1.0;
      }
      // The radial mass inside the solid along one direction; two at a time
      // where the mass function can (the same values).
      const Vec3 nu = n * u;
      auto dirAt = [&](double c, double sn) { return nu + (e1 * c + e2 * sn) * st; };
      auto solidAlong = [&](double c, double sn) { return mass(dirAt(c, sn)); };
      auto solidAlongAll = [&](const double* c, const double* sn, int count, double* out) {
        int j = 0;
        if constexpr (kPairs) {
          for (; j + 2 <= count; j += 2)
            mass.pair(dirAt(c[j], sn[j]), dirAt(c[j + 1], sn[j + 1]), out + j);
        }
        for (; j < count; ++j) out[j] = solidAlong(c[j], sn[j]);
      };
      solidAlongAll(cosPhi_.data(), sinPhi_.data(), nPhi_, ring);
      // Where the solid's edge or silhouette crosses this ring the integrand
      // jumps between neighbouring azimuths; such cells are resampled finely,
      // which turns the midpoint rule's O(1) error there into O(1/kRefine).
      for (int j = 0; j < nPhi_; ++j) {
        const double prev = ring[(j + nPhi_ - 1) % nPhi_], next = ring[(j + 1) % nPhi_];
        double value = ring[j];
        if (std::abs(value - prev) > kJump || std::abs(value - next) > kJump) {
          double fine[kRefine];
          solidAlongAll(&cosRefine_[static_cast<std::size_t>(j) * kRefine],
                        &sinRefine_[static_cast<std::size_t>(j) * kRefine], kRefine, fine);
          value = 0.0;
          for (int k = 0; k < kRefine; ++k) value += fine[k];  // in order, as one at a time
          value /= kRefine;
        }
        correction += ringWeight * (value - plane);
      }
    }
  }
  return std::clamp(double(halfSpace_(s)) + correction, 0.0, 1.0);
}

}  // namespace vs
