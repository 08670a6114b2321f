#include "volsample/filters/quadrature.h"

#include <cmath>

#include "volsample/core/math.h"

namespace vs {

std::vector<std::pair<double, double>> gaussLegendre(int n) {
  std::vector<std::pair<double, double>> nodes(n);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-15) break;
    }
    nodes[i] = {x, 2.0 / ((1.0 - x * x) * dp * dp)};
  }
  return nodes;
}

}  // namespace vs
