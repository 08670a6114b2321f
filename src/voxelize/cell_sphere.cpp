#include "cell_sphere.h"

#include <algorithm>
#include <array>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>

namespace vs::voxelize_detail {

namespace {

// Sorts the first n (<= 18) entries of v by key: insertion sort, no calls.
template <class T, std::size_t N, class Key>
void sortSmall(std::array<T, N>& v, int n, Key key) {
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && key(v[j]) < key(v[j - 1]); --j) std::swap(v[j], v[j - 1]);
}

}  // namespace

double diskRectArea(double rho2, double x0, double x1, double y0, double y1) {
  if (!(rho2 > 0.0) || !(x0 < x1) || !(y0 < y1)) return 0.0;
  const double rho = std::sqrt(rho2);
  // Breakpoints x with their half-chord s(x) = sqrt(rho² - x²), known exactly
  // where they come from the rim (0) or from a line y (|y|): between them the
  // chord [-s, s] meets [y0, y1] the same way.
  struct Point {
    double x, s;
  };
  std::array<Point, 6> pt;
  int n = 0;
  if (!(x0 < rho && x1 > -rho)) return 0.0;
  const auto end = [&](double x, double clip) {
    if (x <= -rho || x >= rho) return Point{clip, 0.0};  // the rim
    return Point{x, std::sqrt(std::max(0.0, rho2 - x * x))};
  };
  pt[n++] = end(x0, -rho);
  pt[n++] = end(x1, rho);
  for (const double y : {y0, y1})
    if (y * y <= rho2) {
      const double w = std::sqrt(rho2 - y * y);
      if (-w > pt[0].x && -w < pt[1].x) pt[n++] = {-w, std::abs(y)};
      if (w > pt[0].x && w < pt[1].x) pt[n++] = {w, std::abs(y)};
    }
  sortSmall(pt, n, [](const Point& p) { return p.x; });
  // S = ∫ s dx = rho² (pi/2 - t + sin(2t) / 2) / 2 with x = rho cos t: from
  // the angle, S is as well conditioned as the area itself near the rim,
  // where x s and rho² asin(x / rho) each lose half their digits.
  const auto S = [&](const Point& p) {
    const double t = std::atan2(p.s, p.x);
    return 0.5 * rho2 * (0.5 * kPi - t + 0.5 * std::sin(2.0 * t));
  };
  double area = 0.0, sp = S(pt[0]);
  for (int p = 0; p + 1 < n; ++p) {
    const double a = pt[p].x, b = pt[p + 1].x, sq = S(pt[p + 1]);
    if (b > a) {
      const double m = 0.5 * (a + b), sm = std::sqrt(std::max(0.0, rho2 - m * m));
      const bool upperIsChord = sm<y1, lowerIsChord = -sm> y0;
      const double up = upperIsChord ? sm : y1, low = lowerIsChord ? -sm : y0;
      if (up > low) {
        const double ds = sq - sp, w = b - a;
        area += (upperIsChord ? ds : y1 * w) - (lowerIsChord ? -ds : y0 * w);
      }
    }
    sp = sq;
  }
  return std::max(0.0, area);
}

double ballBoxFraction(const Vec3& centre, double radius, const Vec3& lo, const Vec3& hi) {
  const double x0 = lo.x - centre.x, x1 = hi.x - centre.x;
  const double y0 = lo.y - centre.y, y1 = hi.y - centre.y;
  const double za = std::max(lo.z - centre.z, -radius), zb = std::min(hi.z - centre.z, radius);
  const double volume = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
  if (!(za < zb) || !(volume > 0.0)) return 0.0;
  const double r2 = radius * radius;
  // The planes where the disk of the section touches an edge line or a
  // corner of the rectangle: rho(z) = d, z = ±sqrt(r² - d²).
  std::array<double, 18> z{za, zb};
  int n = 2;
  const double d2[8] = {x0 * x0,           x1 * x1,           y0 * y0,           y1 * y1,
                        x0 * x0 + y0 * y0, x0 * x0 + y1 * y1, x1 * x1 + y0 * y0, x1 * x1 + y1 * y1};
  for (const double d : d2)
    if (d < r2) {
      const double t = std::sqrt(r2 - d);
      if (-t > za && -t < zb) z[n++] = -t;
      if (t > za && t < zb) z[n++] = t;
    }
  sortSmall(z, n, [](double v) { return v; });
  // rho² = (r - z)(r + z): no cancellation near the poles.
  const auto area = [&](double t) {
    return diskRectArea((radius - t) * (radius + t), x0, x1, y0, y1);
  };
  // Gauss-Kronrod 7/15 (boost): the mapped integrand is smooth, and its
  // error estimate |K15 - G7| overstates K15's error by orders of magnitude
  // there (measured: a relative tolerance of 1e-8 gives 1e-12), so the
  // tolerance is loose and the cost ~50 areas per cell. It is floored at the
  // areas' own rounding (about 1e-16 rho² per area, which no refinement
  // removes), so a huge ball costs no more.
  const double rel = std::max(1e-8, 1e-14 * r2 / ((hi.x - lo.x) * (hi.y - lo.y)));
  double v = 0.0;
  for (int p = 0; p + 1 < n; ++p) {
    const double a = z[p], w = z[p + 1] - a;
    if (!(w > 0.0)) continue;
    v += boost::math::quadrature::gauss_kronrod<double, 15>::integrate(
        [&](double s) { return area(a + w * s * s * (3.0 - 2.0 * s)) * w * 6.0 * s * (1.0 - s); },
        0.0, 1.0, 8, rel);
  }
  return std::clamp(v / volume, 0.0, 1.0);
}

}  // namespace vs::voxelize_detail
