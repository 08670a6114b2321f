// The `cell` filter's exact polyhedral path end to end (CellWriter over
// PolyhedronCells, docs/PARTIAL_VOLUMES.md): boxes, transformed boxes and
// closed meshes through the voxelizer, on anisotropic, oriented and
// reflecting grids, against closed forms and the solids' volumes. These need
// the polyhedral integrator (src/voxelize/cell_polyhedron.cpp) and the
// Shape::boundaryTriangles overrides; the quadrature paths are tested in
// tests/cell_filter_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "test_meshes.h"
#include "test_support.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"
#include "voxelizer_support.h"

namespace vs {
namespace {

VoxelizeOptions cellOptions() {
  VoxelizeOptions o;
  o.filter.kernel = Kernel::Cell;
  o.dtype = DType::Float32;
  return o;
}

Object meshObj(TriangleMesh m) {
  Object o;
  o.type = "mesh";
  o.shape = std::make_shared<MeshShape>(std::move(m), MeshSolid::Auto, 1.0);
  return o;
}

// The volume a closed, outward triangle mesh bounds (divergence theorem).
double meshVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(m.vertices[t[0]], glm::cross(m.vertices[t[1]], m.vertices[t[2]])) / 6.0;
  return v;
}

double overlap1(double lo, double hi, double c) {
  return std::max(0.0, std::min(hi, c + 0.5) - std::max(lo, c - 0.5));
}

// An axis-aligned box offset by fractions of a cell: each voxel is the
// product of three 1D overlaps, exactly (within 1e-9), through Box and
// through its mesh.
TEST(CellPolyhedral, AxisAlignedBoxIsTheProductOfOverlaps) {
  const Grid g = voxelizer_test::cubeGrid(16);
  const Vec3 lo(2.37, 3.81, 4.05), hi(11.62, 9.13, 12.5);
  for (const Object& o : {voxelizer_test::boxObj(lo, hi), meshObj(test::boxMesh(lo, hi))}) {
    SCOPED_TRACE(o.type);
    const VoxelizeResult r = voxelize(g, {o}, cellOptions());
    for (std::int64_t k = 0; k < 16; ++k)
      for (std::int64_t j = 0; j < 16; ++j)
        for (std::int64_t i = 0; i < 16; ++i) {
          const double want = overlap1(lo.x, hi.x, double(i)) * overlap1(lo.y, hi.y, double(j)) *
                              overlap1(lo.z, hi.z, double(k));
          ASSERT_NEAR(r.volume.as<float>()[g.linear(i, j, k)], want, 1e-9 + 6e-8)
              << i << " " << j << " " << k;
        }
  }
}

// Conservation: Σ D |cell| equals the mesh's volume within 1e-12 relative,
// on an anisotropic, oriented and reflecting grid (the writer maps the
// triangles by the inverse affine and keeps them outward).
TEST(CellPolyhedral, ClosedMeshesAreConservedOnEveryGrid) {
  const TriangleMesh sphere = test::sphereMesh(Vec3(9.1, 8.7, 9.4), 6.2, 24, 13);
  const TriangleMesh box = test::boxMesh(Vec3(3.3, 2.9, 4.1), Vec3(13.7, 12.2, 10.9));
  Grid aniso;
  aniso.dims = {22, 26, 17};
  aniso.spacing = Vec3(0.9, 0.75, 1.2);
  Grid oriented = aniso;
  oriented.origin = Vec3(9.0, -2.0, 3.0);
  oriented.directions = rotationFromAxisAngle(Vec3(1, 1, 2), 28.0);
  Grid reflecting = oriented;
  reflecting.directions[1] = -reflecting.directions[1];
  reflecting.origin = Vec3(-1.0, 17.0, 2.0);
  for (const TriangleMesh* m : {&sphere, &box})
    for (const Grid* g : {&aniso, &oriented, &reflecting}) {
      VoxelizeOptions o = cellOptions();
      // The whole mesh inside the grid: the grid's centre on the mesh's.
      Grid fit = *g;
      Aabb bounds;
      for (const Vec3& v : m->vertices) bounds.expand(v);
      const Vec3 half = 0.5 * fit.spacing *
                        (Vec3(double(fit.dims[0]), double(fit.dims[1]), double(fit.dims[2])) - 1.0);
      fit.origin = 0.5 * (bounds.lo + bounds.hi) - fit.directions * half;
      const VoxelizeResult r = voxelize(fit, {meshObj(*m)}, o);
      double sum = 0.0;
      for (std::int64_t v = 0; v < fit.voxelCount(); ++v) sum += r.volume.as<float>()[v];
      const double cell = fit.spacing.x * fit.spacing.y * fit.spacing.z;
      // (float32 storage: the sum of the stored values, within their rounding.)
      EXPECT_NEAR(sum * cell, meshVolume(*m), 1e-12 * meshVolume(*m) + 6e-8 * cell * 2000.0);
    }
}

// Translating the mesh and the grid together by whole cells changes no voxel.
TEST(CellPolyhedral, TranslatingMeshAndGridTogetherChangesNothing) {
  const TriangleMesh m = test::sphereMesh(Vec3(8.3, 7.9, 8.1), 5.4, 20, 11);
  Grid g = voxelizer_test::cubeGrid(17);
  g.spacing = Vec3(1.0, 0.8, 1.25);
  const VoxelizeResult a = voxelize(g, {meshObj(m)}, cellOptions());
  TriangleMesh moved = m;
  const Vec3 shift = Vec3(3.0, -2.0, 5.0) * g.spacing;
  for (Vec3& v : moved.vertices) v += shift;
  Grid gm = g;
  gm.origin += shift;
  const VoxelizeResult b = voxelize(gm, {meshObj(moved)}, cellOptions());
  ASSERT_EQ(a.volume.byteSize(), b.volume.byteSize());
  for (std::int64_t v = 0; v < g.voxelCount(); ++v)
    ASSERT_NEAR(a.volume.as<float>()[v], b.volume.as<float>()[v], 1e-9);
}

// Region and threads: the polyhedral writer's blocks give the same bits.
TEST(CellPolyhedral, RegionsAndThreadsAreBitIdentical) {
  const Grid g = voxelizer_test::cubeGrid(19);
  const std::vector<Object> objs{meshObj(test::sphereMesh(Vec3(9.2, 9.6, 8.8), 6.1, 22, 12)),
                                 voxelizer_test::boxObj(Vec3(1.3, 2.2, 3.7), Vec3(8.4, 15.1, 9.6))};
  VoxelizeOptions o = cellOptions();
  o.threads = 1;
  const VoxelizeResult one = voxelize(g, objs, o);
  o.threads = 2;
  test::expectSameVolume(voxelize(g, objs, o).volume, one.volume);
  const IndexBox b{{2, 5, 3}, {15, 17, 11}};
  o.region = b;
  const VoxelizeResult part = voxelize(g, objs, o);
  EXPECT_EQ(
      std::vector<std::uint8_t>(part.volume.data(), part.volume.data() + part.volume.byteSize()),
      test::blockBytes(one.volume, b));
}

// Labels and fractions with polyhedral objects that overlap: they still sum
// to at most 1, and to 1 inside the union.
TEST(CellPolyhedral, OverlappingPolyhedraFractionsAddUp) {
  const Grid g = voxelizer_test::cubeGrid(14);
  const std::vector<Object> objs{
      voxelizer_test::boxObj(Vec3(2.2, 2.6, 2.1), Vec3(9.3, 9.8, 10.4)),
      meshObj(test::boxMesh(Vec3(5.7, 4.1, 3.3), Vec3(12.4, 11.6, 9.2)))};
  VoxelizeOptions o = cellOptions();
  o.fractions = true;
  const VoxelizeResult r = voxelize(g, objs, o);
  const std::size_t per = std::size_t(g.voxelCount());
  for (std::size_t v = 0; v < per; ++v) {
    const double s = r.fractions.as<float>()[v] + r.fractions.as<float>()[v + per];
    ASSERT_LE(s, 1.0 + 1e-6);
    ASSERT_GE(s + 1e-6, r.volume.as<float>()[v]);
  }
}

}  // namespace
}  // namespace vs
