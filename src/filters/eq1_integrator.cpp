#include "volsample/filters/eq1_integrator.h"

#include <algorithm>
#include <cmath>

#include "volsample/filters/quadrature.h"

namespace vs {

namespace {
// An orthonormal frame (e1, e2) perpendicular to unit n.
void perpendicularFrame(const Vec3& n, Vec3& e1, Vec3& e2) {
  const Vec3 a = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  e1 = glm::normalize(glm::cross(n, a));
  e2 = glm::cross(n, e1);
}
}  // namespace

Eq1Integrator::Eq1Integrator(const Filter& filter, const DensityTable& radialMass,
                             const DensityTable& halfSpace, int nU, int nPhi)
    : radialMass_(radialMass),
      halfSpace_(halfSpace),
      radius_(filter.radius()),
      nPhi_(nPhi),
      gl_(gaussLegendre(nU)) {
  cosPhi_.resize(nPhi);
  sinPhi_.resize(nPhi);
  for (int j = 0; j < nPhi; ++j) {
    const double phi = 2.0 * kPi * (j + 0.5) / nPhi;
    cosPhi_[j] = std::cos(phi);
    sinPhi_[j] = std::sin(phi);
  }
}

double Eq1Integrator::density(const Shape& shape, const Vec3& p, double voxelUnit) const {
  const double Rw = radius_ * voxelUnit;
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
  perpendicularFrame(n, e1, e2);

  const double s = sw / voxelUnit;  // voxel units
  // Break the u = ω·n integral where the integrand has kinks: the tangent
  // plane's horizon u* = -s/R, and, outside a convex curved surface, the
  // silhouette cone of the osculating sphere (centre rho away, radius rho - s),
  // where the chord length has a square-root edge.
  std::vector<double> breaks = {-1.0, std::clamp(-s / radius_, -1.0, 1.0), 1.0};
  if (s > 0.0 && laplacian > 1e-9) {
    const double rho = 2.0 / (laplacian * voxelUnit);  // voxel units
    const double a = rho - s;
    if (a > 0.0 && rho > a)
      breaks.push_back(-std::sqrt(std::max(0.0, 1.0 - (a * a) / (rho * rho))));
  }
  std::sort(breaks.begin(), breaks.end());

  IntervalList intervals;
  intervals.reserve(8);
  std::vector<double> ring(static_cast<std::size_t>(nPhi_));
  constexpr double kJump = 0.1;  // a jump in radial mass between azimuth neighbours
  constexpr int kRefine = 8;
  double correction = 0.0;
  for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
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
      // The radial mass inside the solid along one direction.
      auto solidAlong = [&](double c, double sn) {
        const Vec3 dir = n * u + (e1 * c + e2 * sn) * st;
        shape.rayIntervals(p, dir, Rw, intervals);
        double m = 0.0;
        for (const Interval& iv : intervals)
          m += radialMass_(std::min(iv.t1, Rw) / voxelUnit) - radialMass_(iv.t0 / voxelUnit);
        return m;
      };
      for (int j = 0; j < nPhi_; ++j) ring[j] = solidAlong(cosPhi_[j], sinPhi_[j]);
      // Where the solid's edge or silhouette crosses this ring the integrand
      // jumps between neighbouring azimuths; such cells are resampled finely,
      // which turns the midpoint rule's O(1) error there into O(1/kRefine).
      for (int j = 0; j < nPhi_; ++j) {
        const double prev = ring[(j + nPhi_ - 1) % nPhi_], next = ring[(j + 1) % nPhi_];
        double value = ring[j];
        if (std::abs(value - prev) > kJump || std::abs(value - next) > kJump) {
          const double phi0 = 2.0 * kPi * j / nPhi_, dphi = 2.0 * kPi / nPhi_;
          value = 0.0;
          for (int k = 0; k < kRefine; ++k) {
            const double phi = phi0 + dphi * (k + 0.5) / kRefine;
            value += solidAlong(std::cos(phi), std::sin(phi));
          }
          value /= kRefine;
        }
        correction += ringWeight * (value - plane);
      }
    }
  }
  return std::clamp(double(halfSpace_(s)) + correction, 0.0, 1.0);
}

}  // namespace vs
