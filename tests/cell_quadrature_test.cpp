// The cell filter's general quadrature (src/voxelize/cell_quadrature.h) on
// curved solids without a closed form: the three line families (lines along
// x, y or z) are three different 2D quadratures of the same cell fraction,
// so a sliver of a cell that one family's nodes miss shows as a disagreement
// between them. Before the integrals were split at the kinks where the
// surface meets the cell's edges, the rim of a tilted cylinder's cap read up
// to 1.7e-5 off this way (and against a brute-force count).
#include "../src/voxelize/cell_quadrature.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "volsample/shapes/capsule.h"
#include "volsample/shapes/cylinder.h"
#include "volsample/shapes/torus.h"

// (Named QuadratureLineFamilies, not Cell...: single-threaded, so not among
// the thread sanitizer's tests in .ci/run.)

namespace {

using namespace vs;
using voxelize_detail::cellFraction;

// The cells of [0, n)^3 within a cell of the surface (every `stride`-th, by
// i + j + k, to keep the test short: lines forced along a poor axis graze the
// surface, which is slow): the three families agree within 2e-7 (each is
// asked for 1e-7).
void expectFamiliesAgree(const Shape& shape, int n, int stride, const char* name) {
  const Shape* shapes[1] = {&shape};
  int crossed = 0;
  double worst = 0.0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 c(i, j, k);
        if ((i + j + k) % stride != 0) continue;
        if (std::abs(shape.signedDistance(c)) > 0.9) continue;
        double f[3];
        for (int axis = 0; axis < 3; ++axis)
          f[axis] = cellFraction(shapes, c - 0.5, c + 0.5, 1e-7, axis);
        if (std::max({f[0], f[1], f[2]}) <= 0.0) continue;
        ++crossed;
        const double spread = std::max({f[0], f[1], f[2]}) - std::min({f[0], f[1], f[2]});
        worst = std::max(worst, spread);
        ASSERT_LE(spread, 2e-7) << name << " cell " << i << " " << j << " " << k << ": " << f[0]
                                << " " << f[1] << " " << f[2];
      }
  EXPECT_GT(crossed, 200) << name;
  ::testing::Test::RecordProperty(std::string(name) + "_worst", std::to_string(worst));
}

TEST(QuadratureLineFamilies, AgreeOnATiltedCylinderAndItsCapRims) {
  expectFamiliesAgree(Cylinder(Vec3(6.2, 5.1, 4.3), Vec3(17.5, 15.2, 19.1), 4.3), 24, 1,
                      "cylinder");
}

TEST(QuadratureLineFamilies, AgreeOnATorus) {
  expectFamiliesAgree(Torus(Vec3(12.3, 11.7, 12.1), glm::normalize(Vec3(0.2, 0.3, 1.0)), 7.1, 2.6),
                      24, 5, "torus");
}

TEST(QuadratureLineFamilies, AgreeOnACapsule) {
  expectFamiliesAgree(Capsule(Vec3(4.4, 5.3, 6.1), Vec3(18.7, 16.2, 15.3), 2.3), 24, 2, "capsule");
}

}  // namespace
