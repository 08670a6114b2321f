#include "volsample/render/coverage.h"

#include <algorithm>
#include <cmath>
#include <vector>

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
  // H decreases from 1 (x0, inside) to 0 (x1, outside) and is linear between
  // its samples: find the sample interval that holds D (the last sample above
  // it), then invert the line there. (A bisection on H itself took 48
  // lookups, a tenth of a render of many small objects.)
  const double lo = H_->x0(), hi = H_->x1();
  if (density >= (*H_)(lo)) return lo;
  if (density <= (*H_)(hi)) return hi;
  const std::vector<float>& v = H_->values();
  const auto above =
      std::partition_point(v.begin(), v.end(), [&](float s) { return double(s) > density; });
  const std::size_t k = static_cast<std::size_t>(above - v.begin());  // v[k - 1] > D >= v[k]
  if (k == 0 || k >= v.size()) return k == 0 ? lo : hi;
  const double dx = (hi - lo) / double(v.size() - 1);
  const double a = v[k - 1], b = v[k];
  return lo + dx * (double(k - 1) + (a - density) / (a - b));
}

}  // namespace vs
