// The voxelizer's outputs: where each voxel is evaluated, the filter radius,
// statistics, metadata and interior thresholds, errors naming the object,
// provenance round trips and the pass each writer's mode picks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "test_meshes.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/pass_plan.h"
#include "volsample/voxelize/provenance.h"
#include "volsample/voxelize/voxelizer.h"
#include "voxelizer_support.h"

namespace vs {
namespace {

using namespace voxelizer_test;

// --- Where each voxel is evaluated --------------------------------------------

TEST(VoxelizerGrid, VoxelIJKIsEvaluatedAtOriginPlusSpacingTimesIJK) {
  Grid g;
  g.dims = {24, 30, 18};
  g.origin = Vec3(-3.7, 2.1, 5.3);
  g.spacing = Vec3(0.5, 0.75, 1.25);  // voxel unit 0.5, R = 1.5 world units
  const Object sphere = sphereObj(Vec3(1.13, 12.3, 16.1), 3.3);
  const Object box = leaf("box", std::make_shared<Box>(Vec3(1.0, 11.4, 15.2), Vec3(2.2, 2.8, 3.6),
                                                       rotationFromEulerDeg(Vec3(12, -20, 33))));
  auto tables = tablesFor(FilterSpec{});
  for (Model m : kModels) {
    for (const Object* o : {&sphere, &box}) {
      if (m == Model::Exact && o == &box) continue;  // tilted edges integrate numerically
      SCOPED_TRACE(name(m) + " " + o->type);
      const Volume v = vox(g, {*o}, m, DType::Float32).volume;
      const ObjectDensity density(*o, m, tables, g.voxelUnit());
      double worst = 0, worstShifted = 0;
      std::size_t partial = 0;
      for (std::int64_t k = 0; k < g.dims[2]; ++k)
        for (std::int64_t j = 0; j < g.dims[1]; ++j)
          for (std::int64_t i = 0; i < g.dims[0]; ++i) {
            const double got = v.as<float>()[g.linear(i, j, k)];
            const double want = density.at(g.worldFromIndex(i, j, k));
            worst = std::max(worst, std::abs(got - want));
            // The cell-corner convention would sample half a voxel off.
            const Vec3 corner = g.worldFromIndex(Vec3(i + 0.5, j + 0.5, k + 0.5));
            worstShifted = std::max(worstShifted, std::abs(got - density.at(corner)));
            partial += got > 0 && got < 1;
          }
      if (m != Model::Point) {
        EXPECT_GT(partial, 200u);
      }
      EXPECT_LE(worst, m == Model::Point ? 0.0 : 1e-6);
      EXPECT_GT(worstShifted, 0.05) << "the comparison must be able to see a half-voxel shift";
    }
  }
  // Explicit spot check: the voxel whose centre is nearest the sphere centre is full.
  const Volume v = vox(g, {sphere}, Model::Distance, DType::UInt8).volume;
  const Vec3 ijk = glm::round(g.indexFromWorld(Vec3(1.13, 12.3, 16.1)));
  EXPECT_EQ(
      v.as<std::uint8_t>()[g.linear(std::int64_t(ijk.x), std::int64_t(ijk.y), std::int64_t(ijk.z))],
      255);
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(0, 0, 0)], 0);
}

TEST(VoxelizerGrid, FilterRadiusIsInUnitsOfTheSmallestSpacing) {
  // Same sphere, spacing halved on one axis: the band (D strictly between 0
  // and 1) is 2R * 0.5 world units thick, so no fractional voxel is farther
  // than R * 0.5 (plus rounding) from the surface.
  Grid g;
  g.dims = {40, 20, 20};
  g.spacing = Vec3(0.5, 1.0, 1.0);
  const Object s = sphereObj(Vec3(10.2, 9.7, 10.1), 6.0);
  const Volume v = vox(g, {s}, Model::Distance, DType::Float32).volume;
  double widest = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const float d = v.as<float>()[g.linear(i, j, k)];
        if (d > 0 && d < 1)
          widest = std::max(widest, std::abs(s.shape->signedDistance(g.worldFromIndex(i, j, k))));
      }
  EXPECT_LE(widest, 1.5 + 1e-6);
  EXPECT_GT(widest, 1.2);
}

// --- Statistics: only the band is evaluated -------------------------------------

TEST(VoxelizerStats, BigSphereEvaluatesOnlyAThinBand) {
  const Grid g = cubeGrid(64);
  const Vec3 c(32.2, 31.7, 32.4);
  const double radius = 28.0, R = 3.0;
  const Object s = sphereObj(c, radius);
  const VoxelizeResult r = vox(g, {s}, Model::Distance, DType::UInt8);
  // A sphere's rows are cut to its support analytically (ObjectDensity::
  // rowSpans): the voxels evaluated are those within R of the surface (up to
  // the bounds' padding), those deeper inside are filled.
  constexpr double kPad = 1e-3;
  std::uint64_t nearSurface = 0, deep = 0, withinR = 0;
  for (std::int64_t k = 0; k < 64; ++k)
    for (std::int64_t j = 0; j < 64; ++j)
      for (std::int64_t i = 0; i < 64; ++i) {
        const double d = glm::length(g.worldFromIndex(i, j, k) - c) - radius;
        nearSurface += std::abs(d) <= R + kPad;
        deep += d < -R - kPad;
        withinR += std::abs(d) <= R - kPad;
      }
  const std::uint64_t total = 64ull * 64 * 64;
  EXPECT_LE(r.stats.bandVoxels, nearSurface);
  EXPECT_GE(r.stats.bandVoxels, withinR);  // every fractional voxel is evaluated
  EXPECT_GE(r.stats.interiorVoxels, deep);
  EXPECT_LE(r.stats.bandVoxels + r.stats.interiorVoxels, total);
  EXPECT_LT(r.stats.bandVoxels, total * 6 / 10) << "band " << r.stats.bandVoxels;
  EXPECT_GT(r.stats.interiorVoxels, total / 10);

  // A small sphere in the same grid: its band, and the few voxels deeper than
  // R (radius 4: within 1 of its centre).
  const Vec3 sc(20.5, 40.2, 33.3);
  const VoxelizeResult small = vox(g, {sphereObj(sc, 4.0)}, Model::Distance);
  std::uint64_t core = 0;
  for (std::int64_t k = 0; k < 64; ++k)
    for (std::int64_t j = 0; j < 64; ++j)
      for (std::int64_t i = 0; i < 64; ++i)
        core += glm::length(g.worldFromIndex(i, j, k) - sc) < 1.0 - kPad;
  EXPECT_LT(small.stats.bandVoxels, total / 50);
  EXPECT_EQ(small.stats.interiorVoxels, core);
  // A box has no row spans: its bricks are classified, the deep ones filled.
  const VoxelizeResult box = vox(g, {boxObj(Vec3(2, 3, 4), Vec3(40, 38, 36))}, Model::Distance);
  EXPECT_GT(box.stats.interiorVoxels, 20ull * 18 * 16);
  EXPECT_LT(box.stats.bandVoxels, total / 3);
}

// --- Metadata -------------------------------------------------------------------

TEST(VoxelizerMetadata, RecordsModelFilterAndPerObjectThresholds) {
  const Grid g = cubeGrid(24);
  Object sphere = sphereObj(Vec3(8, 8, 8), 5);
  sphere.name = "ball";
  const Object box = boxObj(Vec3(12, 12, 12), Vec3(20, 20, 20));
  const Object plate = leaf(
      "polygon",
      std::make_shared<Polygon>(std::vector<Vec3>{{4, 14, 12}, {10, 14, 12}, {7, 20, 12}}, 1.0));
  const VoxelizeResult r = vox(g, {sphere, box, plate}, Model::Paper, DType::UInt8);
  ASSERT_EQ(r.objects.size(), 3u);
  EXPECT_EQ(r.objects[0].name, "ball");
  EXPECT_EQ(r.objects[0].type, "sphere");
  EXPECT_EQ(r.objects[1].type, "box");
  // Paper model: a sphere's surface density is below 1/2 (Fig. 2), a solid's face 1/2.
  EXPECT_LT(r.objects[0].surfaceDensity, 0.5);
  EXPECT_GT(r.objects[0].surfaceDensity, 0.3);
  EXPECT_NEAR(r.objects[1].surfaceDensity, 0.5, 1e-6);
  // A thin plate's surface density is well below 1/2 (the slab table at its face).
  auto tables = tablesFor(FilterSpec{});
  EXPECT_NEAR(r.objects[2].surfaceDensity, (*tables->slab(1.0))(0.0), 1e-6);
  EXPECT_NEAR(r.objects[0].surfaceDensity, (*tables->sphere(5.0))(0.0), 1e-6);
  EXPECT_LT(r.objects[2].surfaceDensity, 0.45);

  const auto& md = r.volume.metadata();
  auto get = [&](const std::string& key) {
    auto it = md.find(key);
    return it == md.end() ? std::string("<missing>") : it->second;
  };
  EXPECT_EQ(get("volsample_model"), "paper");
  EXPECT_EQ(get("volsample_filter"), "bartlett");
  EXPECT_EQ(std::stod(get("volsample_filter_radius")), 3.0);
  EXPECT_EQ(get("volsample_objects"), "3");
  EXPECT_EQ(get("volsample_object0_type"), "sphere");
  EXPECT_EQ(get("volsample_object0_name"), "ball");
  EXPECT_EQ(get("volsample_object2_type"), "polygon");
  for (int o = 0; o < 3; ++o)
    EXPECT_NEAR(std::stod(get("volsample_object" + std::to_string(o) + "_threshold")),
                r.objects[o].surfaceDensity, 1e-8);

  // Other models: every surface is the 0.5 level; the filter is recorded.
  const VoxelizeResult d = vox(g, {sphere, box}, Model::Distance, DType::UInt8, 0,
                               FilterSpec{Kernel::Gaussian, 2.5, 0.9});
  EXPECT_EQ(d.volume.metadata().at("volsample_model"), "distance");
  EXPECT_EQ(d.volume.metadata().at("volsample_filter"), "gaussian");
  EXPECT_EQ(std::stod(d.volume.metadata().at("volsample_filter_radius")), 2.5);
  EXPECT_EQ(std::stod(d.volume.metadata().at("volsample_filter_sigma")), 0.9);
  for (const ObjectInfo& info : d.objects) EXPECT_EQ(info.surfaceDensity, 0.5);
  EXPECT_EQ(std::stod(d.volume.metadata().at("volsample_object0_threshold")), 0.5);
  const VoxelizeResult e =
      vox(g, {sphere}, Model::Exact, DType::UInt8, 0, FilterSpec{Kernel::Box, 2.0, 0.0});
  EXPECT_EQ(e.volume.metadata().at("volsample_model"), "exact");
  EXPECT_EQ(e.volume.metadata().at("volsample_filter"), "box");
  EXPECT_EQ(e.volume.metadata().count("volsample_filter_sigma"), 0u);
}

// --- Interior filling -------------------------------------------------------------

// Largest s (voxel units) at which the profile's stored value is full: the
// interior of a voxelized sphere is the ball shrunk by -s.
double fullDepth(const DensityTable& t, DType dtype, double lo, double hi) {
  auto full = [&](double s) {
    const float d = t(s);
    return dtype == DType::UInt8 ? quantizeU8(d) == 255 : d == 1.0f;
  };
  EXPECT_TRUE(full(lo));
  EXPECT_FALSE(full(hi));
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (full(mid) ? lo : hi) = mid;
  }
  return lo;
}

TEST(VoxelizerInterior, SphereInteriorIsThePointSampledShrunkBall) {
  const Grid g = cubeGrid(64);
  const Vec3 c(32.3, 31.6, 32.1);
  const double radius = 20.0, R = 3.0;
  const Object s = sphereObj(c, radius);
  auto tables = tablesFor(FilterSpec{});
  auto ballCount = [&](double rr) {  // point sampling of the ball of radius rr
    std::size_t n = 0;
    for (std::int64_t k = 0; k < 64; ++k)
      for (std::int64_t j = 0; j < 64; ++j)
        for (std::int64_t i = 0; i < 64; ++i) n += glm::length(g.worldFromIndex(i, j, k) - c) <= rr;
    return n;
  };
  const std::size_t shrunk = ballCount(radius - R);
  ASSERT_GT(shrunk, 20000u);
  for (Model m : {Model::Distance, Model::Paper, Model::Exact}) {
    for (DType t : {DType::UInt8, DType::Float32}) {
      SCOPED_TRACE(name(m) + " " + std::string(dtypeName(t)));
      const Volume v = vox(g, {s}, m, t).volume;
      std::size_t full = 0;
      for (std::size_t i = 0; i < count(v); ++i) full += stored(v, i) == fullValue(t);
      // The profile's own full depth: half-space for distance, the radius-20
      // sphere table (Eq. 1) for paper and exact.
      const DensityTable& profile =
          m == Model::Distance ? tables->halfSpace() : *tables->sphere(radius);
      const double s255 = fullDepth(profile, t, -R - 0.5, 0.0);
      const std::size_t lo = ballCount(radius + s255 - 1e-6), hi = ballCount(radius + s255 + 1e-6);
      EXPECT_GE(full, shrunk) << "every voxel deeper than R must be full";
      EXPECT_GE(full, lo);
      EXPECT_LE(full, hi);
      if (t == DType::Float32) {
        // In float32 the full region is the ball shrunk by R, to a hair.
        EXPECT_LE(full, ballCount(radius - R + 0.05));
      } else {
        EXPECT_LE(full, ballCount(radius - R + 0.6));
      }
    }
  }
  // Point model: the full region is the ball itself.
  const Volume p = vox(g, {s}, Model::Point, DType::UInt8).volume;
  std::size_t full = 0;
  for (std::size_t i = 0; i < count(p); ++i) full += p.as<std::uint8_t>()[i] == 255;
  EXPECT_EQ(full, ballCount(radius));
}

// --- Errors ------------------------------------------------------------------------

TEST(VoxelizerErrors, ThicknessZeroPlateNamesTheObject) {
  const Grid g = cubeGrid(16);
  const Object disk = leaf("disk", std::make_shared<Disk>(Vec3(8, 8, 8), Vec3(0, 0, 1), 5.0, 0.0));
  for (Model m : {Model::Paper, Model::Exact, Model::Point}) {
    try {
      vox(g, {sphereObj(Vec3(3, 3, 3), 2), disk}, m, DType::UInt8);
      ADD_FAILURE() << "no error for " << name(m);
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("thickness 0"), std::string::npos) << msg;
      EXPECT_NE(msg.find("objects[1]"), std::string::npos) << msg;
    }
  }
  const VoxelizeResult r = vox(g, {disk}, Model::Distance, DType::Float32);
  double peak = 0;
  for (std::size_t i = 0; i < count(r.volume); ++i) peak = std::max(peak, r.volume.density(i));
  EXPECT_NEAR(peak, 0.5, 1e-6);  // voxel centres lie on the plate at z = 8
}

// The provenance keys read back as they were written, and the voxelizer's
// header is toMetadata of what it did.
TEST(VoxelizerProvenance, MetadataRoundTrips) {
  Provenance p;
  p.model = Model::Paper;
  p.kernel = Kernel::Gaussian;
  p.radius = 2.5;
  p.sigma = 0.9;
  p.objectCount = 2;
  p.objects = {{"sphere", "ball", 0.41234567891}, {"mesh", "", 0.5}};
  p.region = IndexBox{{1, 2, 3}, {10, 20, 30}};
  const std::map<std::string, std::string> md = toMetadata(p);
  EXPECT_EQ(md.at("volsample_model"), "paper");
  EXPECT_EQ(md.at("volsample_filter"), "gaussian");
  EXPECT_EQ(md.at("volsample_filter_radius"), "2.5");
  EXPECT_EQ(md.at("volsample_filter_sigma"), "0.9");
  EXPECT_EQ(md.at("volsample_objects"), "2");
  EXPECT_EQ(md.at("volsample_object0_name"), "ball");
  EXPECT_EQ(md.count("volsample_object1_name"), 0u);  // empty names are not written
  EXPECT_EQ(md.at("volsample_object1_type"), "mesh");
  EXPECT_EQ(md.at("volsample_region"), "1 2 3 10 20 30");
  const Provenance back = fromMetadata(md);
  EXPECT_EQ(back.model, p.model);
  EXPECT_EQ(back.kernel, p.kernel);
  EXPECT_EQ(back.radius, p.radius);
  EXPECT_EQ(back.sigma, p.sigma);
  EXPECT_EQ(back.objectCount, p.objectCount);
  ASSERT_EQ(back.objects.size(), 2u);
  EXPECT_EQ(back.objects[0].type, "sphere");
  EXPECT_EQ(back.objects[0].name, "ball");
  EXPECT_NEAR(*back.objects[0].threshold, 0.41234567891, 1e-9);
  EXPECT_EQ(back.objects[1], p.objects[1]);
  ASSERT_TRUE(back.region);
  EXPECT_EQ(back.region->lo, p.region->lo);
  EXPECT_EQ(back.region->hi, p.region->hi);
  EXPECT_EQ(toMetadata(back), md);

  // Nothing set, nothing written; unknown keys are not provenance.
  EXPECT_TRUE(toMetadata(Provenance{}).empty());
  const Provenance none = fromMetadata({{"space", "left-posterior-superior"}});
  EXPECT_FALSE(none.model || none.kernel || none.radius || none.objectCount || none.region);
  EXPECT_TRUE(none.objects.empty());

  // What the voxelizer writes is toMetadata of its run.
  const Grid g = cubeGrid(16);
  VoxelizeOptions opt;
  opt.model = Model::Distance;
  opt.region = IndexBox{{0, 0, 0}, {8, 16, 16}};
  const VoxelizeResult r = voxelize(g, {sphereObj(Vec3(8, 8, 8), 5)}, opt);
  const Provenance made = fromMetadata(r.volume.metadata());
  EXPECT_EQ(made.model, Model::Distance);
  EXPECT_EQ(made.kernel, Kernel::Bartlett);
  EXPECT_EQ(made.objectCount, 1u);
  ASSERT_TRUE(made.region);
  EXPECT_EQ(made.region->hi[0], 8);
  EXPECT_EQ(toMetadata(made), r.volume.metadata());
}

TEST(VoxelizerProvenance, MalformedKeysAreNamed) {
  test::expectError([] { fromMetadata({{"volsample_model", "fuzzy"}}); }, {"fuzzy"});
  test::expectError(
      [] {
        fromMetadata({{"volsample_filter_radius", "wide"}});
      },
      {"volsample_filter_"});
  test::expectError([] { fromMetadata({{"volsample_objects", "-3"}}); }, {"volsample_objects"});
  test::expectError(
      [] {
        fromMetadata({{"volsample_object0_threshold", "1.5"}});
      },
      {"volsample_object0_threshold", "1.5"});
  test::expectError([] { fromMetadata({{"volsample_region", "1 2 3"}}); }, {"volsample_region"});
}

// Which pass writes an object is what its writer declares: a primitive and a
// CSG node (even of meshes) take the generic writer, batched in the tiled
// pass; a mesh its own narrow band, except under the exact model.
TEST(VoxelizerPasses, TheWritersDeclaredModePicksThePass) {
  const Grid g = cubeGrid(32);
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const Object sphere = sphereObj(Vec3(10, 10, 10), 5);
  const Object mesh =
      leaf("mesh", std::make_shared<MeshShape>(test::sphereMesh(Vec3(20, 20, 20), 6.0, 16, 8),
                                               MeshSolid::Solid, 0.0));
  const Object csg = csgObj(CsgOp::Union, {mesh, sphereObj(Vec3(22, 20, 20), 4)});
  for (Model model : kModels) {
    SCOPED_TRACE(name(model));
    std::vector<std::unique_ptr<ObjectDensity>> densities;
    std::vector<std::unique_ptr<ObjectWriter>> writers;
    for (const Object* o : {&sphere, &mesh, &csg}) {
      densities.push_back(std::make_unique<ObjectDensity>(*o, model, tables, 1.0));
      const WriterContext context{&g, g.box(), model, densities.back().get(), tables.get()};
      writers.push_back(makeObjectWriter(context));
      EXPECT_EQ(shapeWriter(context) != nullptr, o == &mesh && model != Model::Exact);
    }
    const WriteMode meshMode = model == Model::Exact ? WriteMode::Tiled : WriteMode::Own;
    EXPECT_EQ(writers[0]->mode(), WriteMode::Tiled);
    EXPECT_EQ(writers[1]->mode(), meshMode);
    EXPECT_EQ(writers[2]->mode(), WriteMode::Tiled);

    const PassPlan plan = planPasses(writers, model, /*perObject=*/false);
    const std::vector<std::size_t> tiled =
        model == Model::Exact ? std::vector<std::size_t>{0, 1, 2} : std::vector<std::size_t>{0, 2};
    EXPECT_EQ(plan.tiled, tiled);
    EXPECT_EQ(plan.inTiledPass, (std::vector<char>{1, model == Model::Exact, 1}));
    EXPECT_EQ(plan.exactUnion, model == Model::Exact);
    // Labels or fractions: every object through its own writer, but the
    // exact model's set union still needs the tiled pass for the main output.
    const PassPlan perObject = planPasses(writers, model, /*perObject=*/true);
    EXPECT_EQ(perObject.tiled, model == Model::Exact ? tiled : std::vector<std::size_t>{});
    // A lone generic object under exact has no union to integrate.
    writers.erase(writers.begin() + 2);
    if (model != Model::Exact) {
      writers.erase(writers.begin());
      EXPECT_TRUE(planPasses(writers, model, true).tiled.empty());
    }
  }
}

}  // namespace
}  // namespace vs
