// Property tests of the geometric primitives: sdf sign against ray membership,
// exactness of the distance, Lipschitz continuity, ray endpoints on the surface,
// local-shape answers verified by Monte Carlo, entity classification at known
// points, input validation, transforms and CSG interval identities.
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

// Geometric sets a local-shape answer may refer to, per test shape.
struct PlaneF {
  Vec3 c, n;
};
struct SlabF {
  Vec3 c, n;
  double t;
};
struct TubeF {
  Vec3 c, u;
};
struct Features {
  std::vector<PlaneF> planes;
  std::vector<SlabF> slabs;
  std::vector<Vec3> spheres;
  std::vector<TubeF> tubes;
  void add(const Features& f) {
    planes.insert(planes.end(), f.planes.begin(), f.planes.end());
    slabs.insert(slabs.end(), f.slabs.begin(), f.slabs.end());
    spheres.insert(spheres.end(), f.spheres.begin(), f.spheres.end());
    tubes.insert(tubes.end(), f.tubes.begin(), f.tubes.end());
  }
};

struct Case {
  std::string name;
  ShapePtr shape;
  double scale = 1.0;
  bool exactOutside = true;  // |sdf| is the true distance outside
  bool exactInside = true;   // ... and inside
  bool hitIsSdf = true;      // nearestEntity().distance == sdf (solids)
  bool hasVolume = true;
  Features f;
  std::vector<Kind> expectKinds;  // kinds localShape must produce at least once
};

Features boxFeatures(const Vec3& c, const Vec3& e, const Mat3& R) {
  Features f;
  for (int a = 0; a < 3; ++a) {
    f.planes.push_back({c + e[a] * R[a], R[a]});
    f.planes.push_back({c - e[a] * R[a], -R[a]});
    f.slabs.push_back({c, R[a], 2 * e[a]});
  }
  return f;
}

Features cylinderFeatures(const Vec3& b, const Vec3& t, double) {
  Features f;
  Vec3 u = glm::normalize(t - b);
  f.planes.push_back({b, -u});
  f.planes.push_back({t, u});
  f.slabs.push_back({0.5 * (b + t), u, glm::length(t - b)});
  f.tubes.push_back({b, u});
  return f;
}

Features capsuleFeatures(const Vec3& a, const Vec3& b) {
  Features f;
  f.tubes.push_back({a, glm::normalize(b - a)});
  f.spheres.push_back(a);
  f.spheres.push_back(b);
  return f;
}

std::vector<Case> makeCases() {
  std::vector<Case> cs;
  {
    Case c{"sphere", std::make_shared<Sphere>(Vec3(0.3, -0.2, 0.5), 1.1), 1.1};
    c.f.spheres.push_back(Vec3(0.3, -0.2, 0.5));
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Sphere};
    cs.push_back(c);
  }
  {
    Vec3 ctr(0.1, 0.2, -0.3), e(1.0, 0.6, 0.4);
    Mat3 R = rotationFromAxisAngle({1, 2, 3}, 37);
    Case c{"box", std::make_shared<Box>(ctr, e, R), 1.0};
    c.f = boxFeatures(ctr, e, R);
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Plane, Kind::Wedge, Kind::Corner};
    cs.push_back(c);
  }
  {
    Vec3 ctr(-0.2, 0.1, 0.3), e(1.0, 0.8, 0.12);
    Mat3 R = rotationFromEulerDeg({20, -35, 70});
    Case c{"thin box", std::make_shared<Box>(ctr, e, R), 1.0};
    c.f = boxFeatures(ctr, e, R);
    c.expectKinds = {Kind::Plane, Kind::Slab};
    cs.push_back(c);
  }
  {
    Vec3 b(-0.2, 0.1, -0.7), t(0.4, 0.3, 0.9);
    Case c{"cylinder", std::make_shared<Cylinder>(b, t, 0.6), 1.0};
    c.f = cylinderFeatures(b, t, 0.6);
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Tube, Kind::Plane};
    cs.push_back(c);
  }
  {
    Vec3 b(0.1, 0.0, -0.15), t(0.15, 0.1, 0.15);
    Case c{"coin", std::make_shared<Cylinder>(b, t, 1.0), 1.0};
    c.f = cylinderFeatures(b, t, 1.0);
    c.expectKinds = {Kind::Slab, Kind::Plane, Kind::Tube};
    cs.push_back(c);
  }
  {
    Vec3 b(0, 0, -0.8), a(0.3, 0.2, 1.0);
    Case c{"cone", std::make_shared<Cone>(b, a, 0.9), 1.0};
    c.f.planes.push_back({b, -glm::normalize(a - b)});
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Plane};
    cs.push_back(c);
  }
  {
    Vec3 b(0.1, 0.2, 0.0), a(0.1, 0.2, 0.35);
    Case c{"flat cone", std::make_shared<Cone>(b, a, 1.2), 1.0};
    c.f.planes.push_back({b, Vec3(0, 0, -1)});
    c.expectKinds = {Kind::Plane};
    cs.push_back(c);
  }
  {
    Case c{"torus", std::make_shared<Torus>(Vec3(0.1, 0, 0.2), Vec3(1, 1, 0.3), 1.0, 0.35), 1.0};
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Complex};
    cs.push_back(c);
  }
  {
    Vec3 ctr(0.2, 0.1, 0), n = glm::normalize(Vec3(0.3, -0.2, 1));
    Case c{"disk", std::make_shared<Disk>(ctr, n, 1.0, 0.3), 1.0};
    c.hitIsSdf = false;
    c.f.slabs.push_back({ctr, n, 0.3});
    c.expectKinds = {Kind::Slab, Kind::Outside};
    cs.push_back(c);
  }
  {
    Vec3 ctr(0.2, 0.1, 0), n(0, 1, 0);
    Case c{"flat disk", std::make_shared<Disk>(ctr, n, 1.0, 0.0), 1.0};
    c.hitIsSdf = false;
    c.exactInside = c.exactOutside = false;  // checked against the analytic distance instead
    c.hasVolume = false;
    c.f.slabs.push_back({ctr, n, 0.0});
    c.expectKinds = {Kind::Slab, Kind::Outside};
    cs.push_back(c);
  }
  {
    // Regular pentagon in a tilted plane.
    Mat3 R = rotationFromEulerDeg({30, 10, -50});
    std::vector<Vec3> v;
    for (int i = 0; i < 5; ++i) {
      double a = 2 * kPi * i / 5;
      v.push_back(R * Vec3(std::cos(a), std::sin(a), 0.0) + Vec3(0.1, 0.2, 0.3));
    }
    Case c{"pentagon", std::make_shared<Polygon>(v, 0.25), 1.0};
    c.hitIsSdf = false;
    c.f.slabs.push_back({Vec3(0.1, 0.2, 0.3), R[2], 0.25});
    c.expectKinds = {Kind::Slab, Kind::Outside};
    cs.push_back(c);
  }
  {
    Mat3 R = rotationFromAxisAngle({1, -1, 0.5}, 25);
    std::vector<Vec3> v;
    for (const Vec3& p : lShape()) v.push_back(R * (p - Vec3(1, 1, 0)));
    Case c{"L polygon", std::make_shared<Polygon>(v, 0.2), 1.5};
    c.hitIsSdf = false;
    c.f.slabs.push_back({Vec3(0.0), R[2], 0.2});
    c.expectKinds = {Kind::Slab, Kind::Outside};
    cs.push_back(c);
  }
  {
    // Star (concave, ten vertices) extruded thickly.
    std::vector<Vec3> v;
    for (int i = 0; i < 10; ++i) {
      double a = 2 * kPi * i / 10, r = i % 2 ? 0.45 : 1.1;
      v.push_back({r * std::cos(a), 0.3, r * std::sin(a)});
    }
    Case c{"star", std::make_shared<Polygon>(v, 0.6), 1.1};
    c.hitIsSdf = false;
    c.f.slabs.push_back({Vec3(0, 0.3, 0), Vec3(0, 1, 0), 0.6});
    c.expectKinds = {Kind::Slab, Kind::Outside, Kind::Inside};
    cs.push_back(c);
  }
  {
    Vec3 a(-0.8, 0.2, 0.1), b(0.7, -0.3, 0.5);
    Case c{"capsule", std::make_shared<Capsule>(a, b, 0.4), 1.0};
    c.f = capsuleFeatures(a, b);
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Tube, Kind::Sphere};
    cs.push_back(c);
  }
  {
    Rng rng(7);
    std::vector<Vec3> pts{Vec3(-1, 0, 0)};
    for (int i = 0; i < 11; ++i) pts.push_back(pts.back() + Vec3(0.25, 0, 0) + 0.35 * rng.unit());
    Case c{"polyline", std::make_shared<Polyline>(pts, 0.15), 1.0};
    c.exactInside = false;  // the min of the capsules bounds the distance inside
    for (size_t i = 0; i + 1 < pts.size(); ++i) c.f.add(capsuleFeatures(pts[i], pts[i + 1]));
    c.expectKinds = {Kind::Outside, Kind::Tube, Kind::Sphere, Kind::Complex};
    cs.push_back(c);
  }
  auto sphereA = std::make_shared<Sphere>(Vec3(0.4, 0.1, 0.0), 0.8);
  Vec3 bc(-0.3, 0.0, 0.1), be(0.6, 0.5, 0.7);
  Mat3 bR = rotationFromEulerDeg({10, 20, 30});
  auto boxB = std::make_shared<Box>(bc, be, bR);
  Features ab;
  ab.spheres.push_back(Vec3(0.4, 0.1, 0.0));
  ab.add(boxFeatures(bc, be, bR));
  for (CsgOp op : {CsgOp::Union, CsgOp::Intersection, CsgOp::Difference}) {
    std::string name = op == CsgOp::Union          ? "union"
                       : op == CsgOp::Intersection ? "intersection"
                                                   : "difference";
    Case c{name, std::make_shared<CsgShape>(op, std::vector<ShapePtr>{boxB, sphereA}), 1.0};
    c.exactInside = c.exactOutside = false;
    c.hitIsSdf = false;
    c.f = ab;
    c.expectKinds = {Kind::Inside, Kind::Outside, Kind::Plane};
    if (op != CsgOp::Difference) c.expectKinds.push_back(Kind::Sphere);
    cs.push_back(c);
  }
  {
    Vec3 b(-0.3, 0, -0.4), t(0.2, 0.1, 0.5);
    Mat3 R = rotationFromAxisAngle({0.2, 1, -0.4}, 75);
    Vec3 T(0.3, -0.6, 1.1);
    double s = 1.7;
    auto cyl = std::make_shared<Cylinder>(b, t, 0.35);
    Case c{"transformed cylinder", std::make_shared<TransformedShape>(cyl, R, T, s), 1.5};
    auto w = [&](const Vec3& q) { return R * (s * q) + T; };
    c.f = cylinderFeatures(w(b), w(t), 0.35 * s);
    c.expectKinds = {Kind::Tube, Kind::Plane, Kind::Inside, Kind::Outside};
    cs.push_back(c);
  }
  return cs;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> cs = makeCases();
  return cs;
}

// ---------------------------------------------------------------------------

TEST(ShapeProperties, SdfSignMatchesRayMembership) {
  Rng rng(1);
  IntervalList iv;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Aabb region = c.shape->bounds().dilated(0.5 * c.scale);
    int insideSamples = 0;
    for (int ray = 0; ray < 400; ++ray) {
      Vec3 d = rng.unit();
      Vec3 o = rng.inBox(region) - d * (1.5 * c.scale);
      double tmax = 4.0 * c.scale;
      c.shape->rayIntervals(o, d, tmax, iv);
      for (size_t i = 0; i < iv.size(); ++i) {
        ASSERT_LT(iv[i].t0, iv[i].t1);
        ASSERT_GE(iv[i].t0, 0.0);
        ASSERT_LE(iv[i].t1, tmax);
        if (i > 0) {
          ASSERT_LT(iv[i - 1].t1, iv[i].t0);
        }
        // Endpoints strictly inside [0, tmax] lie on the surface.
        for (double t : {iv[i].t0, iv[i].t1}) {
          if (t > 1e-12 && t < tmax - 1e-12) {
            ASSERT_LT(std::abs(c.shape->signedDistance(o + t * d)), 1e-7 * c.scale)
                << "endpoint t=" << t;
          }
        }
      }
      for (int k = 0; k < 40; ++k) {
        double t = rng.uniform(0.0, tmax);
        Vec3 x = o + t * d;
        double sd = c.shape->signedDistance(x);
        if (std::abs(sd) < 1e-9 * c.scale) continue;
        bool in = intervalContains(iv, t);
        insideSamples += in;
        ASSERT_EQ(sd < 0.0, in) << "t=" << t << " sdf=" << sd;
        ASSERT_EQ(c.shape->contains(x), in);
      }
    }
    if (c.hasVolume) {
      EXPECT_GT(insideSamples, 100);
    }
  }
}

TEST(ShapeProperties, SdfIsOneLipschitz) {
  Rng rng(2);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Aabb region = c.shape->bounds().dilated(0.5 * c.scale);
    for (int i = 0; i < 4000; ++i) {
      Vec3 p = rng.inBox(region);
      double len = c.scale * std::pow(10.0, rng.uniform(-6.0, 0.3));
      Vec3 q = p + len * rng.unit();
      double dp = c.shape->signedDistance(p), dq = c.shape->signedDistance(q);
      ASSERT_LE(std::abs(dp - dq), glm::length(p - q) * (1 + 1e-9) + 1e-12 * c.scale);
    }
  }
}

// |sdf| is the distance to the surface: no surface closer (the ball of radius
// |sdf| has one membership throughout), and the surface is reached at |sdf|
// along the gradient (checked with the independent ray code).
TEST(ShapeProperties, SdfIsExactDistance) {
  Rng rng(3);
  IntervalList iv;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Aabb region = c.shape->bounds().dilated(0.4 * c.scale);
    int checked = 0, skipped = 0, grazing = 0;
    for (int i = 0; i < 400; ++i) {
      Vec3 p = rng.inBox(region);
      double d = c.shape->signedDistance(p);
      if (std::abs(d) < 1e-6 * c.scale) continue;
      bool inside = d < 0;
      // No surface within |d|: every point of the ball is on p's side.
      for (int k = 0; k < 150; ++k) {
        Vec3 q = p + (k < 100 ? rng.unit() * (std::abs(d) * (1 - 1e-7)) : rng.inBall(std::abs(d)));
        double dq = c.shape->signedDistance(q);
        if (std::abs(dq) < 1e-10 * c.scale) continue;
        ASSERT_EQ(dq < 0, inside) << "p=(" << p.x << "," << p.y << "," << p.z << ") d=" << d;
      }
      if (!(inside ? c.exactInside : c.exactOutside)) continue;
      // The surface is at |d| along the gradient (where the gradient exists).
      const double h = 1e-6 * c.scale;
      Vec3 g;
      for (int a = 0; a < 3; ++a) {
        Vec3 e(0.0);
        e[a] = h;
        g[a] = (c.shape->signedDistance(p + e) - c.shape->signedDistance(p - e)) / (2 * h);
      }
      if (std::abs(glm::length(g) - 1.0) > 1e-4) {
        ++skipped;
        continue;
      }
      ++checked;
      Vec3 toward = inside ? glm::normalize(g) : -glm::normalize(g);
      c.shape->rayIntervals(p, toward, 3.0 * c.scale, iv);
      double hitT = iv.empty() ? 1e300 : inside ? iv[0].t1 : iv[0].t0;
      if (inside) {
        ASSERT_FALSE(iv.empty());
        ASSERT_EQ(iv[0].t0, 0.0);
      }
      if (std::abs(hitT - std::abs(d)) <= 1e-6 * c.scale) continue;
      // A ray aimed at an edge or corner may graze past it (or miss): then require the
      // surface within 1e-5 of the aimed-at point instead.
      ++grazing;
      Vec3 q = p + std::abs(d) * toward;
      bool sawIn = false, sawOut = false;
      for (int k = 0; k < 400 && !(sawIn && sawOut); ++k) {
        double dq = c.shape->signedDistance(q + rng.inBall(1e-5 * c.scale));
        sawIn = sawIn || dq <= 0;
        sawOut = sawOut || dq > 0;
      }
      ASSERT_TRUE(sawIn && sawOut) << "ray hit " << hitT << " for |d| " << std::abs(d) << " p=("
                                   << p.x << "," << p.y << "," << p.z << ")";
    }
    if (c.exactInside || c.exactOutside) {
      EXPECT_GT(checked, 150);
      // An exact SDF has a unit gradient almost everywhere.
      EXPECT_LT(skipped, checked / 10 + 3);
      EXPECT_GT(checked - grazing, 100);  // most hit the surface exactly at |d|
    }
  }
}

TEST(ShapeProperties, EntityHitsAreConsistent) {
  Rng rng(4);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const auto classes = c.shape->entityClasses();
    ASSERT_FALSE(classes.empty());
    const Aabb region = c.shape->bounds().dilated(0.5 * c.scale);
    std::vector<EntityHit> row(37);
    Vec3 p0 = rng.inBox(region), step = 0.03 * c.scale * rng.unit();
    c.shape->nearestEntityRow(p0, step, int(row.size()), row.data());
    std::vector<float> srow(row.size());
    c.shape->signedDistanceRow(p0, step, int(srow.size()), srow.data());
    for (size_t i = 0; i < row.size(); ++i) {
      Vec3 p = p0 + step * double(i);
      EntityHit h = c.shape->nearestEntity(p);
      EXPECT_EQ(h.classIndex, row[i].classIndex);
      EXPECT_EQ(h.distance, row[i].distance);
      EXPECT_EQ(srow[i], float(c.shape->signedDistance(p)));
    }
    for (int i = 0; i < 3000; ++i) {
      Vec3 p = rng.inBox(region);
      EntityHit h = c.shape->nearestEntity(p);
      ASSERT_GE(h.classIndex, 0);
      ASSERT_LT(h.classIndex, int(classes.size()));
      EntityKind k = classes[size_t(h.classIndex)].kind;
      if (k == EntityKind::SolidEdge || k == EntityKind::SolidVertex ||
          k == EntityKind::PlateVertex) {
        ASSERT_GE(h.distance, 0.0);
      }
      // A plate's edge is also the nearest entity inside the plate near its rim
      // side, where its distance is the (negative) signed distance to that side.
      if (k == EntityKind::PlateEdge && h.distance < 0.0) {
        ASSERT_NEAR(h.distance, c.shape->signedDistance(p), 1e-12 * c.scale);
      }
      if (c.hitIsSdf) {
        ASSERT_NEAR(h.distance, c.shape->signedDistance(p), 1e-12 * c.scale);
      }
    }
  }
}

// Every non-Complex local-shape answer is checked by sampling the ball.
TEST(ShapeProperties, LocalShapeAnswersHoldInTheBall) {
  Rng rng(5);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Aabb region = c.shape->bounds().dilated(0.3 * c.scale);
    std::vector<int> seen(size_t(Kind::Complex) + 1, 0);
    std::vector<Vec3> samples(64);
    for (int i = 0; i < 3000; ++i) {
      Vec3 p = rng.inBox(region);
      double r = c.scale * rng.uniform(0.03, 0.6);
      LocalShape ls = c.shape->localShape(p, r);
      seen[size_t(ls.kind)]++;
      if (ls.kind == Kind::Complex) continue;
      for (Vec3& x : samples) x = p + rng.inBall(r);
      const double tol = 1e-9 * c.scale;
      // Try each candidate set of the claimed kind; one must match everywhere.
      auto agrees = [&](const std::function<double(const Vec3&)>& f) {
        for (const Vec3& x : samples) {
          double m = f(x), s = c.shape->signedDistance(x);
          if (std::abs(m) < tol || std::abs(s) < tol) continue;
          if ((m <= 0) != (s <= 0)) return false;
        }
        return true;
      };
      bool ok = false;
      switch (ls.kind) {
        case Kind::Outside:
          ok = agrees([](const Vec3&) { return 1.0; });
          break;
        case Kind::Inside:
          ok = agrees([](const Vec3&) { return -1.0; });
          break;
        case Kind::Plane:
          for (const PlaneF& pl : c.f.planes) {
            for (double sgn : {1.0, -1.0}) {
              Vec3 n = sgn * pl.n;
              if (std::abs(glm::dot(p - pl.c, n) - ls.a) > tol) continue;
              ok = ok || agrees([&](const Vec3& x) { return glm::dot(x - pl.c, n); });
            }
          }
          break;
        case Kind::Slab:
          for (const SlabF& sl : c.f.slabs) {
            if (std::abs(sl.t - ls.b) > tol) continue;
            if (std::abs(std::abs(glm::dot(p - sl.c, sl.n)) - 0.5 * sl.t - ls.a) > tol) continue;
            ok = ok || agrees([&](const Vec3& x) {
                   return std::abs(glm::dot(x - sl.c, sl.n)) - 0.5 * sl.t;
                 });
          }
          break;
        case Kind::Sphere:
          for (const Vec3& sc : c.f.spheres) {
            if (std::abs(glm::length(p - sc) - ls.a) > tol) continue;
            ok = ok || agrees([&](const Vec3& x) { return glm::length(x - sc) - ls.b; });
          }
          break;
        case Kind::Tube:
          for (const TubeF& tb : c.f.tubes) {
            auto rho = [&](const Vec3& x) {
              Vec3 w = x - tb.c;
              return glm::length(w - glm::dot(w, tb.u) * tb.u);
            };
            if (std::abs(rho(p) - ls.a) > tol) continue;
            ok = ok || agrees([&](const Vec3& x) { return rho(x) - ls.b; });
          }
          break;
        case Kind::Wedge:
          // Two perpendicular face planes whose signed distances are a and b.
          for (const PlaneF& p1 : c.f.planes) {
            for (const PlaneF& p2 : c.f.planes) {
              for (double s1 : {1.0, -1.0}) {
                for (double s2 : {1.0, -1.0}) {
                  const Vec3 n1 = s1 * p1.n, n2 = s2 * p2.n;
                  if (std::abs(glm::dot(n1, n2)) > 1e-9) continue;
                  if (std::abs(glm::dot(p - p1.c, n1) - ls.a) > tol) continue;
                  if (std::abs(glm::dot(p - p2.c, n2) - ls.b) > tol) continue;
                  ok = ok || agrees([&](const Vec3& x) {
                         return std::max(glm::dot(x - p1.c, n1), glm::dot(x - p2.c, n2));
                       });
                }
              }
            }
          }
          break;
        case Kind::Corner:
          // Three mutually perpendicular face planes at signed distances a, b, c.
          for (const PlaneF& p1 : c.f.planes)
            for (const PlaneF& p2 : c.f.planes)
              for (const PlaneF& p3 : c.f.planes)
                for (int signs = 0; signs < 8; ++signs) {
                  const Vec3 n1 = (signs & 1 ? -1.0 : 1.0) * p1.n;
                  const Vec3 n2 = (signs & 2 ? -1.0 : 1.0) * p2.n;
                  const Vec3 n3 = (signs & 4 ? -1.0 : 1.0) * p3.n;
                  if (std::abs(glm::dot(n1, n2)) > 1e-9 || std::abs(glm::dot(n1, n3)) > 1e-9 ||
                      std::abs(glm::dot(n2, n3)) > 1e-9)
                    continue;
                  if (std::abs(glm::dot(p - p1.c, n1) - ls.a) > tol ||
                      std::abs(glm::dot(p - p2.c, n2) - ls.b) > tol ||
                      std::abs(glm::dot(p - p3.c, n3) - ls.c) > tol)
                    continue;
                  ok = ok || agrees([&](const Vec3& x) {
                         return std::max({glm::dot(x - p1.c, n1), glm::dot(x - p2.c, n2),
                                          glm::dot(x - p3.c, n3)});
                       });
                }
          break;
        case Kind::Complex:
          break;
      }
      ASSERT_TRUE(ok) << c.name << " kind " << int(ls.kind) << " c=" << ls.c << " a=" << ls.a
                      << " b=" << ls.b << " r=" << r << " p=(" << p.x << "," << p.y << "," << p.z
                      << ")";
    }
    for (Kind k : c.expectKinds)
      EXPECT_GT(seen[size_t(k)], 0) << "kind " << int(k) << " never seen";
  }
}

TEST(ShapeProperties, BoundsContainTheSolid) {
  Rng rng(6);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Aabb b = c.shape->bounds();
    const Aabb region = b.dilated(0.5 * c.scale);
    for (int i = 0; i < 3000; ++i) {
      Vec3 p = rng.inBox(region);
      if (c.shape->signedDistance(p) > 0) continue;
      for (int a = 0; a < 3; ++a) {
        ASSERT_GE(p[a], b.lo[a] - 1e-12);
        ASSERT_LE(p[a], b.hi[a] + 1e-12);
      }
    }
  }
}

}  // namespace
}  // namespace vs
