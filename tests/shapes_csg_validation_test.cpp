// CSG interval identities along rays, entities of CSG nodes, interval boolean
// operations, input validation of every primitive and the inlined shapes.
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
using test::Rng;

TEST(ShapeCsg, IntervalIdentitiesAlongRays) {
  auto a = std::make_shared<Sphere>(Vec3(0.4, 0.1, 0.0), 0.8);
  auto b = std::make_shared<Box>(Vec3(-0.3, 0, 0.1), Vec3(0.6, 0.5, 0.7),
                                 rotationFromEulerDeg({10, 20, 30}));
  auto c = std::make_shared<Torus>(Vec3(0.0), Vec3(0, 1, 0), 0.7, 0.2);
  std::vector<ShapePtr> ab{a, b};
  CsgShape uni(CsgOp::Union, ab), inter(CsgOp::Intersection, ab), diff(CsgOp::Difference, ab);
  CsgShape diff3(CsgOp::Difference, {a, b, c});
  Rng rng(13);
  IntervalList ia, ib, ic, iu, ii, id, id3;
  for (int ray = 0; ray < 500; ++ray) {
    Vec3 d = rng.unit();
    Vec3 o = rng.inBall(1.0) - 2.5 * d;
    double tmax = 5.0;
    a->rayIntervals(o, d, tmax, ia);
    b->rayIntervals(o, d, tmax, ib);
    c->rayIntervals(o, d, tmax, ic);
    uni.rayIntervals(o, d, tmax, iu);
    inter.rayIntervals(o, d, tmax, ii);
    diff.rayIntervals(o, d, tmax, id);
    diff3.rayIntervals(o, d, tmax, id3);
    double ma = intervalMeasure(ia), mb = intervalMeasure(ib);
    EXPECT_NEAR(intervalMeasure(iu) + intervalMeasure(ii), ma + mb, 1e-12);
    EXPECT_NEAR(intervalMeasure(id), ma - intervalMeasure(ii), 1e-12);
    for (int k = 0; k < 50; ++k) {
      double t = rng.uniform(0, tmax);
      bool inA = intervalContains(ia, t), inB = intervalContains(ib, t);
      bool inC = intervalContains(ic, t);
      EXPECT_EQ(intervalContains(iu, t), inA || inB);
      EXPECT_EQ(intervalContains(ii, t), inA && inB);
      EXPECT_EQ(intervalContains(id, t), inA && !inB);
      EXPECT_EQ(intervalContains(id3, t), inA && !inB && !inC);
      Vec3 x = o + t * d;
      double sd = diff3.signedDistance(x);
      if (std::abs(sd) > 1e-9) {
        EXPECT_EQ(sd < 0, inA && !inB && !inC);
      }
    }
  }
  // Bounds: union grows, intersection shrinks, difference keeps A's.
  Aabb ba = a->bounds(), bb = b->bounds();
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(uni.bounds().lo[k], std::min(ba.lo[k], bb.lo[k]));
    EXPECT_EQ(inter.bounds().hi[k], std::min(ba.hi[k], bb.hi[k]));
    EXPECT_EQ(diff.bounds().lo[k], ba.lo[k]);
  }
}

TEST(ShapeCsg, EntitiesComeFromTheDecidingChild) {
  auto a = std::make_shared<Box>(Box::fromMinMax({0, 0, 0}, {2, 2, 2}));
  auto b = std::make_shared<Sphere>(Vec3(2, 2, 2), 1.0);
  CsgShape diff(CsgOp::Difference, {a, b});
  auto cls = diff.entityClasses();
  ASSERT_EQ(cls.size(), 4u);
  EXPECT_EQ(cls[3], (EntityClass{EntityKind::Sphere, 1.0, 0}));
  // Inside the box, near the carved sphere: the sphere decides, sign flipped.
  EntityHit h = diff.nearestEntity({1.2, 1.2, 1.2});
  EXPECT_EQ(h.classIndex, 3);
  EXPECT_NEAR(h.distance, -(std::sqrt(3 * 0.64) - 1.0), 1e-12);
  EXPECT_NEAR(diff.signedDistance({1.2, 1.2, 1.2}), -(std::sqrt(3 * 0.64) - 1.0), 1e-12);
  h = diff.nearestEntity({0.1, 1.0, 1.0});
  EXPECT_EQ(h.classIndex, 0);
  EXPECT_NEAR(h.distance, -0.1, 1e-12);
  // Inside the sphere: outside the difference.
  EXPECT_GT(diff.signedDistance({1.9, 1.9, 1.9}), 0.0);
  // Difference of a plane-seeing ball: A inside, B a half-space -> flipped plane.
  auto slab = std::make_shared<Box>(Box::fromMinMax({-5, -5, 1}, {5, 5, 9}));
  CsgShape cut(CsgOp::Difference, {a, slab});
  LocalShape ls = cut.localShape({1, 1, 0.9}, 0.3);
  EXPECT_EQ(ls.kind, Kind::Plane);
  EXPECT_NEAR(ls.a, -0.1, 1e-12);
}

TEST(ShapeIntervals, BooleanOpsMatchPointwise) {
  Rng rng(14);
  auto randomList = [&]() {
    IntervalList l;
    int n = int(rng.uniform(0, 6));
    for (int i = 0; i < n; ++i) {
      double a = rng.uniform(0, 10), w = rng.uniform(0, 2);
      l.push_back({a, a + w});
    }
    normalizeIntervals(l);
    return l;
  };
  IntervalList out;
  for (int trial = 0; trial < 500; ++trial) {
    IntervalList a = randomList(), b = randomList();
    for (size_t i = 1; i < a.size(); ++i) ASSERT_LT(a[i - 1].t1, a[i].t0);
    IntervalList u, in, df;
    intervalUnion(a, b, u);
    intervalIntersection(a, b, in);
    intervalDifference(a, b, df);
    for (const IntervalList* l : {&u, &in, &df})
      for (size_t i = 0; i < l->size(); ++i) {
        ASSERT_LT((*l)[i].t0, (*l)[i].t1);
        if (i > 0) {
          ASSERT_LE((*l)[i - 1].t1, (*l)[i].t0);
        }
      }
    for (int k = 0; k < 200; ++k) {
      double t = rng.uniform(-1, 13);
      bool ia = intervalContains(a, t), ib = intervalContains(b, t);
      // Skip the exact boundaries, where closed/open conventions differ.
      bool edge = false;
      for (const IntervalList* l : {&a, &b})
        for (const Interval& x : *l) edge = edge || t == x.t0 || t == x.t1;
      if (edge) continue;
      ASSERT_EQ(intervalContains(u, t), ia || ib);
      ASSERT_EQ(intervalContains(in, t), ia && ib);
      ASSERT_EQ(intervalContains(df, t), ia && !ib);
    }
    out = a;
    clipIntervals(out, 2.0, 7.0);
    IntervalList window{{2.0, 7.0}}, clipped;
    intervalIntersection(a, window, clipped);
    EXPECT_NEAR(intervalMeasure(out), intervalMeasure(clipped), 1e-12);
  }
}

// ---------------------------------------------------------------------------

template <class F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ShapeValidation, BadInputsThrow) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::string, std::function<void()>>> bad = {
      {"sphere nan",
       [&] {
         Sphere({nan, 0, 0}, 1);
       }},
      {"sphere r<0",
       [] {
         Sphere({0, 0, 0}, -2);
       }},
      {"sphere r=0",
       [] {
         Sphere({0, 0, 0}, 0);
       }},
      {"sphere r inf",
       [&] {
         Sphere({0, 0, 0}, inf);
       }},
      {"box zero",
       [] {
         Box({0, 0, 0}, {1, 0, 1});
       }},
      {"box negative",
       [] {
         Box({0, 0, 0}, {1, -1, 1});
       }},
      {"box skew",
       [] {
         Box({0, 0, 0}, {1, 1, 1}, Mat3(1.0) * 2.0);
       }},
      {"box minmax",
       [] {
         Box::fromMinMax({0, 0, 0}, {1, 1, 0});
       }},
      {"box minmax nan",
       [&] {
         Box::fromMinMax({0, 0, 0}, {1, nan, 1});
       }},
      {"cylinder coincide",
       [] {
         Cylinder({1, 1, 1}, {1, 1, 1}, 1);
       }},
      {"cylinder radius",
       [] {
         Cylinder({0, 0, 0}, {0, 0, 1}, 0);
       }},
      {"cylinder inf",
       [&] {
         Cylinder({0, 0, 0}, {0, inf, 1}, 1);
       }},
      {"cone coincide",
       [] {
         Cone({0, 0, 0}, {0, 0, 0}, 1);
       }},
      {"cone radius",
       [] {
         Cone({0, 0, 0}, {0, 0, 1}, -1);
       }},
      {"torus minor>=major",
       [] {
         Torus({0, 0, 0}, {0, 0, 1}, 1, 1);
       }},
      {"torus axis",
       [] {
         Torus({0, 0, 0}, {0, 0, 0}, 2, 1);
       }},
      {"torus minor",
       [] {
         Torus({0, 0, 0}, {0, 0, 1}, 2, 0);
       }},
      {"disk normal",
       [] {
         Disk({0, 0, 0}, {0, 0, 0}, 1, 0);
       }},
      {"disk thickness",
       [] {
         Disk({0, 0, 0}, {0, 0, 1}, 1, -0.1);
       }},
      {"disk radius",
       [] {
         Disk({0, 0, 0}, {0, 0, 1}, 0, 0.1);
       }},
      {"polygon 2",
       [] {
         Polygon({{0, 0, 0}, {1, 0, 0}}, 0);
       }},
      {"polygon repeat",
       [] {
         Polygon({{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 0);
       }},
      {"polygon closed",
       [] {
         Polygon({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}}, 0);
       }},
      {"polygon collinear",
       [] {
         Polygon({{0, 0, 0}, {1, 1, 1}, {3, 3, 3}}, 0);
       }},
      {"polygon 2 distinct",
       [] {
         Polygon({{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {1, 0, 0}}, 0);
       }},
      {"polygon bowtie",
       [] {
         Polygon({{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}}, 0);
       }},
      {"polygon fold",
       [] {
         Polygon({{0, 0, 0}, {2, 0, 0}, {1, 0, 0}, {1, 1, 0}}, 0);
       }},
      {"polygon touch",
       [] {
         Polygon({{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {1, 0, 0}, {0, 2, 0}}, 0);
       }},
      {"polygon nan",
       [&] {
         Polygon({{0, 0, 0}, {1, 0, 0}, {0, nan, 0}}, 0);
       }},
      {"polygon thickness",
       [] {
         Polygon({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, -1);
       }},
      {"capsule coincide",
       [] {
         Capsule({1, 2, 3}, {1, 2, 3}, 1);
       }},
      {"capsule radius",
       [] {
         Capsule({0, 0, 0}, {1, 2, 3}, -1);
       }},
      {"polyline 1",
       [] {
         Polyline({{0, 0, 0}}, 1);
       }},
      {"polyline repeat",
       [] {
         Polyline({{0, 0, 0}, {1, 0, 0}, {1, 0, 0}}, 1);
       }},
      {"polyline radius",
       [] {
         Polyline({{0, 0, 0}, {1, 0, 0}}, 0);
       }},
      {"csg empty", [] { CsgShape(CsgOp::Union, {}); }},
      {"csg null", [] { CsgShape(CsgOp::Union, {nullptr}); }},
      {"transform null", [] { TransformedShape(nullptr, Mat3(1.0), Vec3(0.0), 1.0); }},
      {"transform scale",
       [] { TransformedShape(std::make_shared<Sphere>(Vec3(0.0), 1), Mat3(1.0), Vec3(0.0), 0); }},
      {"transform skew",
       [] {
         Mat3 m(1.0);
         m[0][1] = 0.3;
         TransformedShape(std::make_shared<Sphere>(Vec3(0.0), 1), m, Vec3(0.0), 1);
       }},
      {"axis angle zero",
       [] {
         rotationFromAxisAngle({0, 0, 0}, 10);
       }},
  };
  for (const auto& [name, f] : bad) {
    std::string msg = errorOf(f);
    EXPECT_FALSE(msg.empty()) << name << " did not throw vs::Error";
  }
  EXPECT_EQ(errorOf([] { Sphere({0, 0, 0}, -2); }), "radius must be positive (got -2)");
  EXPECT_EQ(errorOf([&] { Sphere({0, nan, 0}, 1); }), "non-finite number in center");
  EXPECT_EQ(errorOf([] { Cylinder({1, 1, 1}, {1, 1, 1}, 1); }), "cylinder base and top coincide");
  EXPECT_EQ(errorOf([] {
              Polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.8}}, 0);
            }).find("not coplanar (vertex 3 is 0.8 off the plane)") != std::string::npos,
            true);
  EXPECT_NE(errorOf([] {
              Polygon({{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}}, 0);
            }).find("self-intersecting"),
            std::string::npos);
  // Valid edge cases do not throw.
  EXPECT_EQ(errorOf([] { Disk({0, 0, 0}, {0, 0, 1}, 1, 0); }), "");
  EXPECT_EQ(errorOf([] { Polygon({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {1, 1, 0}}, 0); }), "");
}

// The inlined kernels (shapes/inlined.h): each shape of InlinedShapes names
// its own index, the dispatch reaches it with its own type, a moved sphere or
// box keeps it, and every other shape has none.
TEST(ShapeInlined, EachInlinedShapeNamesItsIndexAndOthersNone) {
  const auto sphere = std::make_shared<Sphere>(Vec3(1, 2, 3), 2.5);
  const auto box =
      std::make_shared<Box>(Vec3(0), Vec3(1, 2, 3), rotationFromEulerDeg({10, 20, 30}));
  const auto capsule = std::make_shared<Capsule>(Vec3(0), Vec3(4, 0, 0), 1.5);
  EXPECT_EQ(sphere->inlinedKernel(), inlinedIndex<Sphere>());
  EXPECT_EQ(box->inlinedKernel(), inlinedIndex<Box>());
  EXPECT_EQ(capsule->inlinedKernel(), inlinedIndex<Capsule>());
  EXPECT_GE(inlinedIndex<Sphere>(), 0);
  EXPECT_NE(inlinedIndex<Sphere>(), inlinedIndex<Box>());
  EXPECT_NE(inlinedIndex<Box>(), inlinedIndex<Capsule>());
  EXPECT_NE(inlinedIndex<Sphere>(), inlinedIndex<Capsule>());
  EXPECT_EQ(inlinedIndex<Cylinder>(), -1);
  const ShapePtr others[] = {
      std::make_shared<Cylinder>(Vec3(0), Vec3(0, 0, 2), 1.0),
      std::make_shared<Torus>(Vec3(0), Vec3(0, 0, 1), 3.0, 1.0),
      std::make_shared<Polyline>(std::vector<Vec3>{Vec3(0), Vec3(1, 0, 0), Vec3(1, 1, 0)}, 0.5),
      std::make_shared<TransformedShape>(std::make_shared<Cylinder>(Vec3(0), Vec3(0, 0, 2), 1.0),
                                         rotationFromEulerDeg({0, 0, 30}), Vec3(1, 0, 0)),
  };
  for (const ShapePtr& s : others) {
    EXPECT_EQ(s->inlinedKernel(), -1);
    EXPECT_FALSE(visitInlined(*s, [](const auto&) { ADD_FAILURE() << "visited"; }));
  }
  const auto kind = [](const Shape& s) {
    std::string seen;
    const bool visited = visitInlined(s, [&](const auto& k) {
      using S = std::decay_t<decltype(k)>;
      seen = std::is_same_v<S, Sphere> ? "sphere" : std::is_same_v<S, Box> ? "box" : "capsule";
      EXPECT_EQ(&k, &s);
    });
    return visited ? seen : std::string("none");
  };
  EXPECT_EQ(kind(*sphere), "sphere");
  EXPECT_EQ(kind(*box), "box");
  EXPECT_EQ(kind(*capsule), "capsule");
  const Mat3 R = rotationFromEulerDeg({15, -40, 70});
  EXPECT_EQ(kind(*movedShape(sphere, R, Vec3(1, 2, 3))), "sphere");
  EXPECT_EQ(kind(*movedShape(box, R, Vec3(1, 2, 3))), "box");
  // The round ones describe themselves as their RoundSolid.
  static_assert(isRound<Sphere> && isRound<Capsule> && !isRound<Box>);
  const RoundSolid rs = sphere->roundSolid(), rc = capsule->roundSolid();
  EXPECT_FALSE(rs.capsule);
  EXPECT_EQ(rs.a, sphere->center());
  EXPECT_EQ(rs.radius, 2.5);
  EXPECT_TRUE(rc.capsule);
  EXPECT_EQ(rc.b, capsule->b());
  EXPECT_EQ(rc.length, 4.0);
  EXPECT_EQ(rc.radius, 1.5);
}

}  // namespace
}  // namespace vs
