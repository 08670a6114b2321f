// The `cell` filter (partial volumes, docs/PARTIAL_VOLUMES.md) on every path
// that runs without the polyhedral integrator: a sphere against an
// independent reference (the exact area of a disk ∩ rectangle, integrated
// over z by tanh-sinh), anisotropic and oriented grids, volumes of a cylinder
// and a torus, models, --threads and --region bit identity, labels and
// fractions, and the front ends' refusals. The polyhedral cases are in
// tests/cell_filter_polyhedral_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <cmath>
#include <vector>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/volume_formats.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"
#include "voxelizer_support.h"

namespace vs {
namespace {

using voxelizer_test::boxObj;
using voxelizer_test::sphereObj;

// ∫_{a}^{b} sqrt(r² - x²) dx for -r <= a <= b <= r.
double chordIntegral(double r, double a, double b) {
  const auto S = [r](double x) {
    x = std::clamp(x, -r, r);
    return 0.5 * (x * std::sqrt(std::max(0.0, r * r - x * x)) + r * r * std::asin(x / r));
  };
  return S(b) - S(a);
}

// ∫_{x0}^{x1} clamp(s(x), y0, y1) dx with s(x) = sqrt(r² - x²) on |x| < r and
// 0 outside, in closed form between the points where s crosses y0 or y1.
double clampedIntegral(double r, double x0, double x1, double y0, double y1) {
  std::vector<double> cuts{x0, x1};
  for (double y : {y0, y1})
    if (y > 0.0 && y < r) {
      const double x = std::sqrt(r * r - y * y);
      cuts.push_back(-x);
      cuts.push_back(x);
    }
  // s is monotone on each side of 0, so a piece between cuts is one case.
  cuts.push_back(-r);
  cuts.push_back(0.0);
  cuts.push_back(r);
  std::sort(cuts.begin(), cuts.end());
  double sum = 0.0;
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    const double a = std::max(cuts[c], x0), b = std::min(cuts[c + 1], x1);
    if (!(b > a)) continue;
    const double m = 0.5 * (a + b);
    const double s = std::abs(m) < r ? std::sqrt(r * r - m * m) : 0.0;
    if (s <= y0)
      sum += y0 * (b - a);
    else if (s >= y1)
      sum += y1 * (b - a);
    else
      sum += chordIntegral(r, std::max(a, -r), std::min(b, r));
  }
  return sum;
}

// Area of the disk |(x, y)| <= r ∩ [x0, x1] x [y0, y1]: the chord from -s to
// s clipped to [y0, y1], i.e. clamp(s) - clamp(-s) = clamp(s) + clamp'(s) with
// clamp' the clamp to [-y1, -y0].
double diskRectArea(double r, double x0, double x1, double y0, double y1) {
  if (r <= 0.0) return 0.0;
  return clampedIntegral(r, x0, x1, y0, y1) + clampedIntegral(r, x0, x1, -y1, -y0);
}

// |ball(c, R) ∩ [lo, hi]| / |[lo, hi]|: the exact disk ∩ rectangle area of
// each z-section, integrated by tanh-sinh between the heights where the
// section's circle meets a corner or an edge of the rectangle (where the
// area is not smooth).
double sphereBoxFraction(const Vec3& c, double R, const Vec3& lo, const Vec3& hi) {
  const Vec3 a = lo - c, b = hi - c;
  const auto area = [&](double z) {
    return diskRectArea(std::sqrt(std::max(0.0, R * R - z * z)), a.x, b.x, a.y, b.y);
  };
  std::vector<double> cuts{a.z, b.z, -R, R};
  for (double x : {a.x, b.x, 0.0})
    for (double y : {a.y, b.y, 0.0}) {
      const double d2 = R * R - x * x - y * y;
      if (d2 > 0.0) {
        cuts.push_back(std::sqrt(d2));
        cuts.push_back(-std::sqrt(d2));
      }
    }
  std::sort(cuts.begin(), cuts.end());
  thread_local boost::math::quadrature::tanh_sinh<double> ts;
  double v = 0.0;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double z0 = std::max({cuts[i], a.z, -R}), z1 = std::min({cuts[i + 1], b.z, R});
    if (z1 > z0) v += ts.integrate(area, z0, z1, 1e-13);
  }
  const Vec3 s = hi - lo;
  return v / (s.x * s.y * s.z);
}

VoxelizeOptions cellOptions(DType dtype = DType::Float32, Model model = Model::Distance) {
  VoxelizeOptions o;
  o.filter.kernel = Kernel::Cell;
  o.dtype = dtype;
  o.model = model;
  return o;
}

TEST(CellReference, TheReferenceIsRight) {
  // Whole ball inside, half space, and a cube corner at the centre.
  EXPECT_NEAR(sphereBoxFraction(Vec3(0), 1.0, Vec3(-2), Vec3(2)), 4.0 / 3.0 * kPi / 64.0, 1e-13);
  EXPECT_NEAR(sphereBoxFraction(Vec3(0), 3.0, Vec3(0, -1, -1), Vec3(1, 1, 1)), 1.0, 1e-13);
  EXPECT_NEAR(sphereBoxFraction(Vec3(0), 1.0, Vec3(0), Vec3(1)), kPi / 6.0, 1e-13);
  EXPECT_NEAR(diskRectArea(1.0, -1, 1, 0, 1), kPi / 2.0, 1e-14);
}

// Every voxel of a sphere within 1e-7 of the reference, on a grid with the
// given spacing (and directions: then the sphere is compared in the grid's
// own frame, where the cells are axis-aligned boxes).
void expectSphereMatches(const Grid& g, const Vec3& centre, double radius) {
  const VoxelizeResult r = voxelize(g, {sphereObj(centre, radius)}, cellOptions());
  const Vec3 local =
      g.axisAligned() ? centre : glm::transpose(g.directions) * (centre - g.origin) + Vec3(0.0);
  const Vec3 origin = g.axisAligned() ? g.origin : Vec3(0.0);
  double worst = 0.0;
  std::size_t partial = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const Vec3 c = origin + g.spacing * Vec3(double(i), double(j), double(k));
        const double want =
            sphereBoxFraction(local, radius, c - 0.5 * g.spacing, c + 0.5 * g.spacing);
        const double got = r.volume.as<float>()[g.linear(i, j, k)];
        // float32 storage rounds by up to 2^-25 on top of the 1e-7.
        worst = std::max(worst, std::abs(got - want));
        partial += got > 0.0 && got < 1.0;
        ASSERT_NEAR(got, want, 1e-7 + 6e-8) << i << " " << j << " " << k;
      }
  EXPECT_GT(partial, 100u);
  ::testing::Test::RecordProperty("worst", std::to_string(worst));
}

TEST(CellFilter, SphereMatchesTheIndependentReference) {
  Grid g = voxelizer_test::cubeGrid(20);
  expectSphereMatches(g, Vec3(9.63, 10.21, 9.87), 6.3);
}

TEST(CellFilter, AnisotropicGrid) {
  Grid g;
  g.dims = {18, 24, 13};
  g.spacing = Vec3(1.0, 0.7, 1.3);
  g.origin = Vec3(-2.0, 1.0, 0.5);
  expectSphereMatches(g, Vec3(6.4, 9.3, 8.1), 5.1);
}

TEST(CellFilter, OrientedGridIsTheCellOfTheGrid) {
  Grid g;
  g.dims = {20, 20, 20};
  g.spacing = Vec3(0.9, 1.1, 1.0);
  g.origin = Vec3(3.0, -2.0, 1.0);
  g.directions = rotationFromAxisAngle(Vec3(1, 2, 3), 33.0);
  // A reflection too (a flipped axis, NIfTI's qfac = -1).
  g.directions[0] = -g.directions[0];
  const Vec3 centre = g.worldFromIndex(Vec3(9.3, 10.6, 9.2));
  expectSphereMatches(g, centre, 6.0);
}

TEST(CellFilter, EveryModelButPointGivesTheFractionAndPointStaysPointSampling) {
  const Grid g = voxelizer_test::cubeGrid(16);
  const std::vector<Object> objs{sphereObj(Vec3(7.4, 8.1, 7.7), 4.6)};
  const VoxelizeResult d = voxelize(g, objs, cellOptions(DType::Float32, Model::Distance));
  for (Model m : {Model::Paper, Model::Exact}) {
    const VoxelizeResult r = voxelize(g, objs, cellOptions(DType::Float32, m));
    ASSERT_EQ(r.volume.byteSize(), d.volume.byteSize());
    EXPECT_TRUE(std::equal(r.volume.data(), r.volume.data() + r.volume.byteSize(), d.volume.data()))
        << modelName(m);
  }
  VoxelizeOptions point = cellOptions(DType::UInt8, Model::Point);
  VoxelizeOptions pointBartlett = point;
  pointBartlett.filter.kernel = Kernel::Bartlett;
  const VoxelizeResult p = voxelize(g, objs, point), pb = voxelize(g, objs, pointBartlett);
  ASSERT_EQ(p.volume.byteSize(), pb.volume.byteSize());
  EXPECT_TRUE(std::equal(p.volume.data(), p.volume.data() + p.volume.byteSize(), pb.volume.data()));
  // And the provenance says cell without a radius.
  EXPECT_EQ(d.volume.metadata().at("volsample_filter"), "cell");
  EXPECT_EQ(d.volume.metadata().count("volsample_filter_radius"), 0u);
}

// Σ D |cell| against the solid's volume: each partial voxel within 1e-7 of its
// fraction, so the sum within (partial voxels) * 1e-7 * |cell| (+ float32).
void expectVolume(const Object& o, const Grid& g, double volume) {
  const VoxelizeResult r = voxelize(g, {o}, cellOptions());
  double sum = 0.0;
  std::size_t partial = 0;
  for (std::int64_t v = 0; v < g.voxelCount(); ++v) {
    const double d = r.volume.as<float>()[v];
    sum += d;
    partial += d > 0.0 && d < 1.0;
  }
  const double cell = g.spacing.x * g.spacing.y * g.spacing.z;
  ASSERT_GT(partial, 50u);
  EXPECT_NEAR(sum * cell, volume, double(partial) * (1e-7 + 6e-8) * cell) << o.type;
}

TEST(CellFilter, CylinderTorusAndConeVolumes) {
  Grid g;
  g.dims = {32, 34, 28};
  g.spacing = Vec3(1.0, 0.8, 1.1);
  const double r = 5.3, L = 14.2;
  expectVolume(test::leaf("cylinder", std::make_shared<Cylinder>(Vec3(15.2, 11.1, 6.3),
                                                                 Vec3(14.1, 12.9, 6.3 + L), r)),
               g, kPi * r * r * std::sqrt(1.1 * 1.1 + 1.8 * 1.8 + L * L));
  const double R = 9.1, a = 3.2;
  expectVolume(
      test::leaf("torus", std::make_shared<Torus>(Vec3(15.7, 13.5, 14.9),
                                                  glm::normalize(Vec3(0.2, 0.3, 1.0)), R, a)),
      g, 2.0 * kPi * kPi * R * a * a);
}

TEST(CellFilter, ZeroThicknessDiskIsEmpty) {
  const Grid g = voxelizer_test::cubeGrid(12);
  const VoxelizeResult r = voxelize(
      g, {test::leaf("disk", std::make_shared<Disk>(Vec3(6.1, 5.8, 6.0), Vec3(0, 0, 1), 4.0, 0.0))},
      cellOptions());
  for (std::int64_t v = 0; v < g.voxelCount(); ++v) ASSERT_EQ(r.volume.as<float>()[v], 0.0f);
}

std::vector<Object> mixedScene() {
  std::vector<Object> objs{sphereObj(Vec3(9.3, 10.7, 8.2), 5.4),
                           boxObj(Vec3(2.3, 3.1, 4.4), Vec3(12.6, 8.9, 13.2))};
  objs.push_back(test::leaf(
      "torus", std::make_shared<Torus>(Vec3(13.1, 12.2, 11.3), Vec3(0, 0, 1), 5.0, 1.7)));
  objs.push_back(voxelizer_test::csgObj(
      CsgOp::Difference,
      {boxObj(Vec3(14.2, 2.2, 2.7), Vec3(20.8, 9.1, 9.9)), sphereObj(Vec3(17.1, 5.2, 6.6), 3.1)}));
  return objs;
}

TEST(CellFilter, ThreadsAndRegionsAreBitIdentical) {
  // Coarse anisotropic cells over the mixed scene (curved, polyhedral and CSG
  // objects), so that the quadrature's crossed cells stay few: this test also
  // runs under ThreadSanitizer.
  Grid g;
  g.dims = {15, 15, 13};
  g.spacing = Vec3(1.6, 1.45, 1.5);
  const std::vector<Object> objs = mixedScene();
  VoxelizeOptions o = cellOptions(DType::Float32);
  o.threads = 1;
  const VoxelizeResult one = voxelize(g, objs, o);
  o.threads = 2;
  test::expectSameVolume(voxelize(g, objs, o).volume, one.volume);
  const IndexBox blocks[] = {IndexBox{{2, 3, 1}, {11, 11, 9}}, IndexBox{{0, 0, 6}, {15, 15, 7}},
                             IndexBox{{7, 1, 0}, {8, 14, 13}}};
  for (const IndexBox& b : blocks) {
    o.region = b;
    const VoxelizeResult part = voxelize(g, objs, o);
    EXPECT_EQ(
        std::vector<std::uint8_t>(part.volume.data(), part.volume.data() + part.volume.byteSize()),
        test::blockBytes(one.volume, b));
  }
  // Every dtype quantizes the same float: a region in uint8 and uint16 is the
  // whole float32 result's block, quantized.
  const float* whole = one.volume.as<float>();
  const IndexBox& b = blocks[0];
  for (DType t : {DType::UInt8, DType::UInt16}) {
    VoxelizeOptions q = cellOptions(t);
    q.region = b;
    const Volume part = voxelize(g, objs, q).volume;
    std::size_t n = 0, differ = 0;
    for (std::int64_t k = b.lo[2]; k < b.hi[2]; ++k)
      for (std::int64_t j = b.lo[1]; j < b.hi[1]; ++j)
        for (std::int64_t i = b.lo[0]; i < b.hi[0]; ++i, ++n) {
          const float d = whole[g.linear(i, j, k)];
          const bool same = t == DType::UInt8
                                ? part.as<std::uint8_t>()[n] == quantizeAs<std::uint8_t>(d)
                                : part.as<std::uint16_t>()[n] == quantizeAs<std::uint16_t>(d);
          differ += !same;
        }
    EXPECT_EQ(differ, 0u) << dtypeName(t);
  }
}

TEST(CellFilter, SampledDataIsRefusedByName) {
  test::TempDir d;
  Volume v(voxelizer_test::cubeGrid(6), DType::Float32);
  writeVolume(v, d.file("blob.nrrd"));
  test::writeFile(d / "s.json", R"({"grid": {"dims": [8, 8, 8]}, "filter": {"kernel": "cell"},
    "objects": [{"type": "volume", "file": "blob.nrrd", "name": "blob"}]})");
  const test::CliRun r = test::runCli(d, "voxelize s.json -o out.nrrd");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("objects[0]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cell filter does not apply to sampled data"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d / "out.nrrd"));
}

TEST(CellFilter, FrontEnds) {
  test::TempDir d;
  test::writeFile(d / "s.json", R"({"grid": {"dims": [12, 12, 12]},
    "camera": {"type": "orthographic", "eye": [6, -20, 6], "look_at": [6, 6, 6], "width": 14},
    "objects": [{"type": "sphere", "center": [6, 6, 6], "radius": 3.3}]})");
  const test::CliRun ok =
      test::runCli(d, "voxelize s.json -o a.nrrd --filter cell --dtype float32");
  ASSERT_EQ(ok.rc, 0) << ok.err;
  const Volume a = readVolume(d.file("a.nrrd"));
  double sum = 0.0;
  for (std::int64_t i = 0; i < a.grid().voxelCount(); ++i) sum += a.as<float>()[i];
  EXPECT_NEAR(sum, 4.0 / 3.0 * kPi * 3.3 * 3.3 * 3.3, 1e-4);
  // The renderer needs a radial profile: a clear refusal.
  const test::CliRun render = test::runCli(d, "render s.json -o a.png --filter cell");
  EXPECT_NE(render.rc, 0);
  EXPECT_NE(render.err.find("--filter cell"), std::string::npos) << render.err;
  const test::CliRun tables = test::runCli(d, "tables --filter cell");
  EXPECT_EQ(tables.rc, 0) << tables.err;
  EXPECT_NE(tables.out.find("no Eq. 1 tables"), std::string::npos) << tables.out;
}

TEST(CellFilter, NoEq1TableIsEverBuiltForTheCell) {
  const Filter f({Kernel::Cell, 3.0, 0.0});
  EXPECT_FALSE(f.info().radial);
  EXPECT_THROW(f.weight(0.5), Error);
  const Eq1Tables t(f);
  EXPECT_THROW(t.halfSpace(), Error);
  // A voxelization builds none (the tables of this filter stay empty).
  const auto shared = Eq1Tables::forFilter(f);
  voxelize(voxelizer_test::cubeGrid(10), mixedScene(), cellOptions());
  EXPECT_TRUE(shared->builtTables().empty());
}

// Labels and fractions: earlier objects take precedence, so the fractions of
// a voxel sum to its union's fraction (1 inside the union) and the labels
// are the largest fraction's object, the background's 0 included.
TEST(CellFilter, LabelsAndFractionsAddUp) {
  const Grid g = voxelizer_test::cubeGrid(18);
  // A small sphere inside a big one (second), and a box overlapping both.
  const Vec3 c(8.7, 9.2, 8.9);
  const double rs = 3.1, rb = 6.4;
  const std::vector<Object> objs{sphereObj(c, rs), sphereObj(c, rb),
                                 boxObj(Vec3(8.2, 1.3, 2.2), Vec3(16.6, 16.1, 6.3))};
  VoxelizeOptions o = cellOptions();
  o.labels = o.fractions = true;
  const VoxelizeResult r = voxelize(g, objs, o);
  const std::int64_t nz = g.dims[2];
  const float* f = r.fractions.as<float>();
  std::size_t full = 0, mixed = 0;
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const std::size_t v = g.linear(i, j, k);
        const std::size_t per = std::size_t(g.voxelCount());
        const double f0 = f[v], f1 = f[v + per], f2 = f[v + 2 * per];
        const double sum = f0 + f1 + f2;
        ASSERT_LE(sum, 1.0 + 1e-6);
        ASSERT_GE(std::min({f0, f1, f2}), 0.0);
        const Vec3 p(i, j, k);
        const double small = sphereBoxFraction(c, rs, p - 0.5, p + 0.5);
        const double big = sphereBoxFraction(c, rb, p - 0.5, p + 0.5);
        // The small sphere first: its own fraction; the big one what is left.
        ASSERT_NEAR(f0, small, 1.6e-7);
        const bool boxHere = i >= 8 && j >= 1 && k >= 2 && k <= 6;
        if (!boxHere) {
          ASSERT_NEAR(f1, big - small, 1e-6) << i << " " << j << " " << k;
          ASSERT_EQ(f2, 0.0f);
        }
        // Deep in the union: the fractions sum to 1.
        if (big == 1.0 || (i >= 9 && i <= 15 && j >= 2 && j <= 15 && k >= 3 && k <= 5)) {
          ASSERT_NEAR(sum, 1.0, 1e-6) << i << " " << j << " " << k;
          ++full;
        }
        if (f1 > 0.0 && f2 > 0.0 && f1 + f2 < 1.0) ++mixed;
        // Labels: the largest fraction; the background (1 - sum) wins ties.
        const double bg = 1.0 - sum;
        int want = 0;
        double best = bg;
        for (int q = 0; q < 3; ++q) {
          const double fq = f[v + std::size_t(q) * per];
          if (fq > best + 1e-6) {
            best = fq;
            want = q + 1;
          }
        }
        const int got = r.labels.as<std::uint8_t>()[v];
        if (std::abs(best - bg) > 1e-6 || want == 0) {
          bool near = want == got;
          // Near-ties (within float rounding) may go either way.
          if (!near && got > 0) near = std::abs(f[v + std::size_t(got - 1) * per] - best) <= 1e-6;
          if (!near && got == 0) near = std::abs(bg - best) <= 1e-6;
          ASSERT_TRUE(near) << i << " " << j << " " << k << ": label " << got << ", want " << want;
        }
      }
  EXPECT_GT(full, 200u);
  EXPECT_GT(mixed, 5u);  // the box and the big sphere share cells fractionally
  // The main output is the objects' union by maximum, as without labels.
  VoxelizeOptions plain = cellOptions();
  test::expectSameVolume(r.volume, voxelize(g, objs, plain).volume);
}

}  // namespace
}  // namespace vs
