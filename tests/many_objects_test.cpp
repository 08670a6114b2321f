// Scenes of many objects (object_bins.h, object_bvh.h): the object bins list exactly the
// objects that reach each tile, the BVH finds the same owner as a search over
// all objects, and voxelizing many objects in one indexed pass equals writing
// them one at a time (the generic writer, voxelizeInto) voxel for voxel, for
// every model and dtype, with objects overlapping, on the grid's edge and
// outside it; under the exact model overlaps are Eq. 1 of the set union.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "test_support.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/render/analytic_tracer.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/object_bvh.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/object_bins.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

using test::leaf;

// Random spheres, capsules and boxes around and across a grid of n^3 voxels:
// many overlap, some cross the grid's faces, a few lie wholly outside it.
std::vector<Object> randomObjects(int count, double n, std::uint32_t seed, int kinds = 3) {
  std::mt19937 rng(seed);
  // A few radii: the paper and exact models build one sphere and tube table per
  // radius (Fig. 2), seconds for dozens.
  std::uniform_real_distribution<double> pos(-4.0, n + 4.0), u(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 2);
  const auto rad = [&](std::mt19937& r) { return std::array<double, 3>{1.2, 2.0, 3.5}[pick(r)]; };
  std::vector<Object> out;
  for (int i = 0; i < count; ++i) {
    const Vec3 c(pos(rng), pos(rng), pos(rng));
    const int kind = i % kinds;
    if (kind == 0) {
      out.push_back(leaf("sphere", std::make_shared<Sphere>(c, rad(rng))));
    } else if (kind == 1) {
      const Vec3 d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      out.push_back(leaf("segment", std::make_shared<Capsule>(c, c + 8.0 * d, 0.5 * rad(rng))));
    } else {
      const Vec3 h(rad(rng), rad(rng), rad(rng));
      out.push_back(leaf("box", std::make_shared<Box>(Box::fromMinMax(c - h, c + h))));
    }
  }
  // Wholly outside the grid's reach, and far outside it.
  out.push_back(leaf("sphere", std::make_shared<Sphere>(Vec3(-20.0, 5.0, 5.0), 2.0)));
  out.push_back(leaf("sphere", std::make_shared<Sphere>(Vec3(1e6, 1e6, 1e6), 2.0)));
  return out;
}

// A csg node of two spheres (its distance is only a bound).
Object twoSpheres(CsgOp op, const Vec3& ca, double ra, const Vec3& cb, double rb) {
  return leaf("csg", std::make_shared<CsgShape>(
                         op, std::vector<ShapePtr>{std::make_shared<Sphere>(ca, ra),
                                                   std::make_shared<Sphere>(cb, rb)}));
}

Grid grid(std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  Grid g;
  g.dims = {nx, ny, nz};
  g.origin = Vec3(0.3, -0.2, 0.15);
  return g;
}

// Eq1Tables::forFilter caches weak pointers: keep the default filter's tables
// (the paper model's entity tables take seconds to build) alive for every test.
std::shared_ptr<Eq1Tables> defaultTables() {
  static const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  return tables;
}

VoxelizeResult vox(const Grid& g, const std::vector<Object>& objects, Model model, DType dtype,
                   int threads = 0) {
  defaultTables();
  VoxelizeOptions opt;
  opt.model = model;
  opt.dtype = dtype;
  opt.threads = threads;
  return voxelize(g, objects, opt);
}

// The objects written one after another by the generic single-object writer.
Volume oneAtATime(const Grid& g, const std::vector<Object>& objects, Model model, DType dtype) {
  Volume v(g, dtype);
  const auto tables = defaultTables();
  for (const Object& o : objects) voxelizeInto(v, ObjectDensity(o, model, tables, g.voxelUnit()));
  return v;
}

bool sameBytes(const Volume& a, const Volume& b) {
  return a.byteSize() == b.byteSize() && std::memcmp(a.data(), b.data(), a.byteSize()) == 0;
}

std::size_t differing(const Volume& a, const Volume& b) {
  const std::size_t bytes = dtypeSize(a.dtype()), n = a.byteSize() / bytes;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (std::memcmp(a.data() + i * bytes, b.data() + i * bytes, bytes) != 0) ++bad;
  return bad;
}

// The voxelizer's inlined kernels (runAt: spheres, boxes, capsules) give
// row()'s values bit for bit, and rowReach() never cuts off a non-zero voxel.
TEST(ObjectDensityRuns, InlinedRunsEqualRowAndRowReachKeepsEveryNonZeroVoxel) {
  const std::vector<Object> objs = randomObjects(30, 20.0, 21);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-6.0, 26.0);
  const double dx = 0.7;
  for (Model m : {Model::Distance, Model::Point, Model::Paper}) {
    for (const Object& o : objs) {
      const ObjectDensity d(o, m, defaultTables(), 0.7);
      for (int trial = 0; trial < 20; ++trial) {
        const double x0 = pos(rng), y = pos(rng), z = pos(rng);
        constexpr int kSeg = 8, kN = 48;
        double x[kN];
        for (int s = 0; s < kN; s += kSeg)
          for (int i = 0; i < kSeg; ++i) x[s + i] = (x0 + dx * s) + dx * double(i);
        float run[kN], row[kN];
        d.runAt(x, y, z, dx, kSeg, kN, run);
        for (int s = 0; s < kN; s += kSeg) d.row(Vec3(x[s], y, z), Vec3(dx, 0, 0), kSeg, row + s);
        ASSERT_EQ(std::memcmp(run, row, sizeof run), 0) << o.type << " " << modelName(m);
        double r0, r1;
        if (!d.rowReach(y, z, r0, r1)) continue;
        for (int i = 0; i < kN; ++i) {
          if (run[i] != 0.0f) {
            ASSERT_TRUE(x[i] >= r0 && x[i] <= r1) << o.type << " " << i;
          }
        }
        // The many-object pass's spans: the same reach, rows within their
        // plane's range, and exactly 1 where they fill.
        const RowSpans* spans = d.rowSpans();
        if (!spans) continue;
        const RowSpans::Plane plane(*spans, z);
        double s0, s1, f0, f1, py0, py1;
        if (!plane.row(y, s0, s1, f0, f1)) {
          for (int i = 0; i < kN; ++i) ASSERT_EQ(run[i], 0.0f) << o.type << " " << i;
          continue;
        }
        ASSERT_TRUE(plane.rows(py0, py1) && y >= py0 && y <= py1) << o.type;
        EXPECT_EQ(s0, r0);
        EXPECT_EQ(s1, r1);
        for (int i = 0; i < kN; ++i) {
          if (x[i] >= f0 && x[i] <= f1) {
            ASSERT_EQ(run[i], 1.0f) << o.type << " " << i;
          }
        }
      }
    }
  }
}

TEST(ObjectBins, EveryTileListsExactlyTheObjectsThatReachIt) {
  const IndexBox region{{3, -2, 0}, {70, 41, 37}};
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> lo(-10, 75), len(0, 30);
  std::vector<IndexBox> reach;
  for (int i = 0; i < 300; ++i) {
    IndexBox b;
    for (int a = 0; a < 3; ++a) b.lo[a] = lo(rng), b.hi[a] = b.lo[a] + len(rng);
    reach.push_back(b);
  }
  const ObjectBins bins(region, {16, 8, 4}, reach);
  std::size_t covered = 0;
  for (std::int64_t t = 0; t < bins.tileCount(); ++t) {
    const IndexBox tile = bins.tileBox(t);
    ASSERT_FALSE(tile.empty());
    covered += static_cast<std::size_t>(tile.voxelCount());
    std::vector<std::uint32_t> want;
    for (std::uint32_t o = 0; o < reach.size(); ++o)
      if (!reach[o].intersected(tile).empty()) want.push_back(o);
    EXPECT_EQ(std::vector<std::uint32_t>(bins.begin(t), bins.end(t)), want) << "tile " << t;
  }
  EXPECT_EQ(covered, static_cast<std::size_t>(region.voxelCount()));
  const auto [z0, z1] = bins.tilesInZ(9, 13);  // tile layers 2 and 3 (z in [8, 16))
  for (std::int64_t t = 0; t < bins.tileCount(); ++t) {
    const IndexBox b = bins.tileBox(t);
    EXPECT_EQ(t >= z0 && t < z1, b.lo[2] < 13 && b.hi[2] > 9) << t;
  }
}

TEST(ObjectBvh, NearestEqualsTheSearchOverAllObjects) {
  std::vector<Object> objs = randomObjects(400, 40.0, 11);
  // CSG nodes, whose distances are only bounds.
  objs.push_back(twoSpheres(CsgOp::Intersection, Vec3(20.0), 6.0, Vec3(24.0, 20.0, 20.0), 6.0));
  objs.push_back(twoSpheres(CsgOp::Difference, Vec3(10.0), 5.0, Vec3(12.0, 10.0, 10.0), 4.0));
  std::vector<const Shape*> shapes;
  std::vector<Aabb> boxes;
  for (const Object& o : objs) shapes.push_back(o.shape.get()), boxes.push_back(o.shape->bounds());
  // Duplicates: ties go to the lowest index.
  shapes.push_back(shapes[5]);
  shapes.push_back(shapes[0]);
  std::vector<double> thresholds(shapes.size(), 0.5);

  Grid g;
  g.dims = {8, 8, 8};
  const Volume v(g, DType::UInt8);
  const VolumeSampler sampler(v);
  const DiscreteTracer tracer(sampler, shapes, thresholds, DiscreteTracerOptions{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-10.0, 50.0);
  int inside = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 p(pos(rng), pos(rng), pos(rng));
    int best = 0;
    double bestD = shapes[0]->signedDistance(p);
    for (std::size_t o = 1; o < shapes.size(); ++o) {
      const double d = shapes[o]->signedDistance(p);
      if (d < bestD) bestD = d, best = int(o);
    }
    inside += bestD < 0.0;
    ASSERT_EQ(tracer.owner(p), best) << p.x << " " << p.y << " " << p.z;
  }
  EXPECT_GT(inside, 50);
  // Points on the objects' surfaces and centres, where many boxes meet.
  for (std::size_t o = 0; o < objs.size(); ++o) {
    const Aabb b = objs[o].shape->bounds();
    for (const Vec3& p : {0.5 * (b.lo + b.hi), b.lo, b.hi}) {
      int best = 0;
      double bestD = shapes[0]->signedDistance(p);
      for (std::size_t q = 1; q < shapes.size(); ++q) {
        const double d = shapes[q]->signedDistance(p);
        if (d < bestD) bestD = d, best = int(q);
      }
      ASSERT_EQ(tracer.owner(p), best);
    }
  }
  (void)boxes;
}

// The analytic tracer through the BVH's ray traversal finds the hit a loop
// over all objects finds (nearest entry beyond tmin, ties to the lowest index),
// from outside, from inside objects and from surfaces.
TEST(ObjectBvh, AnalyticTracerHitsEqualTheSearchOverAllObjects) {
  std::vector<Object> objs = randomObjects(300, 40.0, 13);
  const auto sphere = [](Vec3 c, double r) { return std::make_shared<Sphere>(c, r); };
  objs.push_back(twoSpheres(CsgOp::Difference, Vec3(10.0), 5.0, Vec3(12.0, 10.0, 10.0), 4.0));
  // A tie, away from the others.
  objs.push_back(leaf("sphere", sphere(Vec3(30.0, 70.0, 70.0), 2.0)));
  objs.push_back(leaf("sphere", sphere(Vec3(30.0, 70.0, 70.0), 2.0)));
  std::vector<const Shape*> shapes;
  for (const Object& o : objs) shapes.push_back(o.shape.get());
  const AnalyticTracer tracer(shapes, 1.0);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> pos(-10.0, 50.0), u(-1.0, 1.0);
  int hits = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Ray ray;
    ray.origin =
        trial % 3 == 0 ? Vec3(pos(rng), pos(rng), pos(rng)) : Vec3(-30.0, pos(rng), pos(rng));
    Vec3 d(trial % 3 == 0 ? u(rng) : 1.0, 0.4 * u(rng), 0.4 * u(rng));
    if (trial % 97 == 0) d = Vec3(1.0, 0.0, 0.0);  // axis-parallel: zero slabs
    ray.dir = glm::normalize(d);
    if (trial == 5) ray.origin = Vec3(-30.0, 70.0, 70.0), ray.dir = Vec3(1.0, 0.0, 0.0);
    const bool fromSurface = trial % 5 == 1;
    const double tmin = trial % 7 == 0 ? 3.0 : 0.0;
    TraceCounters c;
    const TraceResult r = tracer.trace(ray, tmin, 200.0, fromSurface, false, c);
    // The loop the tracer replaced.
    const double eps = fromSurface ? 1e-6 : 0.0;
    double bestT = std::numeric_limits<double>::infinity();
    int best = -1;
    IntervalList iv;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      shapes[i]->rayIntervals(ray.origin, ray.dir, 200.0, iv);
      for (const Interval& in : iv)
        if (in.t0 > tmin + eps && in.t0 < bestT) {
          bestT = in.t0, best = int(i);
          break;
        }
    }
    ASSERT_EQ(r.hit, best >= 0) << trial;
    if (best < 0) continue;
    ++hits;
    ASSERT_EQ(r.object, best) << trial;
    ASSERT_NEAR(r.t, bestT, 1e-9) << trial;
    if (trial == 5) {
      EXPECT_EQ(r.object, int(objs.size()) - 2) << "the tie goes to the lower index";
    }
  }
  EXPECT_GT(hits, 1000);
}

// Every model but exact keeps the maximum where objects overlap; the exact
// model does too where the filter sees only one object.
TEST(ManyObjects, EqualOneObjectAtATimeForEveryModelAndDType) {
  const Grid g = grid(37, 30, 28);
  // Boxes would make the paper model build its edge and corner tables
  // (seconds), so it gets spheres and capsules.
  const std::vector<Object> all = randomObjects(60, 32.0, 5), round = randomObjects(60, 32.0, 5, 2);
  for (Model m : {Model::Distance, Model::Paper, Model::Point}) {
    const std::vector<Object>& objs = m == Model::Paper ? round : all;
    for (DType t : {DType::UInt8, DType::UInt16, DType::Float32}) {
      SCOPED_TRACE(std::string(modelName(m)) + " " + std::string(dtypeName(t)));
      const Volume many = vox(g, objs, m, t).volume;
      const Volume ref = oneAtATime(g, objs, m, t);
      EXPECT_EQ(differing(many, ref), 0u);
    }
  }
  // Exact: spheres and capsules far enough apart that no filter ball meets two.
  std::vector<Object> apart;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3 c(-1.0 + 11.0 * i, 2.0 + 11.0 * j, 8.0 + 3.0 * ((i + j) % 2));
      if (i + j != 2)
        apart.push_back(leaf("sphere", std::make_shared<Sphere>(c, i == 1 ? 1.2 : 2.0)));
      else
        apart.push_back(
            leaf("segment", std::make_shared<Capsule>(c, c + Vec3(1.5, 0.5, 0.7), 1.0)));
    }
  const Grid ge = grid(24, 24, 18);
  for (DType t : {DType::UInt8, DType::UInt16, DType::Float32}) {
    SCOPED_TRACE(std::string("exact ") + std::string(dtypeName(t)));
    EXPECT_EQ(
        differing(vox(ge, apart, Model::Exact, t).volume, oneAtATime(ge, apart, Model::Exact, t)),
        0u);
  }
}

// Objects larger than the filter: the indexed pass fills their deep insides
// row by row (ObjectDensity::rowSpans) where the single-object writer fills
// bricks, on an anisotropic grid off the integer lattice; the bytes agree.
TEST(ManyObjects, DeepInsidesFilledByRowEqualTheBrickWriter) {
  Grid g = grid(48, 40, 44);
  g.spacing = Vec3(0.9, 1.1, 0.8);
  g.origin = Vec3(-1.37, 0.61, -0.23);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> pos(-3.0, 40.0), u(-1.0, 1.0);
  std::vector<Object> objs;
  for (int i = 0; i < 24; ++i) {
    const Vec3 c(pos(rng), pos(rng), pos(rng));
    if (i % 2 == 0) {
      objs.push_back(leaf("sphere", std::make_shared<Sphere>(c, i % 4 == 0 ? 7.3 : 5.1)));
    } else {
      const Vec3 d(u(rng), u(rng), u(rng));
      objs.push_back(leaf("segment", std::make_shared<Capsule>(c, c + 9.0 * d, 4.6)));
    }
  }
  for (Model m : {Model::Distance, Model::Point, Model::Paper}) {
    for (DType t : {DType::UInt8, DType::UInt16, DType::Float32}) {
      SCOPED_TRACE(std::string(modelName(m)) + " " + std::string(dtypeName(t)));
      const VoxelizeResult many = vox(g, objs, m, t);
      EXPECT_EQ(differing(many.volume, oneAtATime(g, objs, m, t)), 0u);
      EXPECT_GT(many.stats.interiorVoxels, 1000u);
    }
  }
}

TEST(ManyObjects, ExactModelIntegratesTheSetUnionWhereObjectsOverlap) {
  const Grid g = grid(26, 20, 20);
  const Object a = leaf("sphere", std::make_shared<Sphere>(Vec3(9.2, 10.1, 9.7), 4.5));
  const Object b = leaf("sphere", std::make_shared<Sphere>(Vec3(15.3, 9.4, 10.6), 3.8));
  Object u;
  u.type = "csg";
  u.shape = std::make_shared<CsgShape>(CsgOp::Union, std::vector<ShapePtr>{a.shape, b.shape});
  u.node = CsgNode{CsgOp::Union, false, {a, b}};
  const auto tables = defaultTables();
  const ObjectDensity da(a, Model::Exact, tables, 1.0), db(b, Model::Exact, tables, 1.0);
  const Volume many = vox(g, {a, b}, Model::Exact, DType::Float32).volume;
  const Volume csg = vox(g, {u}, Model::Exact, DType::Float32).volume;
  const Volume va = vox(g, {a}, Model::Exact, DType::Float32).volume;
  const Volume vb = vox(g, {b}, Model::Exact, DType::Float32).volume;
  const float *m = many.as<float>(), *c = csg.as<float>(), *pa = va.as<float>(),
              *pb = vb.as<float>();
  std::size_t both = 0, bad = 0, above = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(g.voxelCount()); ++i) {
    const bool fa = pa[i] > 0.0f && pa[i]<1.0f, fb = pb[i]> 0.0f && pb[i] < 1.0f;
    if (fa && fb) {
      ++both;
      // Eq. 1 of the union, as the csg union node integrates it, and never
      // below either object's own (tabulated) density: the integration's
      // error (~1e-4) may fall short of a table where the other object is faint.
      if (m[i] != std::max({c[i], pa[i], pb[i]}) && bad++ < 5)
        ADD_FAILURE() << "both " << i << ": " << m[i] << " vs csg " << c[i] << " a " << pa[i]
                      << " b " << pb[i];
      if (m[i] > std::max(pa[i], pb[i]) + 1e-4f) ++above;
    } else if (m[i] != std::max(pa[i], pb[i]) && bad++ < 5) {
      ADD_FAILURE() << "one " << i << ": " << m[i] << " vs " << pa[i] << " " << pb[i] << " csg "
                    << c[i];
    }
  }
  EXPECT_GT(both, 200u);
  EXPECT_GT(above, 50u) << "the union holds more than either object where both are seen";
  EXPECT_EQ(bad, 0u);
  (void)da, (void)db;
}

TEST(ManyObjects, OneAndTwoThreadsAndRegionsAreBitIdentical) {
  const Grid g = grid(41, 35, 33);
  for (Model m : {Model::Distance, Model::Paper}) {
    const std::vector<Object> objs = randomObjects(120, 36.0, 9, m == Model::Paper ? 2 : 3);
    const Volume one = vox(g, objs, m, DType::UInt8, 1).volume;
    const Volume two = vox(g, objs, m, DType::UInt8, 2).volume;
    EXPECT_TRUE(sameBytes(one, two)) << modelName(m);
    // A region is the block of the whole.
    VoxelizeOptions opt;
    opt.model = m;
    opt.region = IndexBox{{5, 3, 7}, {30, 33, 20}};
    const Volume r = voxelize(g, objs, opt).volume;
    std::size_t bad = 0;
    for (std::int64_t k = 7; k < 20; ++k)
      for (std::int64_t j = 3; j < 33; ++j)
        for (std::int64_t i = 5; i < 30; ++i)
          bad += r.as<std::uint8_t>()[r.grid().linear(i - 5, j - 3, k - 7)] !=
                 one.as<std::uint8_t>()[g.linear(i, j, k)];
    EXPECT_EQ(bad, 0u) << modelName(m);
  }
  // Exact, with overlaps integrated as unions.
  const Grid ge = grid(18, 16, 16);
  const std::vector<Object> few = randomObjects(8, 14.0, 4, 1);  // spheres
  EXPECT_TRUE(sameBytes(vox(ge, few, Model::Exact, DType::Float32, 1).volume,
                        vox(ge, few, Model::Exact, DType::Float32, 2).volume));
}

}  // namespace
}  // namespace vs
