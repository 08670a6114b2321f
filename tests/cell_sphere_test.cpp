// The cell filter's ball path (src/voxelize/cell_sphere.h) against closed
// forms and against the general 2D quadrature (cell_quadrature.h), in double.
#include "../src/voxelize/cell_sphere.h"

#include <gtest/gtest.h>

#include <random>

#include "../src/voxelize/cell_quadrature.h"
#include "volsample/shapes/sphere.h"

namespace {

using namespace vs;
using voxelize_detail::ballBoxFraction;
using voxelize_detail::cellFraction;
using voxelize_detail::diskRectArea;

constexpr double kPi = 3.14159265358979323846;

TEST(CellSphere, DiskRectangleClosedForms) {
  EXPECT_NEAR(diskRectArea(1.0, -1, 1, 0, 1), kPi / 2.0, 1e-15);
  EXPECT_NEAR(diskRectArea(1.0, 0, 1, 0, 1), kPi / 4.0, 1e-15);
  EXPECT_NEAR(diskRectArea(4.0, -5, 5, -5, 5), 4.0 * kPi, 1e-14);
  EXPECT_NEAR(diskRectArea(4.0, -0.5, 0.5, -0.25, 0.75), 1.0, 1e-15);  // inside
  EXPECT_EQ(diskRectArea(1.0, 1.0, 2.0, -1, 1), 0.0);                  // outside
  // A segment: the part of the unit disk beyond x = 0.5.
  const double seg = std::acos(0.5) - 0.5 * std::sqrt(0.75);
  EXPECT_NEAR(diskRectArea(1.0, 0.5, 3, -3, 3), seg, 1e-15);
  // A corner region below y = -0.2 and left of x = 0.3, by inclusion-exclusion
  // of two segments and a quadrant-free check: both halves sum to the whole.
  const double a = diskRectArea(1.0, -2, 0.3, -2, -0.2), b = diskRectArea(1.0, -2, 0.3, -0.2, 2),
               c = diskRectArea(1.0, 0.3, 2, -2, 2);
  EXPECT_NEAR(a + b + c, kPi, 1e-14);
}

TEST(CellSphere, BallClosedForms) {
  // The whole ball, an octant, a half.
  EXPECT_NEAR(ballBoxFraction(Vec3(0), 1.0, Vec3(-2), Vec3(2)), 4.0 / 3.0 * kPi / 64.0, 1e-14);
  EXPECT_NEAR(ballBoxFraction(Vec3(0), 1.0, Vec3(0), Vec3(1)), kPi / 6.0, 1e-14);
  EXPECT_NEAR(ballBoxFraction(Vec3(0), 1.0, Vec3(-1, -1, 0), Vec3(1, 1, 1)), kPi / 6.0, 1e-14);
  EXPECT_NEAR(ballBoxFraction(Vec3(0), 3.0, Vec3(0, -1, -1), Vec3(1, 1, 1)), 1.0, 1e-15);
  // A cap: the part of the unit ball above z = 0.6, h = 0.4: pi h² (3 - h) / 3.
  const double cap = kPi * 0.16 * 2.6 / 3.0;
  EXPECT_NEAR(ballBoxFraction(Vec3(0), 1.0, Vec3(-1, -1, 0.6), Vec3(1, 1, 1.6)) * 4.0, cap, 1e-14);
  // No overlap.
  EXPECT_EQ(ballBoxFraction(Vec3(0), 1.0, Vec3(1.1, 0, 0), Vec3(2, 1, 1)), 0.0);
}

TEST(CellSphere, AgreesWithTheGeneralQuadrature) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  int partial = 0;
  for (const double radius : {2.7, 40.0, 613.0}) {
    const Sphere sphere(Vec3(0.17, -0.31, 0.05), radius);
    const Shape* shapes[1] = {&sphere};
    for (int n = 0; n < 150; ++n) {
      // A cell of varied shape near the surface.
      const Vec3 size(0.5 + 0.5 * (u(rng) + 1.0), 0.7 + 0.3 * u(rng), 1.0 + 0.4 * u(rng));
      Vec3 dir(u(rng), u(rng), u(rng));
      dir /= std::max(1e-9, glm::length(dir));
      const Vec3 centre = Vec3(0.17, -0.31, 0.05) + dir * (radius + 0.6 * u(rng));
      const Vec3 lo = centre - 0.5 * size, hi = centre + 0.5 * size;
      const double f = ballBoxFraction(sphere.center(), radius, lo, hi);
      const double q = cellFraction(shapes, lo, hi, 1e-9);
      worst = std::max(worst, std::abs(f - q));
      partial += f > 0.0 && f < 1.0;
      ASSERT_NEAR(f, q, 2e-9) << radius << " " << n;
    }
  }
  EXPECT_GT(partial, 400);
  RecordProperty("worst", std::to_string(worst));
}

// Balls much smaller than the cell: the general quadrature integrates over
// the part of the cross-section the ball's bounds cover, so the ball cannot
// fall between its starting nodes (unclipped, r = 0.05 read up to 2e-5 low
// and r = 0.2 up to 4e-6, in the cells below).
TEST(CellSphere, GeneralQuadratureSeesBallsSmallerThanTheCell) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int partial = 0;
  for (const double radius : {0.05, 0.2}) {
    for (int n = 0; n < 25; ++n) {
      const Vec3 centre(1.2 * u(rng), 1.2 * u(rng), 1.2 * u(rng));
      const Sphere sphere(centre, radius);
      const Shape* shapes[1] = {&sphere};
      for (int q = 0; q < 8; ++q) {  // the 8 unit cells of [-1, 1]^3
        const Vec3 lo(-1 + (q & 1), -1 + (q >> 1 & 1), -1 + (q >> 2)), hi = lo + Vec3(1.0);
        const double f = ballBoxFraction(centre, radius, lo, hi);
        if (f <= 0.0) continue;
        ++partial;
        ASSERT_NEAR(cellFraction(shapes, lo, hi, 1e-7), f, 1e-8) << radius << " " << n;
      }
    }
  }
  EXPECT_GT(partial, 40);
}

// Balls about a cell across, which span it: their silhouettes and the cell's
// edges both kink the integrand; split at the edges' crossings, the rule
// meets the 1e-7 it is asked for. The three fixed cases read 1.85e-7,
// 1.06e-7 and 6.8e-7 off before the split and the inner integrals' 8
// starting pieces (the last one 6.8e-7 with the split alone).
TEST(CellSphere, GeneralQuadratureMeetsItsToleranceOnBallsAboutACellAcross) {
  struct Case {
    Vec3 centre;
    double radius;
    Vec3 lo;
  };
  for (const Case& k : {Case{Vec3(-0.99599198249477283, -0.69808089220636915, 0.15428188165531695),
                             0.45, Vec3(-1, -1, 0)},
                        Case{Vec3(-0.41387565416370592, -0.92159338218001086, 0.98805036957630898),
                             0.6, Vec3(-1, -1, 0)},
                        Case{Vec3(0.086680360848826327, 0.65290018378565007, -0.71589056038587462),
                             0.7, Vec3(0, 0, -1)}}) {
    const Sphere sphere(k.centre, k.radius);
    const Shape* shapes[1] = {&sphere};
    const Vec3 hi = k.lo + Vec3(1.0);
    EXPECT_NEAR(cellFraction(shapes, k.lo, hi, 1e-7), ballBoxFraction(k.centre, k.radius, k.lo, hi),
                1e-7)
        << k.radius;
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int partial = 0;
  for (const double radius : {0.45, 0.6, 1.0}) {
    for (int n = 0; n < 12; ++n) {
      const Vec3 centre(1.2 * u(rng), 1.2 * u(rng), 1.2 * u(rng));
      const Sphere sphere(centre, radius);
      const Shape* shapes[1] = {&sphere};
      for (int q = 0; q < 8; ++q) {
        const Vec3 lo(-1 + (q & 1), -1 + (q >> 1 & 1), -1 + (q >> 2)), hi = lo + Vec3(1.0);
        const double f = ballBoxFraction(centre, radius, lo, hi);
        if (f <= 0.0 || f >= 1.0) continue;
        ++partial;
        ASSERT_NEAR(cellFraction(shapes, lo, hi, 1e-7), f, 1e-7) << radius << " " << n;
      }
    }
  }
  EXPECT_GT(partial, 60);
}

TEST(CellSphere, ConservesTheBallOverATiling) {
  // The fractions of a lattice of cells times their volume add up to the
  // ball's volume, whatever the lattice's offset and spacing.
  const Vec3 h(0.9, 1.1, 0.8);
  for (const double r : {0.3, 4.3}) {
    for (const Vec3 c : {Vec3(0.37, 0.21, -0.43), Vec3(0.0), Vec3(0.45, 0.55, 0.4)}) {
      double sum = 0.0;
      for (int k = -7; k <= 7; ++k)
        for (int j = -6; j <= 6; ++j)
          for (int i = -7; i <= 7; ++i) {
            const Vec3 lo = Vec3(i, j, k) * h;
            sum += ballBoxFraction(c, r, lo, lo + h) * h.x * h.y * h.z;
          }
      const double ball = 4.0 / 3.0 * kPi * r * r * r;
      EXPECT_NEAR(sum, ball, 1e-12 * ball) << r;
    }
  }
}

}  // namespace
