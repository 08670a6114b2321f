// The voxelizer: what ends up in the volume for every model, primitive and
// dtype (deep inside full, far outside empty, only the band evaluated), thread
// independence, union by maximum, CSG identities on densities, the value
// mapping, where each voxel is evaluated, statistics, metadata and interior
// filling.
#include "volsample/voxelize/voxelizer.h"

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
#include "voxelizer_support.h"

namespace vs {
namespace {

constexpr DType kDTypes[] = {DType::UInt8, DType::UInt16, DType::Float32};

using namespace voxelizer_test;

bool sameBytes(const Volume& a, const Volume& b) {
  return a.byteSize() == b.byteSize() && std::memcmp(a.data(), b.data(), a.byteSize()) == 0;
}

// One of each primitive (and CSG nodes), each large enough to have voxels
// deeper than the filter radius R = 3, in a 32^3 grid with unit spacing.
const char* kPrimitivesScene = R"({
  "grid": { "dims": [32, 32, 32] },
  "objects": [
    { "type": "sphere", "center": [16.2, 15.7, 16.1], "radius": 9 },
    { "type": "box", "min": [7, 7.5, 8], "max": [25, 24.5, 24] },
    { "type": "box", "center": [16, 16, 16], "size": [16, 14, 12], "rotate": [20, 30, 15] },
    { "type": "cylinder", "base": [16, 16, 5], "top": [16, 16, 27], "radius": 9 },
    { "type": "cylinder", "base": [6, 8, 7], "top": [26, 24, 25], "radius": 5 },
    { "type": "cone", "base": [16, 16, 4], "apex": [16, 16, 28], "radius": 11 },
    { "type": "torus", "center": [16, 16, 16], "axis": [0, 1, 1], "major": 9, "minor": 4.5 },
    { "type": "disk", "center": [16, 16, 16], "normal": [1, 2, 3], "radius": 12, "thickness": 8 },
    { "type": "polygon", "thickness": 8, "vertices": [[4, 4, 16], [28, 4, 16], [28, 14, 16],
                                                      [14, 14, 16], [14, 28, 16], [4, 28, 16]] },
    { "type": "segment", "a": [6, 10, 16], "b": [26, 22, 16], "radius": 5 },
    { "type": "polyline", "points": [[5, 5, 10], [16, 26, 16], [27, 5, 22]], "radius": 4.5 },
    { "type": "csg", "op": "difference", "children": [
      { "type": "box", "center": [16, 16, 16], "size": [20, 20, 20] },
      { "type": "sphere", "center": [25.3, 24.6, 25.2], "radius": 10 } ] },
    { "type": "csg", "op": "intersection", "children": [
      { "type": "sphere", "center": [16, 16, 16], "radius": 12 },
      { "type": "box", "center": [16, 16, 16], "size": [18, 18, 18] } ] },
    { "type": "csg", "op": "union", "children": [
      { "type": "sphere", "center": [11, 16, 16], "radius": 7 },
      { "type": "csg", "op": "difference", "children": [
        { "type": "cylinder", "base": [16, 16, 6], "top": [16, 16, 26], "radius": 8 },
        { "type": "sphere", "center": [22.2, 15.9, 16.3], "radius": 4 } ] } ] }
  ]
})";

const Scene& primitives() {
  static const Scene scene = parseScene(kPrimitivesScene, "primitives");
  return scene;
}

std::string label(const Object& o, std::size_t i) {
  std::string s = "objects[" + std::to_string(i) + "] " + o.type;
  if (o.isCsg())
    s += o.op() == CsgOp::Union ? " union"
                                : (o.op() == CsgOp::Difference ? " difference" : " intersection");
  return s;
}

// The exact model integrates Eq. 1 numerically near edges and curved
// surfaces (~0.1 ms per voxel): it voxelizes these primitives only (float32,
// and uint8 for the first two); elsewhere its deep and far voxels are checked
// through ObjectDensity::at.
bool exactVoxelized(std::size_t object, DType dtype) {
  const bool cheap = object == 0 || object == 1 || object == 3 || object == 9 || object == 11;
  return dtype == DType::Float32 ? cheap : (dtype == DType::UInt8 && object <= 1);
}

// Voxelizations of each primitive alone, cached across tests.
const Volume* primitiveVolume(std::size_t object, Model model, DType dtype) {
  static std::map<std::tuple<std::size_t, Model, DType>, std::unique_ptr<Volume>> cache;
  if (model == Model::Exact && !exactVoxelized(object, dtype)) return nullptr;
  auto key = std::make_tuple(object, model, dtype);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second.get();
  const Scene& s = primitives();
  auto r = vox(s.grid, {s.objects[object]}, model, dtype);
  auto v = std::make_unique<Volume>(std::move(r.volume));
  return cache.emplace(key, std::move(v)).first->second.get();
}

// Signed distance (a bound with the true sign for CSG) at every voxel centre.
std::vector<double> voxelDistances(const Grid& g, const Shape& shape) {
  std::vector<double> sd(static_cast<std::size_t>(g.voxelCount()));
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        sd[g.linear(i, j, k)] = shape.signedDistance(g.worldFromIndex(i, j, k));
  return sd;
}

// --- Deep inside, far outside, band only -------------------------------------

TEST(VoxelizerPrimitives, DeepInsideFullFarOutsideZeroForEveryModelAndDtype) {
  const Scene& s = primitives();
  const Grid& g = s.grid;
  const double R = 3.0 * g.voxelUnit();
  ASSERT_EQ(s.objects.size(), 14u);
  for (std::size_t o = 0; o < s.objects.size(); ++o) {
    const std::vector<double> sd = voxelDistances(g, *s.objects[o].shape);
    for (Model m : kModels) {
      // The point model's support is the surface itself.
      const double reach = m == Model::Point ? 1e-9 : R + 1e-6;
      for (DType t : kDTypes) {
        const Volume* v = primitiveVolume(o, m, t);
        if (!v) continue;
        SCOPED_TRACE(label(s.objects[o], o) + " model " + name(m) + " dtype " +
                     std::string(dtypeName(t)));
        ASSERT_EQ(v->dtype(), t);
        const double farTolerance = 0.0;
        std::size_t deep = 0, far = 0, badDeep = 0, badFar = 0;
        for (std::size_t idx = 0; idx < sd.size(); ++idx) {
          const double val = stored(*v, idx);
          if (sd[idx] < -reach) {
            ++deep;
            if (val != fullValue(t)) ++badDeep;
          } else if (sd[idx] > reach) {
            ++far;
            if (!(val >= 0.0 && val <= farTolerance)) ++badFar;
          }
        }
        EXPECT_GT(deep, 20u);  // the test is not vacuous
        EXPECT_GT(far, 1000u);
        EXPECT_EQ(badDeep, 0u) << "voxels deeper than R that are not exactly full";
        EXPECT_EQ(badFar, 0u) << "voxels farther than R outside that are not 0";
      }
    }
  }
}

TEST(VoxelizerPrimitives, ExactModelDeepAndFarVoxelsOfEveryPrimitive) {
  // The primitives the exact model does not voxelize above: every voxel
  // centre farther than R from the surface, through the model itself.
  const Scene& s = primitives();
  const Grid& g = s.grid;
  auto tables = tablesFor(FilterSpec{});
  for (std::size_t o = 0; o < s.objects.size(); ++o) {
    if (exactVoxelized(o, DType::Float32)) continue;
    SCOPED_TRACE(label(s.objects[o], o));
    const ObjectDensity density(s.objects[o], Model::Exact, tables, g.voxelUnit());
    const std::vector<double> sd = voxelDistances(g, *s.objects[o].shape);
    std::size_t deep = 0, badDeep = 0, far = 0, badFar = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const double d = sd[g.linear(i, j, k)];
          if (std::abs(d) <= 3.0 + 1e-6) continue;
          const double v = density.at(g.worldFromIndex(i, j, k));
          if (d < 0) {
            ++deep;
            badDeep += v != 1.0;
          } else if (d < 8.0) {  // far, but still within reach of a band brick
            ++far;
            badFar += v != 0.0;
          }
        }
    EXPECT_GT(deep, 20u);
    EXPECT_GT(far, 1000u);
    EXPECT_EQ(badDeep, 0u);
    EXPECT_EQ(badFar, 0u);
  }
}

TEST(VoxelizerPrimitives, ValuesStayInUnitRangeAndBandIsFractional) {
  const Scene& s = primitives();
  for (std::size_t o = 0; o < s.objects.size(); ++o) {
    for (Model m : kModels) {
      const Volume* v = primitiveVolume(o, m, DType::Float32);
      if (!v) continue;
      SCOPED_TRACE(label(s.objects[o], o) + " model " + name(m));
      const float* p = v->as<float>();
      std::size_t bad = 0, fractional = 0, ones = 0;
      for (std::size_t i = 0; i < count(*v); ++i) {
        if (!(p[i] >= 0.0f && p[i] <= 1.0f)) ++bad;  // also catches NaN
        if (p[i] > 0.0f && p[i] < 1.0f) ++fractional;
        if (p[i] == 1.0f) ++ones;
      }
      EXPECT_EQ(bad, 0u);
      EXPECT_GT(ones, 0u);
      if (m == Model::Point) {
        EXPECT_EQ(fractional, 0u);
      } else {
        EXPECT_GT(fractional, 500u);  // a real transition band, not a point-sampled step
      }
    }
  }
}

// Whether `q` is round(scale * d) (spec value mapping), exactly.
bool roundsTo(double q, float d, double scale) {
  return q == double(std::lround(scale * double(d)));
}

TEST(VoxelizerPrimitives, DtypeMappingIsRoundOfScaledDensity) {
  const Scene& s = primitives();
  for (std::size_t o = 0; o < s.objects.size(); ++o) {
    for (Model m : kModels) {
      const Volume* f = primitiveVolume(o, m, DType::Float32);
      const Volume* u8 = primitiveVolume(o, m, DType::UInt8);
      const Volume* u16 = primitiveVolume(o, m, DType::UInt16);
      if (!f) continue;
      SCOPED_TRACE(label(s.objects[o], o) + " model " + name(m));
      std::size_t bad8 = 0, bad16 = 0, exact8 = 0, exact16 = 0;
      const float* d = f->as<float>();
      for (std::size_t i = 0; i < count(*f); ++i) {
        if (u8) {
          const double q = u8->as<std::uint8_t>()[i];
          bad8 += !roundsTo(q, d[i], 255.0);
          exact8 += q == double(std::lround(255.0 * d[i]));
        }
        if (u16) {
          const double q = u16->as<std::uint16_t>()[i];
          bad16 += !roundsTo(q, d[i], 65535.0);
          exact16 += q == double(std::lround(65535.0 * d[i]));
        }
      }
      EXPECT_EQ(bad8, 0u) << "uint8 != round(255 D)";
      EXPECT_EQ(bad16, 0u) << "uint16 != round(65535 D)";
      if (u8) {
        EXPECT_GE(double(exact8), 0.999 * double(count(*f)));
      }
      if (u16) {
        EXPECT_GE(double(exact16), 0.99 * double(count(*f)));
      }
    }
  }
}

TEST(VoxelizerPrimitives, QuantizationRoundsNearTiesCorrectly) {
  // BUG (include/volsample/core/volume.h, quantizeU8 / quantizeU16): `d * 255.f +
  // 0.5f` is evaluated in float, so values just below a half-integer round up.
  EXPECT_EQ(quantizeU8(0.809803903f), 206);     // 255 D = 206.4999953; got 207
  EXPECT_EQ(quantizeU8(0.93921566f), 239);      // 255 D = 239.4999933; got 240
  EXPECT_EQ(quantizeU16(0.91077286f), 59687);   // 65535 D = 59687.49938; got 59688
  EXPECT_EQ(quantizeU16(0.551087201f), 36115);  // 65535 D = 36115.49969; got 36116
}

TEST(VoxelizerPrimitives, PointModelIsContainsAtEveryVoxelCentre) {
  const Scene& s = primitives();
  const Grid& g = s.grid;
  for (std::size_t o = 0; o < s.objects.size(); ++o) {
    SCOPED_TRACE(label(s.objects[o], o));
    const Shape& shape = *s.objects[o].shape;
    const Volume& v = *primitiveVolume(o, Model::Point, DType::UInt8);
    std::size_t mismatches = 0, inside = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const bool in = shape.contains(g.worldFromIndex(i, j, k));
          inside += in;
          const std::uint8_t val = v.as<std::uint8_t>()[g.linear(i, j, k)];
          if (val != (in ? 255 : 0)) ++mismatches;
        }
    EXPECT_GT(inside, 100u);
    EXPECT_EQ(mismatches, 0u);
  }
}

TEST(VoxelizerPrimitives, PointModelCsgDifferenceAgreesWithContainsOnTheCut) {
  // BUG (src/models/density_model.cpp, Node::row, CsgOp::Difference): point sampling
  // combines the children as min(a, 1 - b) with b = 1 on the subtracted
  // child's surface (sd <= 0), so voxel centres exactly on the cut become 0,
  // while CsgShape::contains (max(sdA, -sdB) <= 0) says they are inside.
  const Grid g = cubeGrid(32);
  const Object d =
      csgObj(CsgOp::Difference, {boxObj(Vec3(6), Vec3(26)), sphereObj(Vec3(25, 25, 25), 10)});
  const Vec3 p = g.worldFromIndex(25, 25, 15);  // 10 from the sphere's centre, inside the box
  ASSERT_TRUE(d.shape->contains(p));
  const Volume v = vox(g, {d}, Model::Point, DType::UInt8).volume;
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(25, 25, 15)], 255);  // got 0
}

TEST(VoxelizerPrimitives, PaperModelIsExactlyZeroFartherThanRFromEdges) {
  // BUG (src/eq1_tables.cpp, Eq1Tables::entity, `numeric`): the numerically
  // integrated edge and corner tables end at d = R with a small non-zero value
  // (1.4e-8 for the 90-degree edge, 3.7e-8 for the box corner; times 2 and 4
  // after the paper normalization), and the table returns its last value for
  // every d > R, so float32 voxels far outside edged solids are not 0.
  const Grid g = cubeGrid(32);
  const Object box = boxObj(Vec3(7, 7.5, 8), Vec3(25, 24.5, 24));
  auto tables = tablesFor(FilterSpec{});
  const ObjectDensity density(box, Model::Paper, tables, 1.0);
  EXPECT_EQ(density.at(Vec3(29, 29, 29)), 0.0);    // 6.6 from the corner; got 1.47e-7
  EXPECT_EQ(density.at(Vec3(28.5, 28, 16)), 0.0);  // 4.9 from an edge; got 2.8e-8
  const Volume v = vox(g, {box}, Model::Paper, DType::Float32).volume;
  const std::vector<double> sd = voxelDistances(g, *box.shape);
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < sd.size(); ++i) nonzero += sd[i] > 3.0 && v.as<float>()[i] != 0.0f;
  EXPECT_EQ(nonzero, 0u);  // got 1549
}

TEST(VoxelizerPrimitives, PointModelCountsVoxelCentresOnTheSurfaceAsInside) {
  // Box faces on integer planes put voxel centres exactly on the surface
  // (sdf == 0, contains() is true): point sampling must agree with contains().
  const Grid g = cubeGrid(16);
  const Object box = boxObj(Vec3(3, 4, 5), Vec3(11, 12, 13));
  const Volume v = vox(g, {box}, Model::Point, DType::UInt8).volume;
  std::size_t full = 0;
  for (std::size_t i = 0; i < count(v); ++i) full += v.as<std::uint8_t>()[i] == 255;
  EXPECT_EQ(full, 9u * 9u * 9u);
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(3, 4, 5)], 255);
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(11, 12, 13)], 255);
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(2, 4, 5)], 0);
  EXPECT_EQ(v.as<std::uint8_t>()[g.linear(12, 12, 13)], 0);
}

// --- Threads ------------------------------------------------------------------

TEST(VoxelizerThreads, OneAndTwoThreadsAreBitIdentical) {
  // Several overlapping objects and a CSG node; the exact model gets a smaller
  // copy (it integrates every band voxel near edges and the CSG cut).
  const Scene big = parseScene(R"({
    "grid": { "dims": [40, 36, 34], "origin": [-1.3, 0.4, 0.25], "spacing": [1, 1, 1.1] },
    "objects": [
      { "type": "sphere", "center": [14, 15, 16], "radius": 8 },
      { "type": "box", "min": [12, 10, 9], "max": [26, 22, 20], "rotate": [10, 0, 25] },
      { "type": "cylinder", "base": [8, 25, 4], "top": [30, 25, 30], "radius": 4 },
      { "type": "torus", "center": [22, 18, 18], "axis": [1, 0, 1], "major": 8, "minor": 2.5 },
      { "type": "csg", "op": "difference", "children": [
        { "type": "box", "center": [20, 16, 16], "size": [14, 14, 14] },
        { "type": "sphere", "center": [26, 22, 22], "radius": 7 } ] }
    ]
  })",
                               "threads");
  const Scene small = parseScene(R"({
    "grid": { "dims": [20, 18, 17], "origin": [0.3, -0.2, 0.1] },
    "objects": [
      { "type": "sphere", "center": [8, 8, 8], "radius": 4.5 },
      { "type": "box", "min": [9, 6, 5], "max": [14, 12, 11] },
      { "type": "csg", "op": "difference", "children": [
        { "type": "sphere", "center": [10, 10, 10], "radius": 5 },
        { "type": "sphere", "center": [13.5, 12.5, 12], "radius": 3 } ] }
    ]
  })",
                                 "threads-small");
  for (Model m : kModels) {
    const Scene& s = m == Model::Exact ? small : big;
    for (DType t : {DType::UInt8, DType::Float32}) {
      if (m == Model::Exact && t == DType::UInt8) continue;
      SCOPED_TRACE(name(m) + " " + std::string(dtypeName(t)));
      const VoxelizeResult one = vox(s.grid, s.objects, m, t, 1);
      const VoxelizeResult two = vox(s.grid, s.objects, m, t, 2);
      EXPECT_TRUE(sameBytes(one.volume, two.volume));
      EXPECT_EQ(one.stats.bandVoxels, two.stats.bandVoxels);
      EXPECT_EQ(one.stats.interiorVoxels, two.stats.interiorVoxels);
      EXPECT_EQ(one.volume.metadata(), two.volume.metadata());
      // And the volume is not trivially empty.
      double sum = 0;
      for (std::size_t i = 0; i < count(one.volume); ++i) sum += one.volume.density(i);
      EXPECT_GT(sum, 500.0);
    }
  }
}

TEST(VoxelizerThreads, NegativeThreadCountIsRejected) {
  const Grid g = cubeGrid(8);
  EXPECT_THROW(vox(g, {sphereObj(Vec3(4), 2)}, Model::Distance, DType::UInt8, -1), Error);
}

// --- Union by maximum ---------------------------------------------------------

TEST(VoxelizerUnion, OverlappingObjectsGiveVoxelwiseMaximum) {
  const Grid g = cubeGrid(32);
  const Object a = sphereObj(Vec3(12.3, 15.1, 16.2), 7.5);
  const Object b = sphereObj(Vec3(19.1, 16.4, 15.7), 6.2);
  const Object c = boxObj(Vec3(14, 6, 6), Vec3(24, 14, 27));
  for (Model m : kModels) {
    for (DType t : {DType::UInt8, DType::Float32}) {
      SCOPED_TRACE(name(m) + " " + std::string(dtypeName(t)));
      const Volume va = vox(g, {a}, m, t).volume, vb = vox(g, {b}, m, t).volume;
      const Volume ab = vox(g, {a, b}, m, t).volume, ba = vox(g, {b, a}, m, t).volume;
      std::size_t bad = 0, overlap = 0;
      for (std::size_t i = 0; i < count(ab); ++i) {
        const double want = std::max(stored(va, i), stored(vb, i));
        if (stored(ab, i) != want) ++bad;
        if (stored(va, i) > 0 && stored(vb, i) > 0) ++overlap;
      }
      EXPECT_GT(overlap, 100u);
      // The exact model integrates Eq. 1 of the set union where the filter
      // sees both (many_objects_test.cpp); the others keep the maximum.
      if (m != Model::Exact) {
        EXPECT_EQ(bad, 0u);
      }
      EXPECT_TRUE(sameBytes(ab, ba)) << "scene order must not matter";
      if (m == Model::Exact) continue;  // the box's edges integrate numerically
      const Volume vc = vox(g, {c}, m, t).volume;
      const Volume abc = vox(g, {a, c, b}, m, t).volume;
      bad = 0;
      for (std::size_t i = 0; i < count(abc); ++i)
        if (stored(abc, i) != std::max({stored(va, i), stored(vb, i), stored(vc, i)})) ++bad;
      EXPECT_EQ(bad, 0u);
    }
  }
}

// --- CSG identities on densities ----------------------------------------------

// A: a cylinder (caps, side and rims); Big contains A dilated by more than R;
// Far lies outside the grid's reach.
struct CsgFixture {
  Grid g = cubeGrid(32);
  Object a = leaf("cylinder",
                  std::make_shared<Cylinder>(Vec3(15.3, 16.2, 9.4), Vec3(16.1, 15.8, 22.7), 6.3));
  Object s = sphereObj(Vec3(19.4, 14.2, 17.3), 5.5);
  Object big = boxObj(Vec3(1, 1, 1), Vec3(31, 31, 31));
  Object far = sphereObj(Vec3(120, 110, 100), 6);
};

TEST(VoxelizerCsg, IdentitiesHoldVoxelByVoxel) {
  const CsgFixture f;
  for (Model m : {Model::Paper, Model::Distance, Model::Point}) {
    for (DType t : {DType::UInt8, DType::Float32}) {
      SCOPED_TRACE(name(m) + " " + std::string(dtypeName(t)));
      const Volume va = vox(f.g, {f.a}, m, t).volume;
      auto same = [&](const Object& o) { return sameBytes(vox(f.g, {o}, m, t).volume, va); };
      EXPECT_TRUE(same(csgObj(CsgOp::Union, {f.a, f.a}))) << "union(A, A) = A";
      EXPECT_TRUE(same(csgObj(CsgOp::Intersection, {f.a, f.a}))) << "intersection(A, A) = A";
      EXPECT_TRUE(same(csgObj(CsgOp::Difference, {f.a, f.far}))) << "difference(A, far) = A";
      EXPECT_TRUE(same(csgObj(CsgOp::Intersection, {f.a, f.big}))) << "A ∩ (B ⊇ A) = A";
      EXPECT_TRUE(same(csgObj(CsgOp::Intersection, {f.big, f.a}))) << "(B ⊇ A) ∩ A = A";
      EXPECT_TRUE(same(csgObj(CsgOp::Union, {f.a}))) << "union of one child";
      const Volume empty = vox(f.g, {csgObj(CsgOp::Difference, {f.a, f.big})}, m, t).volume;
      std::size_t nonzero = 0;
      for (std::size_t i = 0; i < count(empty); ++i) nonzero += stored(empty, i) != 0.0;
      EXPECT_EQ(nonzero, 0u) << "A - (B ⊇ A) = 0";
    }
  }
}

TEST(VoxelizerCsg, UnionAndIntersectionAreCommutative) {
  // Children with the same threshold under every model: cylinder and box
  // (both 0.5 in the paper model, whose CSG nodes take the first leaf's
  // threshold), and two spheres of equal radius.
  const CsgFixture f;
  const Object box = boxObj(Vec3(12.5, 8.2, 13.1), Vec3(25.4, 21.3, 19.7));
  const Object s2 = sphereObj(Vec3(13.1, 17.5, 15.2), 5.5);
  for (Model m : {Model::Paper, Model::Distance, Model::Point}) {
    for (CsgOp op : {CsgOp::Union, CsgOp::Intersection}) {
      SCOPED_TRACE(name(m) + (op == CsgOp::Union ? " union" : " intersection"));
      for (const auto& [x, y] : {std::pair{f.a, box}, std::pair{f.s, s2}}) {
        const Volume xy = vox(f.g, {csgObj(op, {x, y})}, m, DType::Float32).volume;
        const Volume yx = vox(f.g, {csgObj(op, {y, x})}, m, DType::Float32).volume;
        EXPECT_TRUE(sameBytes(xy, yx));
        double sum = 0;
        for (std::size_t i = 0; i < count(xy); ++i) sum += xy.density(i);
        EXPECT_GT(sum, 50.0);
      }
    }
  }
}

TEST(VoxelizerCsg, ExactModelIdentitiesAtSampledPoints) {
  // The exact model integrates Eq. 1 over the combined set; compare densities
  // at points around A's surface (voxelizing would integrate every band voxel).
  const CsgFixture f;
  auto tables = tablesFor(FilterSpec{});
  const ObjectDensity da(f.a, Model::Exact, tables, 1.0);
  const Object uAA = csgObj(CsgOp::Union, {f.a, f.a});
  const Object iAA = csgObj(CsgOp::Intersection, {f.a, f.a});
  const Object dAfar = csgObj(CsgOp::Difference, {f.a, f.far});
  const Object iAbig = csgObj(CsgOp::Intersection, {f.a, f.big});
  const Object dAbig = csgObj(CsgOp::Difference, {f.a, f.big});
  const Object uAS = csgObj(CsgOp::Union, {f.a, f.s}), uSA = csgObj(CsgOp::Union, {f.s, f.a});
  const Object iAS = csgObj(CsgOp::Intersection, {f.a, f.s});
  const Object iSA = csgObj(CsgOp::Intersection, {f.s, f.a});
  const ObjectDensity duAA(uAA, Model::Exact, tables, 1.0), diAA(iAA, Model::Exact, tables, 1.0);
  const ObjectDensity ddAfar(dAfar, Model::Exact, tables, 1.0);
  const ObjectDensity diAbig(iAbig, Model::Exact, tables, 1.0);
  const ObjectDensity ddAbig(dAbig, Model::Exact, tables, 1.0);
  const ObjectDensity duAS(uAS, Model::Exact, tables, 1.0), duSA(uSA, Model::Exact, tables, 1.0);
  const ObjectDensity diAS(iAS, Model::Exact, tables, 1.0), diSA(iSA, Model::Exact, tables, 1.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(6.0, 26.0);
  int tested = 0;
  double worstSelf = 0;
  while (tested < 60) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double d = f.a.shape->signedDistance(p);
    if (std::abs(d) > 3.5 && tested % 3 != 0) continue;  // mostly the band
    ++tested;
    SCOPED_TRACE(testing::Message() << "p = " << p.x << ", " << p.y << ", " << p.z);
    const double ref = da.at(p);
    worstSelf = std::max({worstSelf, std::abs(duAA.at(p) - ref), std::abs(diAA.at(p) - ref)});
    EXPECT_NEAR(duAA.at(p), ref, 2e-3);
    EXPECT_NEAR(diAA.at(p), ref, 2e-3);
    EXPECT_NEAR(ddAfar.at(p), ref, 1e-6);
    EXPECT_NEAR(diAbig.at(p), ref, 1e-6);
    EXPECT_EQ(ddAbig.at(p), 0.0);
    EXPECT_NEAR(duAS.at(p), duSA.at(p), 1e-6);
    EXPECT_NEAR(diAS.at(p), diSA.at(p), 1e-6);
    EXPECT_GE(duAS.at(p), ref - 2e-3);  // union contains A
    EXPECT_LE(diAS.at(p), ref + 2e-3);  // intersection is inside A
  }
  RecordProperty("worst_exact_self_union_error", std::to_string(worstSelf));
}

}  // namespace
}  // namespace vs
