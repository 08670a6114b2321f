// The four density models, one point at a time through ObjectDensity::at:
// where the surface level lies, the Eq. 1 tables and a high-resolution
// integration as references, the paper's normalization of entity tables,
// thickness-0 plates, every filter, and agreement away from surfaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_integrator.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/models/density_model.h"
#include "volsample/shapes/all.h"

namespace vs {
namespace {

constexpr Model kModels[] = {Model::Paper, Model::Distance, Model::Exact, Model::Point};

std::string name(Model m) { return std::string(modelName(m)); }

// Eq1Tables::forFilter caches weak pointers: keep the tables used here alive.
std::shared_ptr<Eq1Tables> tablesFor(const FilterSpec& spec = {}) {
  static std::map<std::string, std::shared_ptr<Eq1Tables>> keep;
  const Filter filter(spec);
  auto& t = keep[filter.key()];
  if (!t) t = Eq1Tables::forFilter(filter);
  return t;
}

using test::leaf;

// An object with its density under one model (the density refers to the object).
struct Probe {
  Object object;
  std::unique_ptr<ObjectDensity> density;
  Probe(Object o, Model m, double voxelUnit = 1.0, const FilterSpec& f = {})
      : object(std::move(o)) {
    density = std::make_unique<ObjectDensity>(object, m, tablesFor(f), voxelUnit);
  }
  double operator()(const Vec3& p) const { return density->at(p); }
};

Object sphere(const Vec3& c, double r) { return leaf("sphere", std::make_shared<Sphere>(c, r)); }
Object box(const Vec3& lo, const Vec3& hi) {
  return leaf("box", std::make_shared<Box>(Box::fromMinMax(lo, hi)));
}
Object cylinder(const Vec3& b, const Vec3& t, double r) {
  return leaf("cylinder", std::make_shared<Cylinder>(b, t, r));
}
Object torus(const Vec3& c, const Vec3& axis, double major, double minor) {
  return leaf("torus", std::make_shared<Torus>(c, axis, major, minor));
}
Object disk(const Vec3& c, const Vec3& n, double r, double t) {
  return leaf("disk", std::make_shared<Disk>(c, n, r, t));
}
// An L-shaped (concave) plate in the plane z = z0.
Object lPlate(double thickness, double z0 = 0.0) {
  return leaf("polygon", std::make_shared<Polygon>(std::vector<Vec3>{{-12, -12, z0},
                                                                     {12, -12, z0},
                                                                     {12, -2, z0},
                                                                     {-2, -2, z0},
                                                                     {-2, 12, z0},
                                                                     {-12, 12, z0}},
                                                   thickness));
}

// A point on a surface with its outward unit normal, and how far inward the
// profile along the normal stays that of this surface alone.
struct SurfacePoint {
  std::string what;
  Vec3 p, n;
  double inward;
};

// Surfaces of several primitives (all with sd(p) == 0 up to rounding).
std::vector<std::pair<Object, std::vector<SurfacePoint>>> surfaces() {
  std::vector<std::pair<Object, std::vector<SurfacePoint>>> out;
  {
    const Vec3 c(1.3, -2.2, 0.7);
    std::vector<SurfacePoint> pts;
    for (const Vec3& d : {Vec3(1, 0, 0), Vec3(0, -1, 0), glm::normalize(Vec3(1, 2, -3)),
                          glm::normalize(Vec3(-0.3, 0.2, 0.9))})
      pts.push_back({"sphere", c + 9.0 * d, d, 8.0});
    out.push_back({sphere(c, 9.0), pts});
  }
  out.push_back({box(Vec3(-10, -10, -10), Vec3(10, 10, 10)),
                 {{"box face +x", Vec3(10, 1.3, -2.4), Vec3(1, 0, 0), 6.0},
                  {"box face -z", Vec3(-3.1, 2.2, -10), Vec3(0, 0, -1), 6.0},
                  {"box face +y", Vec3(0.4, 10, 0.2), Vec3(0, 1, 0), 6.0},
                  {"box edge", Vec3(10, 10, 0.5), glm::normalize(Vec3(1, 1, 0)), 0.0},
                  {"box corner", Vec3(10, 10, 10), glm::normalize(Vec3(1, 1, 1)), 0.0}}});
  {
    std::vector<SurfacePoint> pts;
    for (double phi : {0.0, 1.1, 2.5, 4.0}) {
      const Vec3 n(std::cos(phi), std::sin(phi), 0.0);
      pts.push_back({"cylinder side", 9.0 * n + Vec3(0, 0, 0.8), n, 8.0});
    }
    pts.push_back({"cylinder cap", Vec3(1.5, -2.0, 8.0), Vec3(0, 0, 1), 8.0});
    pts.push_back({"cylinder rim", Vec3(9.0, 0, 8.0), glm::normalize(Vec3(1, 0, 1)), 0.0});
    out.push_back({cylinder(Vec3(0, 0, -8), Vec3(0, 0, 8), 9.0), pts});
  }
  {
    const double R = 12, r = 5;
    std::vector<SurfacePoint> pts;
    for (auto [theta, phi] :
         {std::pair{0.0, 0.0}, {1.0, 0.5}, {2.0, 2.0}, {3.1, 4.0}, {-1.3, 5.5}}) {
      const Vec3 radial(std::cos(phi), std::sin(phi), 0);
      const Vec3 n = std::cos(theta) * radial + std::sin(theta) * Vec3(0, 0, 1);
      pts.push_back({"torus",
                     (R + r * std::cos(theta)) * radial + r * std::sin(theta) * Vec3(0, 0, 1), n,
                     4.5});
    }
    out.push_back({torus(Vec3(0), Vec3(0, 0, 1), R, r), pts});
  }
  for (double t : {1.0, 8.0}) {
    out.push_back({disk(Vec3(0), Vec3(0, 0, 1), 10.0, t),
                   {{"disk top", Vec3(1.2, -2.3, t / 2), Vec3(0, 0, 1), t / 2},
                    {"disk bottom", Vec3(-3.0, 0.5, -t / 2), Vec3(0, 0, -1), t / 2},
                    {"disk rim", Vec3(10, 0, 0), Vec3(1, 0, 0), 0.0}}});
    out.push_back({lPlate(t),
                   {{"polygon top", Vec3(-7, 5, t / 2), Vec3(0, 0, 1), t / 2},
                    {"polygon bottom", Vec3(5, -7, -t / 2), Vec3(0, 0, -1), t / 2},
                    {"polygon edge side", Vec3(0, -12, 0), Vec3(0, -1, 0), 0.0}}});
  }
  return out;
}

// --- distance model --------------------------------------------------------------

TEST(ModelDistance, SurfaceIsTheHalfLevelEverywhere) {
  for (double u : {1.0, 0.5}) {
    for (auto& [object, points] : surfaces()) {
      const Probe D(object, Model::Distance, u);
      EXPECT_EQ(D.density->surfaceDensity(), 0.5);
      for (const SurfacePoint& s : points) {
        SCOPED_TRACE(s.what + " u=" + std::to_string(u));
        ASSERT_NEAR(object.shape->signedDistance(s.p), 0.0, 1e-12);
        EXPECT_NEAR(D(s.p), 0.5, 1e-6);
        // Off the surface by a tenth of the filter radius the level moves clearly.
        EXPECT_GT(D(s.p - 0.3 * u * s.n), 0.55);
        EXPECT_LT(D(s.p + 0.3 * u * s.n), 0.45);
      }
    }
  }
}

TEST(ModelDistance, IsTheHalfSpaceProfileOfTheSignedDistance) {
  auto tables = tablesFor();
  for (double u : {1.0, 0.5}) {
    const Object s = sphere(Vec3(0.2, 0.1, -0.3), 6.0);
    const Probe D(s, Model::Distance, u);
    for (int i = -40; i <= 40; ++i) {
      const double sd = 0.1 * i * u;
      const Vec3 p = Vec3(0.2, 0.1, -0.3) + (6.0 + sd) * glm::normalize(Vec3(1, -2, 2));
      EXPECT_NEAR(D(p), tables->halfSpace()(sd / u), 1e-6) << "sd=" << sd << " u=" << u;
    }
  }
}

TEST(ModelDistance, DecreasesMonotonicallyAlongTheOutwardNormal) {
  const double R = 3.0;
  for (auto& [object, points] : surfaces()) {
    const Probe D(object, Model::Distance);
    for (const SurfacePoint& s : points) {
      SCOPED_TRACE(s.what);
      const double from = -std::min(s.inward, R + 1.0);
      double prev = D(s.p + from * s.n);
      for (double t = from + 0.05; t <= R + 1.0; t += 0.05) {
        const double v = D(s.p + t * s.n);
        EXPECT_LE(v, prev) << "t=" << t;
        if (std::abs(t) < R / 2) {
          EXPECT_LT(v, prev) << "strictly, near the surface; t=" << t;
        }
        prev = v;
      }
      EXPECT_EQ(D(s.p + (R + 0.5) * s.n), 0.0);
      if (s.inward > R + 0.5) {
        EXPECT_EQ(D(s.p - (R + 0.5) * s.n), 1.0);
      }
    }
  }
}

// --- exact model -----------------------------------------------------------------

TEST(ModelExact, SphereEqualsTheSphereTable) {
  auto tables = tablesFor();
  const Vec3 c(0.4, -1.1, 2.3);
  const double a = 7.3;
  for (double u : {1.0, 0.5}) {
    const Probe D(sphere(c, a), Model::Exact, u);
    const DensityTable& table = *tables->sphere(a / u);
    for (int i = -35; i <= 35; ++i) {
      const double s = 0.1 * i;  // voxel units
      const Vec3 dir = glm::normalize(Vec3(std::sin(i), std::cos(2.0 * i), 0.5));
      const Vec3 p = c + (a + s * u) * dir;
      SCOPED_TRACE(testing::Message() << "s=" << s << " u=" << u);
      EXPECT_NEAR(D(p), table(s), 1e-5);
      EXPECT_NEAR(D(p), tables->sphereDirect(a / u, s), 1e-5);
    }
  }
}

TEST(ModelExact, BoxFaceFarFromEdgesEqualsTheHalfSpaceTable) {
  auto tables = tablesFor();
  const Probe D(box(Vec3(-20), Vec3(20)), Model::Exact);
  for (int i = -35; i <= 35; ++i) {
    const double s = 0.1 * i;
    for (const Vec3& p : {Vec3(20 + s, 1.3, -2.1), Vec3(3.3, -7.0, -20 - s), Vec3(-4, 20 + s, 9)}) {
      SCOPED_TRACE(testing::Message() << "s=" << s);
      EXPECT_NEAR(D(p), tables->halfSpace()(s), 1e-5);
      EXPECT_NEAR(D(p), tables->halfSpaceDirect(s), 1e-5);
    }
  }
}

TEST(ModelExact, EdgesCornersAndRimsMatchAHighResolutionIntegration) {
  auto tables = tablesFor();
  const Filter filter{FilterSpec{}};
  const Eq1Integrator reference(filter, tables->radialMass(), tables->halfSpace(), 128, 384);
  const Object b = box(Vec3(-5), Vec3(5));
  const Object c = cylinder(Vec3(0, 0, -6), Vec3(0, 0, 6), 7.0);
  const Probe Db(b, Model::Exact), Dc(c, Model::Exact);
  double worst = 0;
  int n = 0;
  auto check = [&](const Probe& D, const Object& o, const Vec3& p) {
    const double ref = reference.density(*o.shape, p, 1.0);
    const double got = D(p);
    worst = std::max(worst, std::abs(got - ref));
    ++n;
    EXPECT_NEAR(got, ref, 1e-3) << o.type << " at " << p.x << ", " << p.y << ", " << p.z;
  };
  for (double a : {-1.6, -0.4, 0.0, 0.9, 2.2})
    for (double bb : {-1.1, 0.0, 0.6, 1.9}) check(Db, b, Vec3(5 + a, 5 + bb, 0.7));  // edge
  for (const Vec3& d : {Vec3(0.5, 0.5, 0.5), Vec3(-1, -0.5, -1.5), Vec3(1.2, -0.8, 0.3),
                        Vec3(-2, 0.4, 1.1), Vec3(0.05, -0.03, 0.02)})
    check(Db, b, Vec3(5) + d);  // corner
  for (double a : {-1.5, 0.0, 1.0})
    for (double bb : {-1.2, 0.0, 0.8, 2.0})
      if (a != 0.0 || bb != 0.0) check(Dc, c, Vec3(7 + a, 0.3, 6 + bb));  // rim
  EXPECT_EQ(n, 20 + 5 + 11);
  RecordProperty("worst_error_vs_reference", std::to_string(worst));
}

TEST(ModelExact, ExactlyOnCornersAndRimsWithin1e3) {
  // Voxel centres land exactly on corners and rims whenever box corners or
  // cylinder caps are on the grid: the hardest points for the integrator (its
  // integrand is a step function of direction there). Box corners use the
  // octant integral; rims the integrator with azimuth refinement.
  auto tables = tablesFor();
  const Eq1Integrator reference(Filter(FilterSpec{}), tables->radialMass(), tables->halfSpace(),
                                128, 384);
  const Object b = box(Vec3(-5), Vec3(5));
  const Object c = cylinder(Vec3(0, 0, -6), Vec3(0, 0, 6), 7.0);
  const Probe Db(b, Model::Exact), Dc(c, Model::Exact);
  EXPECT_NEAR(Db(Vec3(5, 5, 5)), 0.125, 1e-3);
  EXPECT_NEAR(Db(Vec3(-5, 5, -5)), 0.125, 1e-3);
  EXPECT_NEAR(Db(Vec3(5, 5, 5)), reference.density(*b.shape, Vec3(5, 5, 5), 1.0), 1e-3);
  const Vec3 rim(7, 0.3, 6);
  EXPECT_NEAR(Dc(rim), reference.density(*c.shape, rim, 1.0), 1e-3);
}

TEST(ModelExact, CornerNearOneEighthEdgeOneQuarterFaceOneHalf) {
  for (const FilterSpec& f : {FilterSpec{}, FilterSpec{Kernel::Box, 2.0, 0.0}}) {
    const Probe D(box(Vec3(-6, -7, -8), Vec3(6, 7, 8)), Model::Exact, 1.0, f);
    SCOPED_TRACE(std::string(kernelName(f.kernel)));
    EXPECT_NEAR(D(Vec3(6, 7, 8)), 0.125, 1e-6);
    EXPECT_NEAR(D(Vec3(-6, 7, -8)), 0.125, 1e-6);
    EXPECT_NEAR(D(Vec3(6, 7, 0.3)), 0.25, 1e-3);
    EXPECT_NEAR(D(Vec3(-6, 1.1, -8)), 0.25, 1e-3);
    EXPECT_NEAR(D(Vec3(6, 0.5, -0.5)), 0.5, 1e-5);
  }
}

// --- paper model -----------------------------------------------------------------

TEST(ModelPaper, SphereIsTheSphereTableExactlyAndSetsTheThreshold) {
  auto tables = tablesFor();
  const Vec3 c(0.4, -1.1, 2.3);
  for (double a : {4.0, 7.3, 15.0}) {
    const Probe D(sphere(c, a), Model::Paper);
    const DensityTable& table = *tables->sphere(a);
    EXPECT_EQ(D.density->surfaceDensity(), double(table(0.0)));
    EXPECT_LT(D.density->surfaceDensity(), 0.5);  // Fig. 2: below 1/2, more so when small
    for (int i = -35; i <= 35; ++i) {
      const Vec3 dir = glm::normalize(Vec3(std::cos(i), 0.3, std::sin(3.0 * i)));
      const Vec3 p = c + (a + 0.1 * i) * dir;
      EXPECT_EQ(D(p), double(table(glm::length(p - c) - a))) << "a=" << a << " i=" << i;
    }
  }
  EXPECT_LT(Probe(sphere(c, 4.0), Model::Paper).density->surfaceDensity(),
            Probe(sphere(c, 15.0), Model::Paper).density->surfaceDensity());
}

TEST(ModelPaper, BoxFaceIsTheHalfSpaceTable) {
  auto tables = tablesFor();
  const Probe D(box(Vec3(-10), Vec3(10)), Model::Paper);
  EXPECT_EQ(D.density->surfaceDensity(), 0.5);
  for (int i = -35; i <= 35; ++i) {
    const double s = 0.1 * i;
    EXPECT_EQ(D(Vec3(10 + s, 1.5, -0.5)), double(tables->halfSpace()(s))) << s;
    EXPECT_EQ(D(Vec3(-0.5, 3.0, -10 - s)), double(tables->halfSpace()(s))) << s;
  }
}

TEST(ModelPaper, EveryEntityMeetsTheObjectThresholdOnTheSurface) {
  // The paper's normalization: just outside any entity the density is the
  // object's own surface density (its first entity's), so one threshold finds
  // faces, edges and corners alike.
  const double eps = 1e-9;
  struct Case {
    std::string what;
    Object object;
    Vec3 p, outward;
  };
  const auto cone = leaf("cone", std::make_shared<Cone>(Vec3(0, 0, -5), Vec3(0, 0, 7), 6.0));
  const std::vector<Case> cases = {
      {"box face", box(Vec3(-10), Vec3(10)), Vec3(10, 2, 3), Vec3(1, 0, 0)},
      {"box edge", box(Vec3(-10), Vec3(10)), Vec3(10, 10, 0.5), Vec3(1, 1, 0)},
      {"box corner", box(Vec3(-10), Vec3(10)), Vec3(-10, 10, -10), Vec3(-1, 1, -1)},
      {"cylinder rim", cylinder(Vec3(0, 0, -8), Vec3(0, 0, 8), 9.0), Vec3(0, 9, 8), Vec3(0, 1, 1)},
      {"cylinder side", cylinder(Vec3(0, 0, -8), Vec3(0, 0, 8), 9.0), Vec3(9, 0, 1), Vec3(1, 0, 0)},
      {"cone rim", cone, Vec3(6, 0, -5), Vec3(1, 0, -1)},
      {"cone apex", cone, Vec3(0, 0, 7), Vec3(0, 0, 1)},
      {"polygon edge", lPlate(1.5), Vec3(0, -12, 0), Vec3(0, -1, 0)},
      {"polygon convex vertex", lPlate(1.5), Vec3(12, 12 - 24, 0), Vec3(1, -1, 0)},
      {"polygon face", lPlate(1.5), Vec3(-7, 5, 0.75), Vec3(0, 0, 1)},
      {"thick polygon edge", lPlate(5.0), Vec3(-12, 0, 0), Vec3(-1, 0, 0)},
      {"disk rim", disk(Vec3(0), Vec3(0, 0, 1), 10.0, 1.5), Vec3(0, -10, 0), Vec3(0, -1, 0)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const Probe D(c.object, Model::Paper);
    const double tau = D.density->surfaceDensity();
    ASSERT_NEAR(c.object.shape->signedDistance(c.p), 0.0, 1e-12);
    EXPECT_NEAR(D(c.p + eps * glm::normalize(c.outward)), tau, 1e-6);
    // Exactly on a plate's rim side the point may count as over the face
    // (DISABLED_PlateRimIsContinuousFromInside).
    const bool plateRim = c.object.type == "disk" || c.what.find("polygon edge") == 0 ||
                          c.what.find("thick polygon edge") == 0;
    if (!plateRim) {
      EXPECT_NEAR(D(c.p), tau, 1e-6);
    }
    // And the density falls off outwards from there.
    EXPECT_LT(D(c.p + 1.0 * glm::normalize(c.outward)), tau - 0.05);
  }
  // Solids' threshold is the face's 1/2; a plate's is its face's slab value.
  auto tables = tablesFor();
  EXPECT_EQ(Probe(cone, Model::Paper).density->surfaceDensity(), 0.5);
  EXPECT_NEAR(Probe(lPlate(1.5), Model::Paper).density->surfaceDensity(), (*tables->slab(1.5))(0.0),
              1e-7);
  EXPECT_LT(Probe(lPlate(1.5), Model::Paper).density->surfaceDensity(), 0.45);
}

// Largest jump of the paper model's density across the boundary between two
// entity regions: p(d) +- eps * across, d in (0, R].
template <class F>
double worstJump(const Probe& D, F&& at) {
  double worst = 0;
  for (int i = 1; i <= 60; ++i) {
    const double d = 0.05 * i;
    worst = std::max(worst, std::abs(D(at(d, -1e-7)) - D(at(d, 1e-7))));
  }
  return worst;
}

TEST(ModelPaper, ContinuousAcrossEntityBoundariesWithinTheMeasuredJump) {
  // Each entity's table is normalized at the surface only, so away from it the
  // face, edge and corner profiles differ where their regions meet. Measured
  // with the default filter (bartlett, R = 3) for d in (0, R]: box face/edge
  // 0.0517, edge/corner 0.0329, cylinder cap/rim 0.0517, side/rim 0.0455; for a
  // plate of thickness 1.5, face/edge above the face 0.188 (the plate's edge
  // table is a function of the distance to the mid-plane edge line, its face
  // table of the height above the face) and 0.182 across the rim side (largest
  // where it meets the face); for the default thickness of one voxel, 0.0924
  // across the rim side. Bounds: measured plus margin. (Inside thick plates the
  // rim jump is larger still: DISABLED_PlateRimIsContinuousFromInside.)
  const Object b = box(Vec3(-10), Vec3(10));
  const Object c = cylinder(Vec3(0, 0, -8), Vec3(0, 0, 8), 9.0);
  const Object pl = lPlate(1.5);
  const Object d1 = disk(Vec3(0), Vec3(0, 0, 1), 10.0, 1.0);
  const Probe Db(b, Model::Paper), Dc(c, Model::Paper), Dp(pl, Model::Paper);
  const Probe Dd(d1, Model::Paper);
  const double faceEdge =
      worstJump(Db, [](double d, double e) { return Vec3(10 + d, 10 + e, 0.3); });
  const double edgeCorner =
      worstJump(Db, [](double d, double e) { return Vec3(10 + d, 10 + 0.5 * d, 10 + e); });
  const double capRim = worstJump(Dc, [](double d, double e) { return Vec3(9 + e, 0, 8 + d); });
  const double sideRim = worstJump(Dc, [](double d, double e) { return Vec3(9 + d, 0, 8 + e); });
  const double plateFaceEdge =
      worstJump(Dp, [](double d, double e) { return Vec3(0.5, -12 - e, 0.75 + d); });
  // Across the rim side, from mid-plane (d = R) to the top face (d -> 0).
  const double plateRim =
      worstJump(Dp, [](double d, double e) { return Vec3(0.5, -12 - e, 0.75 * (1 - d / 3.0)); });
  const double thinRim =
      worstJump(Dd, [](double d, double e) { return Vec3(10 + e, 0, 0.5 * (1 - d / 3.0)); });
  RecordProperty("box_face_edge", std::to_string(faceEdge));
  RecordProperty("box_edge_corner", std::to_string(edgeCorner));
  RecordProperty("cylinder_cap_rim", std::to_string(capRim));
  RecordProperty("cylinder_side_rim", std::to_string(sideRim));
  RecordProperty("polygon_face_edge", std::to_string(plateFaceEdge));
  RecordProperty("polygon_rim", std::to_string(plateRim));
  RecordProperty("thin_disk_rim", std::to_string(thinRim));
  EXPECT_LT(faceEdge, 0.06);
  EXPECT_LT(edgeCorner, 0.04);
  EXPECT_LT(capRim, 0.06);
  EXPECT_LT(sideRim, 0.055);
  EXPECT_LT(plateFaceEdge, 0.21);
  EXPECT_LT(plateRim, 0.2);
  EXPECT_LT(thinRim, 0.11);
  // The jumps are real (the test would see a broken normalization).
  EXPECT_GT(faceEdge, 1e-3);
  // At the surface itself (d -> 0) solid entities meet at the threshold.
  EXPECT_NEAR(Db(Vec3(10 + 1e-9, 10 - 1e-7, 0.3)), Db(Vec3(10 + 1e-9, 10 + 1e-7, 0.3)), 1e-5);
  EXPECT_NEAR(Dc(Vec3(9 - 1e-7, 0, 8 + 1e-9)), Dc(Vec3(9 + 1e-7, 0, 8 + 1e-9)), 1e-5);
  EXPECT_NEAR(Dc(Vec3(9 + 1e-9, 0, 8 - 1e-7)), Dc(Vec3(9 + 1e-9, 0, 8 + 1e-7)), 1e-5);
}

TEST(ModelPaper, PlateRimIsContinuousFromInside) {
  // BUG (include/volsample/shapes/disk.h and polygon.h, entity()): a point
  // whose projection is on the plate is always given the face class with
  // |z| - t/2, even when it is nearer the rim side, so inside a thick plate
  // the density stays the slab's interior value right up to the rim and drops
  // to the threshold outside it. Disk r = 10, t = 5 at mid-plane: 0.9915 at
  // rho = 10 - 1e-7 (and on the rim itself) vs 0.5 at rho = 10 + 1e-7. A solid
  // box's face/edge jump is 0.05 (ContinuousAcross...), so expect that.
  for (const Object& plate : {disk(Vec3(0), Vec3(0, 0, 1), 10.0, 5.0), lPlate(5.0)}) {
    SCOPED_TRACE(plate.type);
    const Probe D(plate, Model::Paper);
    const Vec3 rim = plate.type == "disk" ? Vec3(0, -10, 0) : Vec3(0, -12, 0);
    const Vec3 out(0, -1, 0);
    EXPECT_NEAR(D(rim), D.density->surfaceDensity(), 1e-6);
    EXPECT_NEAR(D(rim - 1e-7 * out), D(rim + 1e-7 * out), 0.06);
    EXPECT_NEAR(D(rim - 0.5 * out), 1.0 - D(rim + 0.5 * out), 0.06);  // like a solid face
  }
}

// --- thickness 0 -----------------------------------------------------------------

TEST(ModelThickness, ZeroThicknessPlatesNeedTheDistanceModel) {
  const std::vector<Object> plates = {disk(Vec3(1, 2, 3), glm::normalize(Vec3(1, 1, 2)), 8.0, 0.0),
                                      lPlate(0.0, 1.5)};
  for (const Object& plate : plates) {
    for (Model m : {Model::Paper, Model::Exact, Model::Point}) {
      SCOPED_TRACE(plate.type + " " + name(m));
      try {
        ObjectDensity d(plate, m, tablesFor(), 1.0);
        ADD_FAILURE() << "no error";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("thickness 0"), std::string::npos) << e.what();
      }
    }
  }
  // Distance model: the plate itself is the surface; the density peaks at 0.5 on it.
  {
    const Vec3 c(1, 2, 3), n = glm::normalize(Vec3(1, 1, 2));
    const Probe D(plates[0], Model::Distance);
    EXPECT_NEAR(D(c), 0.5, 1e-6);
    double peak = 0, prev = 1;
    for (int i = 0; i <= 40; ++i) {
      const double z = 0.1 * i;
      const double up = D(c + z * n), down = D(c - z * n);
      EXPECT_NEAR(up, down, 1e-6);  // symmetric about the plate
      EXPECT_LE(up, prev);
      if (i > 0) {
        EXPECT_LT(up, 0.5);
      }
      peak = std::max(peak, up);
      prev = up;
    }
    EXPECT_NEAR(peak, 0.5, 1e-6);
    EXPECT_EQ(D(c + 3.5 * n), 0.0);
  }
  {
    const Probe D(plates[1], Model::Distance);
    EXPECT_NEAR(D(Vec3(-7, 5, 1.5)), 0.5, 1e-6);
    EXPECT_NEAR(D(Vec3(-7, 5, 1.5 + 1.0)), D(Vec3(-7, 5, 1.5 - 1.0)), 1e-6);
    EXPECT_LT(D(Vec3(-7, 5, 2.5)), 0.3);
    EXPECT_LT(D(Vec3(5, 5, 1.5)), 0.5);  // the notch of the L is off the plate
  }
}

// --- filters ---------------------------------------------------------------------

TEST(ModelFilters, EveryFilterGivesExactlyOneDeepInsideAndZeroFarOutside) {
  const std::vector<FilterSpec> filters = {
      {Kernel::Bartlett, 2.0, 0.0}, {Kernel::Bartlett, 3.0, 0.0}, {Kernel::Box, 2.0, 0.0},
      {Kernel::Box, 3.0, 0.0},      {Kernel::Gaussian, 2.0, 0.0}, {Kernel::Gaussian, 3.0, 0.0},
      {Kernel::Gaussian, 3.0, 0.8}};
  for (const FilterSpec& f : filters) {
    const double R = f.radius;
    for (Model m : kModels) {
      SCOPED_TRACE(std::string(kernelName(f.kernel)) + " R=" + std::to_string(R) +
                   " sigma=" + std::to_string(f.sigma) + " " + name(m));
      const Probe S(sphere(Vec3(0.5), 8.0), m, 1.0, f);
      const Probe B(box(Vec3(-9), Vec3(9)), m, 1.0, f);
      const Probe C(cylinder(Vec3(0, 0, -9), Vec3(0, 0, 9), 8.0), m, 1.0, f);
      const double in = R + 0.01, eps = 1e-9;
      EXPECT_EQ(S(Vec3(0.5)), 1.0);
      EXPECT_EQ(S(Vec3(0.5) + (8.0 - in) * glm::normalize(Vec3(1, -1, 2))), 1.0);
      EXPECT_EQ(S(Vec3(0.5) + (8.0 + in) * glm::normalize(Vec3(1, -1, 2))), 0.0);
      EXPECT_EQ(B(Vec3(0)), 1.0);
      EXPECT_EQ(B(Vec3(9 - in, 9 - in, 9 - in)), 1.0);  // deep in a corner
      EXPECT_EQ(B(Vec3(9 - in, 0, 0)), 1.0);
      EXPECT_EQ(B(Vec3(9 + in, 0, 0)), 0.0);
      EXPECT_EQ(C(Vec3(8 - in, 0, 9 - in)), 1.0);  // deep in the rim
      EXPECT_EQ(C(Vec3(0, 8 + in, 0)), 0.0);
      EXPECT_EQ(C(Vec3(0, 0, -9 - in)), 0.0);
      if (m != Model::Point) {
        // And the filter reaches exactly R: just inside it the density is fractional.
        EXPECT_LT(B(Vec3(9 - R + 0.3, 0, 0)), 1.0);
        EXPECT_GT(B(Vec3(9 + R - 0.3, 0, 0)), 0.0);
        EXPECT_NEAR(B(Vec3(9 + eps, 0, 0)), 0.5, 1e-5);
      }
    }
  }
}

TEST(ModelAgreement, AllModelsAgreeFarFromSurfaces) {
  const std::vector<Object> objects = {
      sphere(Vec3(0.3, -0.2, 0.1), 8.0),
      box(Vec3(-7, -6, -8), Vec3(8, 6, 5)),
      cylinder(Vec3(-3, -2, -6), Vec3(4, 3, 7), 5.0),
      torus(Vec3(0), glm::normalize(Vec3(0, 1, 1)), 8.0, 4.0),
      disk(Vec3(0), Vec3(0, 0, 1), 9.0, 7.0),
      lPlate(7.0),
      leaf("cone", std::make_shared<Cone>(Vec3(0, 0, -7), Vec3(0, 0, 8), 8.0)),
      leaf("segment", std::make_shared<Capsule>(Vec3(-6, 0, 0), Vec3(6, 2, 1), 4.5)),
  };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const Object& o : objects) {
    SCOPED_TRACE(o.type);
    std::vector<std::unique_ptr<Probe>> probes;
    for (Model m : kModels) probes.push_back(std::make_unique<Probe>(o, m));
    const Aabb b = o.shape->bounds().dilated(5.0);
    int inside = 0, outside = 0;
    for (int n = 0; n < 3000; ++n) {
      // One draw per statement: the order of a call's arguments is unspecified
      // (GCC and clang differ), and the points must not depend on the compiler.
      const double ux = u(rng), uy = u(rng), uz = u(rng);
      const Vec3 p = b.lo + (b.hi - b.lo) * Vec3(ux, uy, uz);
      const double sd = o.shape->signedDistance(p);
      if (std::abs(sd) <= 3.0 + 1e-6) continue;
      const double want = sd < 0 ? 1.0 : 0.0;
      (sd < 0 ? inside : outside)++;
      for (std::size_t k = 0; k < probes.size(); ++k) {
        EXPECT_EQ((*probes[k])(p), want) << name(kModels[k]) << " sd=" << sd;
      }
    }
    EXPECT_GT(inside, 3);
    EXPECT_GT(outside, 50);
  }
}

// The registry is the one list of models: every entry parses by its name,
// names itself, has help, and the error lists every name.
TEST(ModelRegistry, EveryModelParsesByItsNameAndTheErrorListsThemAll) {
  std::vector<std::string> names;
  for (const ModelInfo& info : modelInfos()) {
    names.emplace_back(info.name);
    EXPECT_EQ(parseModel(info.name), info.model);
    EXPECT_EQ(modelName(info.model), info.name);
    EXPECT_FALSE(info.help.empty()) << info.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"paper", "distance", "exact", "point"}));
  try {
    parseModel("nearest");
    FAIL() << "parseModel accepted an unknown name";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected paper, distance, exact or point"),
              std::string::npos)
        << e.what();
  }
  // Every model builds a density (its kernel is in the registry).
  const Object s = sphere(Vec3(0), 4.0);
  for (const ModelInfo& info : modelInfos()) {
    const Probe p(s, info.model);
    EXPECT_EQ(p(Vec3(0)), 1.0) << info.name;
    EXPECT_EQ(p(Vec3(20, 0, 0)), 0.0) << info.name;
  }
}

// The inlined loops (shapes/inlined.h) and the model's row() agree bit for
// bit, for every shape with an inlined kernel and one without, under every
// model; the round ones have rows' reach, and spans where they are inlined.
TEST(ModelInlined, RunAtPointsAtAndDistancesAtEqualRowBitForBit) {
  const Mat3 tilt = rotationFromEulerDeg({20, -35, 70});
  const std::vector<Object> objects = {
      sphere(Vec3(0.3, -0.2, 0.1), 4.2),
      leaf("box", std::make_shared<Box>(Vec3(0.1, 0.2, -0.3), Vec3(4, 3, 2.5), tilt)),
      leaf("segment", std::make_shared<Capsule>(Vec3(-5, -1, 0.5), Vec3(5, 2, -1), 2.5)),
      cylinder(Vec3(0, 0, -3), Vec3(0, 0, 3), 3.5),
  };
  for (const Object& o : objects) {
    const bool isInlined = o.shape->inlinedKernel() >= 0;
    const bool isRound = o.type == "sphere" || o.type == "segment";
    EXPECT_EQ(isInlined, o.type != "cylinder") << o.type;
    for (Model m : kModels) {
      SCOPED_TRACE(o.type + " " + name(m));
      const Probe p(o, m, 0.7);
      const ObjectDensity& d = *p.density;
      const bool inlinedHere = isInlined && m != Model::Exact;
      EXPECT_EQ(d.rowSpans() != nullptr, isRound && inlinedHere);
      double x0, x1;
      EXPECT_EQ(d.rowReach(0.5, 0.25, x0, x1), isRound);
      // Exact: numerical integration at some voxels, so fewer of them.
      const int n = m == Model::Exact ? 24 : 150;
      constexpr int segment = ObjectDensity::kMaxRow;
      const double dx = 0.7, y = 0.35, z = -0.45;
      // runAt's placement: x[i] = x[s] + dx * (i - s), s the start of i's segment.
      std::vector<double> x(n), ys(n, y), zs(n, z), sd(n);
      for (int s0 = 0; s0 < n; s0 += segment)
        for (int i = s0; i < std::min(n, s0 + segment); ++i)
          x[i] = (-9.0 + dx * s0) + dx * (i - s0);
      std::vector<float> run(n), want(n), points(n);
      d.runAt(x.data(), y, z, dx, segment, n, run.data());
      for (int s0 = 0; s0 < n; s0 += segment)
        d.row(Vec3(x[s0], y, z), Vec3(dx, 0, 0), std::min(segment, n - s0), want.data() + s0);
      d.pointsAt(x.data(), ys.data(), zs.data(), n, points.data());
      d.distancesAt(x.data(), y, z, n, sd.data());
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(std::memcmp(&run[i], &want[i], sizeof(float)), 0) << i << " " << run[i];
        EXPECT_EQ(std::memcmp(&points[i], &want[i], sizeof(float)), 0) << i << " " << points[i];
      }
      for (int i = 0; i < n; ++i) {
        const double ref = o.shape->signedDistance(Vec3(x[i], y, z));
        EXPECT_EQ(std::memcmp(&sd[i], &ref, sizeof(double)), 0) << i;
      }
    }
  }
}

}  // namespace
}  // namespace vs
