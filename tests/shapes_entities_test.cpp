// Entity classification of the geometric primitives at known points, polygon and
// polyline distances against brute force, torus ray roots and transforms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "shapes_support.h"
#include "volsample/core/error.h"
#include "volsample/shapes/all.h"
#include "volsample/shapes/inlined.h"

namespace vs {
namespace {

using Kind = LocalShape::Kind;
using test::lShape;
using test::Rng;

// ---------------------------------------------------------------------------
// Hand-picked entities.

TEST(ShapeEntities, BoxFaceEdgeCorner) {
  Box box = Box::fromMinMax({0, 0, 0}, {2, 2, 2});
  auto cls = box.entityClasses();
  ASSERT_EQ(cls.size(), 3u);
  EXPECT_EQ(cls[0], (EntityClass{EntityKind::SolidFace, 0, 0}));
  EXPECT_EQ(cls[1], (EntityClass{EntityKind::SolidEdge, kPi / 2, 0}));
  EXPECT_EQ(cls[2], (EntityClass{EntityKind::SolidVertex, 0, 0}));
  auto expectHit = [&](Vec3 p, int c, double d) {
    EntityHit h = box.nearestEntity(p);
    EXPECT_EQ(h.classIndex, c) << p.x << "," << p.y << "," << p.z;
    EXPECT_NEAR(h.distance, d, 1e-12);
  };
  expectHit({1, 1, 2.5}, 0, 0.5);
  expectHit({2.3, 1, 2.4}, 1, 0.5);
  expectHit({2.3, 2.4, -1.2}, 2, 1.3);
  expectHit({1, 1.2, 1.5}, 0, -0.5);
  expectHit({-0.25, 1.9, 0.1}, 0, 0.25);
  EXPECT_NEAR(box.signedDistance({2.3, 2.4, -1.2}), 1.3, 1e-12);
  EXPECT_NEAR(box.signedDistance({1, 1, 1}), -1.0, 1e-12);
}

TEST(ShapeEntities, RotatedBoxMatchesAxisAligned) {
  Mat3 R = rotationFromEulerDeg({0, 0, 90});
  Box rotated(Vec3(1, 2, 3), Vec3(1, 0.5, 0.25), R);
  Box aligned = Box::fromMinMax({0.5, 1, 2.75}, {1.5, 3, 3.25});  // local x is world y
  Rng rng(8);
  for (int i = 0; i < 1000; ++i) {
    Vec3 p = Vec3(1, 2, 3) + 2.0 * rng.inBall(1.0);
    EXPECT_NEAR(rotated.signedDistance(p), aligned.signedDistance(p), 1e-12);
    EXPECT_EQ(rotated.nearestEntity(p).classIndex, aligned.nearestEntity(p).classIndex);
  }
}

TEST(ShapeEntities, CylinderCapsSideRim) {
  Cylinder cyl({0, 0, 0}, {0, 0, 2}, 1.0);
  auto cls = cyl.entityClasses();
  ASSERT_EQ(cls.size(), 3u);
  EXPECT_EQ(cls[1], (EntityClass{EntityKind::Tube, 1.0, 0}));
  EXPECT_EQ(cls[2], (EntityClass{EntityKind::SolidEdge, kPi / 2, 0}));
  auto expectHit = [&](Vec3 p, int c, double d) {
    EntityHit h = cyl.nearestEntity(p);
    EXPECT_EQ(h.classIndex, c) << p.x << "," << p.y << "," << p.z;
    EXPECT_NEAR(h.distance, d, 1e-12);
  };
  expectHit({1.3, 0, 2.4}, 2, 0.5);
  expectHit({0, -1.3, -0.4}, 2, 0.5);
  expectHit({0.5, 0, -0.3}, 0, 0.3);
  expectHit({1.5, 0, 1}, 1, 0.5);
  expectHit({0.9, 0, 1}, 1, -0.1);
  expectHit({0, 0, 1.95}, 0, -0.05);
}

TEST(ShapeEntities, ConeBaseSideRimApex) {
  Cone cone({0, 0, 0}, {0, 0, 1}, 1.0);
  auto cls = cone.entityClasses();
  ASSERT_EQ(cls.size(), 3u);
  EXPECT_EQ(cls[1].kind, EntityKind::SolidEdge);
  EXPECT_NEAR(cls[1].param, kPi / 4, 1e-15);
  EXPECT_EQ(cls[2].kind, EntityKind::SolidVertex);
  EXPECT_NEAR(cls[2].param, kPi / 4, 1e-15);
  auto expectHit = [&](Vec3 p, int c, double d) {
    EntityHit h = cone.nearestEntity(p);
    EXPECT_EQ(h.classIndex, c) << p.x << "," << p.y << "," << p.z;
    EXPECT_NEAR(h.distance, d, 1e-12);
  };
  expectHit({0, 0, 1.5}, 2, 0.5);
  expectHit({0.2, 0, -0.3}, 0, 0.3);
  expectHit({1.3, 0, -0.4}, 1, 0.5);
  expectHit({0.6, 0, 0.6}, 0, 0.2 / std::sqrt(2.0));
  expectHit({0, 0.2, 0.1}, 0, -0.1);
  // Obtuse cone: the half-angle at the apex and the rim angle are complementary.
  Cone flat({0, 0, 0}, {0, 0, 0.5}, 2.0);
  EXPECT_NEAR(flat.entityClasses()[2].param, std::atan(4.0), 1e-15);
  EXPECT_NEAR(flat.entityClasses()[1].param, std::atan(0.25), 1e-15);
}

TEST(ShapeEntities, DiskFaceAndRim) {
  Disk disk({0, 0, 0}, {0, 0, 2}, 1.0, 0.2);
  EXPECT_EQ(disk.entityClasses()[0], (EntityClass{EntityKind::PlateFace, 0.2, 0}));
  EXPECT_EQ(disk.entityClasses()[1], (EntityClass{EntityKind::PlateEdge, 0.2, 0}));
  EntityHit h = disk.nearestEntity({0.5, 0, 0.3});
  EXPECT_EQ(h.classIndex, 0);
  EXPECT_NEAR(h.distance, 0.2, 1e-12);
  h = disk.nearestEntity({1.3, 0, -0.4});
  EXPECT_EQ(h.classIndex, 1);
  EXPECT_NEAR(h.distance, 0.5, 1e-12);
  EXPECT_NEAR(disk.signedDistance({1.3, 0, -0.4}), std::hypot(0.3, 0.3), 1e-12);
  h = disk.nearestEntity({0.5, 0.1, 0.05});
  EXPECT_EQ(h.classIndex, 0);
  EXPECT_NEAR(h.distance, -0.05, 1e-12);
}

TEST(ShapeEntities, CapsuleTubeAndEnds) {
  Capsule cap({0, 0, 0}, {2, 0, 0}, 0.5);
  EntityHit h = cap.nearestEntity({1, 0.8, 0});
  EXPECT_EQ(h.classIndex, 0);
  EXPECT_NEAR(h.distance, 0.3, 1e-12);
  h = cap.nearestEntity({-0.6, 0.8, 0});
  EXPECT_EQ(h.classIndex, 1);
  EXPECT_NEAR(h.distance, 0.5, 1e-12);
  h = cap.nearestEntity({2.1, 0, 0.1});
  EXPECT_EQ(h.classIndex, 1);
  EXPECT_NEAR(h.distance, std::sqrt(0.02) - 0.5, 1e-12);
}

TEST(ShapeEntities, PolygonVerticesIncludingReflex) {
  for (bool clockwise : {false, true}) {
    SCOPED_TRACE(clockwise ? "clockwise" : "counter-clockwise");
    std::vector<Vec3> v = lShape();
    if (clockwise) std::reverse(v.begin(), v.end());
    Polygon poly(v, 0.2);
    auto cls = poly.entityClasses();
    ASSERT_EQ(cls.size(), 4u);
    EXPECT_EQ(cls[0], (EntityClass{EntityKind::PlateFace, 0.2, 0}));
    EXPECT_EQ(cls[1], (EntityClass{EntityKind::PlateEdge, 0.2, 0}));
    int convex = -1, reflex = -1;
    for (int i = 2; i < 4; ++i) {
      EXPECT_EQ(cls[size_t(i)].kind, EntityKind::PlateVertex);
      EXPECT_EQ(cls[size_t(i)].param, 0.2);
      if (std::abs(cls[size_t(i)].param2 - kPi / 2) < 1e-12) convex = i;
      if (std::abs(cls[size_t(i)].param2 - 3 * kPi / 2) < 1e-12) reflex = i;
    }
    ASSERT_GE(convex, 0);
    ASSERT_GE(reflex, 0);
    // The reflex vertex (1, 1) has interior angle 3pi/2.
    size_t reflexIndex = clockwise ? 2 : 3;
    EXPECT_NEAR(poly.interiorAngles()[reflexIndex], 3 * kPi / 2, 1e-12);
    auto expectHit = [&](Vec3 p, int c, double d) {
      EntityHit h = poly.nearestEntity(p);
      EXPECT_EQ(h.classIndex, c) << p.x << "," << p.y << "," << p.z;
      EXPECT_NEAR(h.distance, d, 1e-12);
    };
    expectHit({2.3, -0.4, 0.1}, convex, std::sqrt(0.09 + 0.16 + 0.01));
    expectHit({-0.1, 2.2, -0.2}, convex, std::sqrt(0.01 + 0.04 + 0.04));
    // Outside, next to the reflex corner, an edge is nearer than the vertex.
    expectHit({1.3, 1.1, 0.5}, 1, std::hypot(0.1, 0.5));
    expectHit({1.1, 1.3, 0.5}, 1, std::hypot(0.1, 0.5));
    expectHit({0.5, 0.5, 0.05}, 0, -0.05);
    expectHit({0.5, 0.5, 0.4}, 0, 0.3);
    expectHit({1.5, 0.5, 0.0}, 0, -0.1);
    // Exact SDF at a few points.
    EXPECT_NEAR(poly.signedDistance({1.3, 1.1, 0.05}), 0.1, 1e-12);
    EXPECT_NEAR(poly.signedDistance({1.3, 1.1, 0.5}), std::hypot(0.1, 0.4), 1e-12);
    EXPECT_NEAR(poly.signedDistance({1.5, 0.95, 0.0}), -0.05, 1e-12);
    EXPECT_NEAR(poly.signedDistance({2.3, -0.4, 0.1}), 0.5, 1e-12);
  }
}

// 2D distance to a simple polygon by an independent brute force (winding number).
double bruteSigned2d(const std::vector<Vec2>& v, const Vec2& q) {
  double best = 1e300;
  double wind = 0.0;
  for (size_t i = 0; i < v.size(); ++i) {
    Vec2 a = v[i], b = v[(i + 1) % v.size()];
    for (int k = 0; k <= 2000; ++k)
      best = std::min(best, glm::length(a + (b - a) * (k / 2000.0) - q));
    wind += std::atan2((a - q).x * (b - q).y - (a - q).y * (b - q).x, glm::dot(a - q, b - q));
  }
  return std::abs(wind) > kPi ? -best : best;
}

TEST(ShapeEntities, PolygonSdfMatchesBruteForce) {
  std::vector<Vec3> v3;
  std::vector<Vec2> v2;
  for (int i = 0; i < 10; ++i) {
    double a = 2 * kPi * i / 10, r = i % 2 ? 0.45 : 1.1;
    v2.push_back({r * std::cos(a), r * std::sin(a)});
    v3.push_back({v2.back().x, v2.back().y, 0.0});
  }
  Polygon flat(v3, 0.0);
  Rng rng(9);
  IntervalList iv;
  for (int i = 0; i < 300; ++i) {
    Vec2 q(rng.uniform(-1.4, 1.4), rng.uniform(-1.4, 1.4));
    double z = rng.uniform(-0.5, 0.5);
    double d2 = bruteSigned2d(v2, q);
    double expect = d2 <= 0 ? std::abs(z) : std::hypot(d2, z);
    EXPECT_NEAR(flat.signedDistance({q.x, q.y, z}), expect, 2e-3);
  }
  flat.rayIntervals({0, 0, -1}, {0, 0, 1}, 3.0, iv);
  EXPECT_TRUE(iv.empty());
}

TEST(ShapeEntities, FlatDiskIsDistanceToDisk) {
  Disk disk({0.2, 0.1, 0}, {0, 1, 0}, 1.0, 0.0);
  Rng rng(10);
  IntervalList iv;
  for (int i = 0; i < 500; ++i) {
    Vec3 p = rng.inBall(2.0) + Vec3(0.2, 0.1, 0);
    Vec3 w = p - Vec3(0.2, 0.1, 0);
    double rho = std::hypot(w.x, w.z);
    double expect = rho <= 1 ? std::abs(w.y) : std::hypot(rho - 1, w.y);
    EXPECT_NEAR(disk.signedDistance(p), expect, 1e-12);
    disk.rayIntervals(p, rng.unit(), 5.0, iv);
    EXPECT_TRUE(iv.empty());
  }
}

TEST(ShapePolyline, HierarchyMatchesBruteForce) {
  Rng rng(15);
  std::vector<Vec3> pts{Vec3(0.0)};
  for (int i = 0; i < 300; ++i) pts.push_back(pts.back() + 0.2 * rng.unit());
  const double radius = 0.07;
  Polyline line(pts, radius);
  std::vector<Capsule> caps;
  for (size_t i = 0; i + 1 < pts.size(); ++i) caps.emplace_back(pts[i], pts[i + 1], radius);
  const Aabb region = line.bounds().dilated(0.2);
  IntervalList iv, piece, all;
  for (int i = 0; i < 2000; ++i) {
    Vec3 p = rng.inBox(region);
    double best = 1e300;
    size_t bi = 0;
    int near = 0;
    for (size_t k = 0; k < caps.size(); ++k) {
      double d = caps[k].sdf(p);
      if (d < best) {
        best = d;
        bi = k;
      }
    }
    ASSERT_EQ(line.signedDistance(p), best);
    EntityHit h = line.nearestEntity(p), hb = caps[bi].nearestEntity(p);
    EXPECT_EQ(h.classIndex, hb.classIndex);
    EXPECT_EQ(h.distance, hb.distance);
    double r = rng.uniform(0.01, 0.1);
    for (const Capsule& c : caps) near += c.sdf(p) < r;
    LocalShape ls = line.localShape(p, r);
    if (near == 0) {
      EXPECT_EQ(ls.kind, Kind::Outside);
    } else if (near == 1) {
      EXPECT_EQ(ls.kind, caps[bi].localShape(p, r).kind);
    } else if (ls.kind != Kind::Inside) {
      EXPECT_EQ(ls.kind, Kind::Complex);
    }
  }
  for (int ray = 0; ray < 300; ++ray) {
    Vec3 d = rng.unit(), o = rng.inBox(region) - d;
    line.rayIntervals(o, d, 3.0, iv);
    all.clear();
    for (const Capsule& c : caps) {
      c.rayIntervals(o, d, 3.0, piece);
      all.insert(all.end(), piece.begin(), piece.end());
    }
    normalizeIntervals(all);
    ASSERT_EQ(iv.size(), all.size());
    for (size_t k = 0; k < iv.size(); ++k) {
      EXPECT_EQ(iv[k].t0, all[k].t0);
      EXPECT_EQ(iv[k].t1, all[k].t1);
    }
  }
}

// ---------------------------------------------------------------------------

TEST(ShapeTorus, RayRootsAreAccurateAndComplete) {
  Torus torus(Vec3(0.1, -0.2, 0.3), Vec3(0.2, 1, 0.4), 1.0, 0.3);
  Rng rng(11);
  IntervalList iv;
  for (int ray = 0; ray < 2000; ++ray) {
    Vec3 d = rng.unit();
    // Many rays pass close to the tube, some graze it.
    Vec3 o = Vec3(0.1, -0.2, 0.3) + rng.inBall(1.5) - 3.0 * d;
    torus.rayIntervals(o, d, 6.0, iv);
    for (const Interval& x : iv) {
      for (double t : {x.t0, x.t1})
        if (t > 0 && t < 6.0) {
          ASSERT_LT(std::abs(torus.signedDistance(o + t * d)), 1e-9);
        }
    }
    // No inside stretch is missed: fine sampling finds nothing outside the intervals.
    for (int k = 0; k <= 600; ++k) {
      double t = 6.0 * k / 600;
      double sd = torus.signedDistance(o + t * d);
      if (std::abs(sd) > 1e-9) {
        ASSERT_EQ(sd < 0, intervalContains(iv, t)) << "ray " << ray;
      }
    }
  }
  // Along the axis the ray passes through the hole.
  torus.rayIntervals(Vec3(0.1, -0.2, 0.3) - 3.0 * torus.axis(), torus.axis(), 6.0, iv);
  EXPECT_TRUE(iv.empty());
  // Through the centre in the equatorial plane: two pieces of length 2 * minor.
  Vec3 side = glm::normalize(glm::cross(torus.axis(), Vec3(1, 0, 0)));
  torus.rayIntervals(Vec3(0.1, -0.2, 0.3) - 2.0 * side, side, 4.0, iv);
  ASSERT_EQ(iv.size(), 2u);
  EXPECT_NEAR(iv[0].t0, 0.7, 1e-12);
  EXPECT_NEAR(iv[0].t1, 1.3, 1e-12);
  EXPECT_NEAR(iv[1].t0, 2.7, 1e-12);
  EXPECT_NEAR(iv[1].t1, 3.3, 1e-12);
}

// ---------------------------------------------------------------------------

TEST(ShapeTransform, UnitSphereEqualsSphere) {
  Mat3 R = rotationFromEulerDeg({33, -71, 12});
  Vec3 T(1, -2, 0.5);
  auto unit = std::make_shared<Sphere>(Vec3(0.0), 1.0);
  TransformedShape ts(unit, R, T, 2.5);
  Sphere s(T, 2.5);
  EXPECT_EQ(ts.entityClasses()[0], (EntityClass{EntityKind::Sphere, 2.5, 0}));
  Aabb b = ts.bounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(b.lo[a], T[a] - 2.5 + 1e-12);
    EXPECT_GE(b.hi[a], T[a] + 2.5 - 1e-12);
  }
  Rng rng(12);
  IntervalList a1, a2;
  for (int i = 0; i < 1000; ++i) {
    Vec3 p = T + rng.inBall(5.0);
    EXPECT_NEAR(ts.signedDistance(p), s.signedDistance(p), 1e-12);
    EXPECT_NEAR(ts.nearestEntity(p).distance, s.nearestEntity(p).distance, 1e-12);
    double r = rng.uniform(0.1, 1.5);
    LocalShape l1 = ts.localShape(p, r), l2 = s.localShape(p, r);
    EXPECT_EQ(l1.kind, l2.kind);
    EXPECT_NEAR(l1.a, l2.a, 1e-12);
    EXPECT_NEAR(l1.b, l2.b, 1e-12);
    Vec3 d = rng.unit();
    ts.rayIntervals(p, d, 4.0, a1);
    s.rayIntervals(p, d, 4.0, a2);
    ASSERT_EQ(a1.size(), a2.size());
    for (size_t k = 0; k < a1.size(); ++k) {
      EXPECT_NEAR(a1[k].t0, a2[k].t0, 1e-12);
      EXPECT_NEAR(a1[k].t1, a2[k].t1, 1e-12);
    }
  }
}

TEST(ShapeTransform, ClassesScaleLengthsNotAngles) {
  std::vector<Vec3> v = lShape();
  TransformedShape ts(std::make_shared<Polygon>(v, 0.2), Mat3(1.0), Vec3(0.0), 3.0);
  auto cls = ts.entityClasses();
  EXPECT_NEAR(cls[0].param, 0.6, 1e-15);
  EXPECT_NEAR(cls[3].param, 0.6, 1e-15);
  EXPECT_NEAR(cls[3].param2, Polygon(v, 0.2).entityClasses()[3].param2, 1e-15);
  TransformedShape tc(std::make_shared<Cone>(Vec3(0.0), Vec3(0, 0, 1), 1.0), Mat3(1.0), Vec3(0.0),
                      2.0);
  EXPECT_NEAR(tc.entityClasses()[2].param, kPi / 4, 1e-15);
}

TEST(ShapeTransform, RotationHelpers) {
  auto near = [](const Vec3& a, const Vec3& b) { return glm::length(a - b) < 1e-12; };
  EXPECT_TRUE(near(rotationFromEulerDeg({90, 0, 0}) * Vec3(0, 1, 0), Vec3(0, 0, 1)));
  EXPECT_TRUE(near(rotationFromEulerDeg({0, 90, 0}) * Vec3(0, 0, 1), Vec3(1, 0, 0)));
  EXPECT_TRUE(near(rotationFromEulerDeg({0, 0, 90}) * Vec3(1, 0, 0), Vec3(0, 1, 0)));
  // XYZ order: x first, then y (y -> z -> x).
  EXPECT_TRUE(near(rotationFromEulerDeg({90, 90, 0}) * Vec3(0, 1, 0), Vec3(1, 0, 0)));
  EXPECT_TRUE(near(rotationFromAxisAngle({0, 0, 5}, 90) * Vec3(1, 0, 0), Vec3(0, 1, 0)));
  Mat3 m = rotationFromAxisAngle({1, 2, -0.5}, 123);
  EXPECT_NEAR(glm::determinant(m), 1.0, 1e-12);
  Vec3 axis = glm::normalize(Vec3(1, 2, -0.5));
  EXPECT_TRUE(near(m * axis, axis));
  EXPECT_NEAR(glm::dot(m * Vec3(1, 0, 0), Vec3(1, 0, 0)),
              std::cos(123 * kPi / 180) + (1 - std::cos(123 * kPi / 180)) * axis.x * axis.x, 1e-12);
}

}  // namespace
}  // namespace vs
