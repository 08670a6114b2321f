// The reconstructions of render/reconstruction.h (issue 21): the cubic B-spline
// interpolates the voxels, the distance reconstruction recovers the signed
// distance of distance-model data, the tracer falls back to a density
// reconstruction without provenance, and the accuracy studies against the
// analytic sphere and cube.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/render/accuracy.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/reconstruction.h"
#include "volsample/render/render.h"
#include "volsample/render/render_settings.h"
#include "volsample/shapes/sphere.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

TEST(Reconstruction, NamesParseAndTheRenderKeyIsRead) {
  for (Reconstruction r : {Reconstruction::Trilinear, Reconstruction::Cubic,
                           Reconstruction::Distance, Reconstruction::Creases})
    EXPECT_EQ(parseReconstruction(reconstructionName(r)), r);
  EXPECT_THROW(parseReconstruction("quintic"), Error);
  EXPECT_EQ(
      parseRenderSettings(nlohmann::json::parse(R"({"reconstruction": "cubic"})")).reconstruction,
      Reconstruction::Cubic);
  EXPECT_EQ(parseRenderSettings(nullptr).reconstruction, Reconstruction::Distance);
  try {
    parseRenderSettings(nlohmann::json::parse(R"({"reconstruction": "spline"})"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("render.reconstruction"), std::string::npos) << e.what();
  }
}

TEST(Reconstruction, CubicInterpolatesEveryVoxelAndIsEmptyOutside) {
  Grid g;
  g.dims = {9, 7, 8};
  Volume v(g, DType::Float32);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < v.byteSize() / sizeof(float); ++i) v.as<float>()[i] = u(rng);
  const ReconstructedField f(v, Reconstruction::Cubic);
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(f.value(Vec3(i, j, k)), v.as<float>()[g.linear(i, j, k)], 2e-6);
  EXPECT_EQ(f.value(Vec3(-1.5, 3, 3)), 0.0);
  EXPECT_EQ(f.level(0.5), 0.5);
}

// A voxelized sphere (distance model) and its analytic signed distance.
struct SphereVolume {
  Vec3 c{15.37, 16.21, 15.74};
  double r = 9.3;
  Volume volume;
  explicit SphereVolume(DType dtype) {
    Grid g;
    g.dims = {32, 32, 32};
    Object o;
    o.type = "sphere";
    o.shape = std::make_shared<Sphere>(c, r);
    VoxelizeOptions vo;
    vo.dtype = dtype;
    volume = voxelize(g, {o}, vo).volume;
  }
  double sd(const Vec3& p) const { return glm::length(p - c) - r; }
};

TEST(Reconstruction, DistanceRecoversTheSignedDistanceOfTheDistanceModel) {
  const SphereVolume s(DType::Float32);
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const ReconstructedField f(s.volume, Reconstruction::Distance, &tables->halfSpace());
  EXPECT_NEAR(f.level(0.5), 0.0, 1e-9);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worstValue = 0.0, worstAngle = 0.0;
  for (int n = 0; n < 4000; ++n) {
    // Points within half a voxel of the surface (where hits are), anywhere in their cells.
    Vec3 d(u(rng), u(rng), u(rng));
    if (glm::length(d) < 1e-3) continue;
    const Vec3 p = s.c + glm::normalize(d) * (s.r + 0.5 * u(rng));
    worstValue = std::max(worstValue, std::abs(f.value(p) + s.sd(p)));
    const Vec3 n0 = glm::normalize(-f.gradient(p)), n1 = glm::normalize(p - s.c);
    worstAngle = std::max(worstAngle, std::acos(std::min(1.0, glm::dot(n0, n1))) * 180.0 / kPi);
    EXPECT_NEAR(f.density(p), tables->halfSpace()(s.sd(p)), 2e-3);
  }
  // Catmull-Rom of the exact distance: third order; a 9.3-voxel sphere bends it little.
  EXPECT_LT(worstValue, 2e-3);
  EXPECT_LT(worstAngle, 0.2);
}

TEST(Reconstruction, TracerFallsBackToTheCubicDensityWithoutAProfile) {
  const SphereVolume s(DType::UInt8);
  const VolumeSampler sampler(s.volume);
  const Sphere shape(s.c, s.r);
  DiscreteTracerOptions o;
  o.reconstruction = Reconstruction::Distance;
  const DiscreteTracer noProfile(sampler, {&shape}, {0.5}, o);
  EXPECT_EQ(noProfile.reconstruction(), Reconstruction::Cubic);
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  o.profile = &tables->halfSpace();
  const DiscreteTracer withProfile(sampler, {&shape}, {0.5}, o);
  EXPECT_EQ(withProfile.reconstruction(), Reconstruction::Distance);
  // Both hit the sphere where it is.
  TraceCounters c;
  const Ray ray{Vec3(0.3, 16.0, 15.9), glm::normalize(Vec3(1.0, 0.02, -0.01))};
  for (const DiscreteTracer* t : {&noProfile, &withProfile}) {
    const TraceResult r = t->trace(ray, 0.0, 100.0, false, false, c);
    ASSERT_TRUE(r.hit);
    EXPECT_LT(std::abs(s.sd(r.position)), 0.02);
  }
}

TEST(Reconstruction, DistanceProfileNeedsTheVolumesProvenance) {
  const SphereVolume s(DType::UInt8);
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  RenderInputs in;
  in.model = Model::Distance;
  EXPECT_EQ(distanceProfile(in, s.volume, *tables), &tables->halfSpace());
  Volume imported = s.volume;  // an imported file: no volsample_* keys
  imported.metadata().clear();
  EXPECT_EQ(distanceProfile(in, imported, *tables), nullptr);
  in.model = Model::Paper;
  EXPECT_EQ(distanceProfile(in, s.volume, *tables), nullptr);
}

// The issue's geometry, as `volsample accuracy` sets it: 96^3, r = 40 or a
// side of 40, centred off the lattice.
AccuracyOptions issueStudy(DType dtype) {
  AccuracyOptions o;
  o.dims = 96;
  o.radius = 40;
  o.cubeSide = 40;
  o.center = Vec3(48.0) + Vec3(-0.27, 0.41, -0.12);
  o.width = 128;
  o.dtype = dtype;
  o.reconstruction = Reconstruction::Distance;
  return o;
}

AccuracyOptions smallSphere(DType dtype, Reconstruction r) {
  AccuracyOptions o;
  o.dims = 48;
  o.radius = 18;
  o.center = Vec3(23.73, 24.41, 23.88);
  o.width = 64;
  o.dtype = dtype;
  o.reconstruction = r;
  o.normals = GradientMethod::BSpline;
  return o;
}

TEST(Accuracy, DistanceReconstructionMeetsTheFloat32Targets) {
  const AccuracyReport r = sphereAccuracy(smallSphere(DType::Float32, Reconstruction::Distance));
  EXPECT_GT(r.surface.count, 2000u);
  EXPECT_LT(r.surface.max, 0.005);  // issue 21's float32 targets
  EXPECT_LT(r.normal.max, 0.05);
  EXPECT_LE(r.falseHits + r.falseMisses, 4u);
}

TEST(Accuracy, DistanceReconstructionMeetsTheUint8HitTargetAndBeatsTrilinear) {
  const AccuracyReport d = sphereAccuracy(smallSphere(DType::UInt8, Reconstruction::Distance));
  const AccuracyReport t = sphereAccuracy(smallSphere(DType::UInt8, Reconstruction::Trilinear));
  EXPECT_LT(d.surface.max, 0.01);  // issue 21's uint8 hit target
  EXPECT_LT(d.surface.max, 0.6 * t.surface.max);
  EXPECT_LT(d.normal.max, t.normal.max);
}

TEST(Accuracy, DistanceReconstructionMeetsTheUint8NormalTarget) {
  // The robust plane fit over 5^3 voxels (robust_gradient.h) on the issue's
  // sphere (r = 40, oblique): under issue 21's 0.3°, with margin.
  const AccuracyReport d = sphereAccuracy(issueStudy(DType::UInt8));
  EXPECT_GT(d.normal.count, 8000u);
  EXPECT_LT(d.normal.max, 0.25);
  EXPECT_LT(d.surface.max, 0.01);
}

TEST(Accuracy, CreasesAreTracedWithinATenthOfAVoxel) {
  // Issue 21's cube (side 40, rotated about an oblique axis, oblique view),
  // traced with the crease model: hits, false hits and false misses within
  // 0.1 voxel of the true cube, for uint8 and float32, where the trilinear
  // field misses by 0.3-0.4.
  for (DType dtype : {DType::UInt8, DType::Float32}) {
    AccuracyOptions o = issueStudy(dtype);
    o.reconstruction = Reconstruction::Creases;
    const AccuracyReport d = cubeAccuracy(o);
    EXPECT_GT(d.edgeSurface.count, 1000u);
    EXPECT_LT(d.surface.max, 0.1) << dtypeName(dtype);
    EXPECT_LT(d.edgeSurface.max, 0.1) << dtypeName(dtype);
    EXPECT_LT(d.falseHits ? d.falseHitDistance.max : 0.0, 0.1) << dtypeName(dtype);
    EXPECT_LT(d.falseMisses ? d.falseMissDepth.max : 0.0, 0.1) << dtypeName(dtype);
    o.reconstruction = Reconstruction::Trilinear;
    const AccuracyReport t = cubeAccuracy(o);
    EXPECT_GT(t.falseMissDepth.max, 0.2) << dtypeName(dtype);  // what the creases cost before
  }
}

TEST(Accuracy, EdgesTheSkipGridCouldHideAreNotMissed) {
  // Near a convex edge the refined field (the crease envelope, Catmull-Rom's
  // overshoot) reaches past the voxels' own densities, so a brick whose
  // voxels all stay below the threshold may still hold a piece of the edge:
  // the march skips only bricks below the floor that proves otherwise,
  // whatever the brick size. Skipping the bricks below the threshold left,
  // at bricks of 4 and 2, the cube's false misses with creases 0.06 voxel
  // deep (0.012 here), and the cylinder's with distance 0.28 (0.21 here).
  for (int brick : {2, 4, 8}) {
    AccuracyOptions o = issueStudy(DType::Float32);
    o.width = 256;
    o.brickSize = brick;
    o.reconstruction = Reconstruction::Creases;
    const AccuracyReport c = cubeAccuracy(o);
    EXPECT_GT(c.edgeSurface.count, 4000u);
    EXPECT_LT(c.falseMisses ? c.falseMissDepth.max : 0.0, 0.03) << "brick " << brick;
    o.reconstruction = Reconstruction::Distance;
    const AccuracyReport d = cylinderAccuracy(o);
    EXPECT_GT(d.edgeSurface.count, 4000u);
    EXPECT_LT(d.falseMisses ? d.falseMissDepth.max : 0.0, 0.22) << "brick " << brick;
  }
}

TEST(Accuracy, ConcaveEdgesOfACsgCutAreTraced) {
  // The cube minus its octant facing the camera: three concave edges, a
  // concave corner, and three corners where a concave edge ends on a face
  // (a face against the other faces' envelope). Without that mixed form the
  // hits near those corners were 0.22-0.24 voxel off, and the p99 near the
  // edges 0.067; with it, all within issue 21's 0.1.
  for (DType dtype : {DType::UInt8, DType::Float32}) {
    AccuracyOptions o = issueStudy(dtype);
    o.width = 256;
    o.reconstruction = Reconstruction::Creases;
    const AccuracyReport c = notchAccuracy(o);
    EXPECT_GT(c.edgeSurface.count, 4000u);
    EXPECT_LT(c.surface.max, 0.1) << dtypeName(dtype);
    EXPECT_LT(c.edgeSurface.p99, 0.03) << dtypeName(dtype);
    EXPECT_EQ(c.falseHits, 0u) << dtypeName(dtype);
    EXPECT_LT(c.falseMisses ? c.falseMissDepth.max : 0.0, 0.1) << dtypeName(dtype);
    o.reconstruction = Reconstruction::Distance;
    const AccuracyReport d = notchAccuracy(o);
    EXPECT_GT(d.edgeSurface.p99, 0.1) << dtypeName(dtype);  // what the edges cost without creases
  }
}

TEST(Accuracy, CurvedCreasesAreTracedByQuadraticPatches) {
  // The cylinder study's rims (radius 20: a curved face meets a flat one).
  // The faces' tangent planes alone left float32 rims as the distance
  // reconstruction has them, 0.22 voxel off; with the faces' quadratic
  // patches the float32 rim is within a tenth, and uint8 halves its p99.
  AccuracyOptions o = issueStudy(DType::Float32);
  o.reconstruction = Reconstruction::Creases;
  const AccuracyReport c = cylinderAccuracy(o);
  o.reconstruction = Reconstruction::Distance;
  const AccuracyReport d = cylinderAccuracy(o);
  EXPECT_GT(c.edgeSurface.count, 1000u);
  EXPECT_LT(c.edgeSurface.max, 0.1);
  EXPECT_LT(c.falseHits ? c.falseHitDistance.max : 0.0, 0.1);
  EXPECT_LT(c.falseMisses ? c.falseMissDepth.max : 0.0, 0.1);
  EXPECT_GT(d.edgeSurface.max, 0.15);  // what the rims cost without creases
  o = issueStudy(DType::UInt8);
  o.reconstruction = Reconstruction::Creases;
  const AccuracyReport c8 = cylinderAccuracy(o);
  o.reconstruction = Reconstruction::Distance;
  const AccuracyReport d8 = cylinderAccuracy(o);
  EXPECT_LT(c8.edgeSurface.p99, 0.6 * d8.edgeSurface.p99);
  EXPECT_LT(c8.falseMissDepth.max, 0.6 * d8.falseMissDepth.max);
}

TEST(Accuracy, CubeStudyMeasuresEdgesAgainstTheExactBox) {
  AccuracyOptions o;
  o.dims = 40;
  o.cubeSide = 18;
  o.center = Vec3(19.73, 20.41, 19.88);
  o.width = 64;
  o.dtype = DType::Float32;
  o.reconstruction = Reconstruction::Trilinear;
  const AccuracyReport t = cubeAccuracy(o);
  o.reconstruction = Reconstruction::Distance;
  const AccuracyReport d = cubeAccuracy(o);
  EXPECT_GT(t.surface.count, 1000u);
  EXPECT_GT(t.edgeSurface.count, 100u);
  // Faces are traced exactly; the edges are where the error is.
  EXPECT_LT(d.surface.p99, t.surface.p99);
  EXPECT_LT(d.edgeSurface.max, t.edgeSurface.max);
  EXPECT_GT(d.edgeSurface.max, d.surface.mean);
  // Rounded convex edges: rays that graze them miss, never deeper than the paper's bound.
  EXPECT_GT(t.falseMisses, 0u);
  EXPECT_LT(t.falseMissDepth.max, 0.5);
}

}  // namespace
}  // namespace vs
