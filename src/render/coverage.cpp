#include "volsample/render/coverage.h"

#include <algorithm>
#include <cmath>

namespace vs {

double squareCoverage(double s, double nx, double ny) {
  // By symmetry: coverage(s) = 1 - coverage(-s); compute for s >= 0.
  if (s < 0.0) return 1.0 - squareCoverage(-s, nx, ny);
  double a = std::abs(nx), b = std::abs(ny);
  const double len = std::hypot(a, b);
  if (!(len > 0.0)) return s > 0.0 ? 0.0 : 0.5;
  a /= len, b /= len;
  if (a < b) std::swap(a, b);
  const double p = 0.5 * (a + b), m = 0.5 * (a - b);  // max of q.n; end of the trapezoid
  if (s >= p) return 0.0;
  if (s >= m) return (p - s) * (p - s) / (2.0 * a * b);  // a corner triangle
  return 0.5 - s / a;                                    // a band across the square
}

ProfileInverse::ProfileInverse(const DensityTable& profile) : H_(&profile) {}

double ProfileInverse::distance(double density) const {
  // H decreases from 1 (x0, inside) to 0 (x1, outside): bisection on [x0, x1].
  double lo = H_->x0(), hi = H_->x1();
  if (density >= (*H_)(lo)) return lo;
  if (density <= (*H_)(hi)) return hi;
  for (int i = 0; i < 48; ++i) {
    const double m = 0.5 * (lo + hi);
    if ((*H_)(m) > density)
      lo = m;
    else
      hi = m;
  }
  return 0.5 * (lo + hi);
}

}  // namespace vs
