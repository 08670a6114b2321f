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

#include "volsample/core/error.h"
#include "volsample/shapes/all.h"
#include "volsample/shapes/inlined.h"

namespace vs {
namespace {

using Kind = LocalShape::Kind;

class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen_); }
  Vec3 unit() {
    std::normal_distribution<double> n;
    Vec3 v(n(gen_), n(gen_), n(gen_));
    return glm::normalize(v);
  }
  Vec3 inBox(const Aabb& b) {
    return {uniform(b.lo.x, b.hi.x), uniform(b.lo.y, b.hi.y), uniform(b.lo.z, b.hi.z)};
  }
  Vec3 inBall(double r) { return unit() * (r * std::cbrt(uniform(0.0, 1.0))); }

 private:
  std::mt19937_64 gen_;
};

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

std::vector<Vec3> lShape(double z = 0.0) {
  return {{0, 0, z}, {2, 0, z}, {2, 1, z}, {1, 1, z}, {1, 2, z}, {0, 2, z}};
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

// ---------------------------------------------------------------------------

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
