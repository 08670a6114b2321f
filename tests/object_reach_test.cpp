// objectReaches (object_reach.h): the culling that tiled and distributed runs
// rely on. For every model and object kind (primitives, CSG, a mesh's narrow
// band), a tile voxelized with only the objects whose reach meets it is bit
// for bit that tile of the whole grid, every voxel outside an object's reach
// is 0 when that object is voxelized alone, and objects far from a tile are
// culled from it.
#include "volsample/voxelize/object_reach.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "test_meshes.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

using test::leaf;

// Objects spread over the grid, so most tiles meet only some of them.
std::vector<Object> spreadScene() {
  std::vector<Object> objs;
  objs.push_back(leaf("sphere", std::make_shared<Sphere>(Vec3(8.3, 9.1, 8.7), 6.2)));
  objs.push_back(leaf("box", std::make_shared<Box>(Vec3(40.2, 12.5, 10.3), Vec3(5.5, 4.0, 6.0),
                                                   rotationFromEulerDeg(Vec3(10, 25, -30)))));
  Object csg;
  csg.type = "csg";
  csg.node = CsgNode{
      CsgOp::Difference,
      false,
      {leaf("box", std::make_shared<Box>(Box::fromMinMax(Vec3(6, 30, 24), Vec3(20, 42, 34)))),
       leaf("sphere", std::make_shared<Sphere>(Vec3(14, 37, 29), 5.0))}};
  csg.shape = std::make_shared<CsgShape>(
      CsgOp::Difference, std::vector<ShapePtr>{csg.children()[0].shape, csg.children()[1].shape});
  objs.push_back(std::move(csg));
  objs.push_back(leaf(
      "mesh", std::make_shared<MeshShape>(test::sphereMesh(Vec3(38.5, 36.25, 30.0), 7.5, 24, 12),
                                          MeshSolid::Solid, 0.0)));
  return objs;
}

Grid spreadGrid() {
  Grid g;
  g.dims = {52, 48, 40};
  g.origin = Vec3(0.25, -0.5, 0.75);
  return g;
}

TEST(ObjectReach, CulledTilesEqualTheWholeGridForEveryModel) {
  const Grid g = spreadGrid();
  const std::vector<Object> all = spreadScene();
  for (Model m : {Model::Distance, Model::Paper, Model::Point, Model::Exact}) {
    // Exact integrates Eq. 1 numerically at tilted edges, CSG and meshes (slow): the sphere and
    // an axis-aligned box there.
    std::vector<Object> objs = all;
    if (m == Model::Exact)
      objs = {
          all[0],
          leaf("box", std::make_shared<Box>(Box::fromMinMax(Vec3(30, 28, 20), Vec3(44, 40, 33))))};
    VoxelizeOptions o;
    o.model = m;
    o.dtype = DType::UInt16;
    const Volume whole = voxelize(g, objs, o).volume;
    const std::vector<IndexBox> reach = objectReaches(g, objs, o);
    ASSERT_EQ(reach.size(), objs.size());
    int culledSomewhere = 0;
    // Tiles of 20 x 16 x 12 voxels: they do not divide the grid.
    for (std::int64_t k = 0; k < g.dims[2]; k += 12)
      for (std::int64_t j = 0; j < g.dims[1]; j += 16)
        for (std::int64_t i = 0; i < g.dims[0]; i += 20) {
          const IndexBox tile{{i, j, k},
                              {std::min(i + 20, g.dims[0]), std::min(j + 16, g.dims[1]),
                               std::min(k + 12, g.dims[2])}};
          std::vector<Object> kept;
          for (std::size_t n = 0; n < objs.size(); ++n)
            if (!reach[n].intersected(tile).empty()) kept.push_back(objs[n]);
          culledSomewhere += kept.size() < objs.size();
          VoxelizeOptions t = o;
          t.region = tile;
          const Volume block = voxelize(g, kept, t).volume;
          const std::vector<std::uint8_t> expected = test::blockBytes(whole, tile);
          ASSERT_EQ(block.byteSize(), expected.size());
          ASSERT_EQ(0, std::memcmp(block.data(), expected.data(), expected.size()))
              << modelName(m) << " tile at " << i << " " << j << " " << k;
        }
    EXPECT_GT(culledSomewhere, 10) << "the objects are spread out: most tiles cull some";
  }
}

TEST(ObjectReach, NothingOutsideAnObjectsReachIsWritten) {
  const Grid g = spreadGrid();
  const std::vector<Object> objs = spreadScene();
  VoxelizeOptions o;
  const std::vector<IndexBox> reach = objectReaches(g, objs, o);
  for (std::size_t n = 0; n < objs.size(); ++n) {
    ASSERT_FALSE(reach[n].empty());
    EXPECT_LT(reach[n].voxelCount(), g.voxelCount()) << objs[n].type;
    const Volume alone = voxelize(g, {objs[n]}, o).volume;
    std::int64_t inside = 0, outside = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const bool in = reach[n].contains(IndexBox{{i, j, k}, {i + 1, j + 1, k + 1}});
          const bool set = alone.data()[g.linear(i, j, k)] != 0;
          inside += in && set;
          outside += !in && set;
        }
    EXPECT_GT(inside, 0) << objs[n].type;
    EXPECT_EQ(outside, 0) << objs[n].type;
  }
}

TEST(ObjectReach, FollowsTheFilterRadiusAndTheRegion) {
  const Grid g = spreadGrid();
  const std::vector<Object> objs = spreadScene();
  VoxelizeOptions narrow, wide;
  narrow.filter.radius = 1.0;
  wide.filter.radius = 4.0;
  const auto a = objectReaches(g, objs, narrow), b = objectReaches(g, objs, wide);
  for (std::size_t n = 0; n < objs.size(); ++n) EXPECT_TRUE(b[n].contains(a[n])) << n;
  EXPECT_LT(a[0].voxelCount(), b[0].voxelCount());

  VoxelizeOptions r = wide;
  r.region = IndexBox{{0, 0, 0}, {20, 20, 20}};
  const auto c = objectReaches(g, objs, r);
  EXPECT_EQ(c[0], b[0].intersected(*r.region));
  EXPECT_TRUE(c[3].empty()) << "the mesh sphere is far from the corner block";
}

TEST(ObjectReach, BadObjectsAreNamed) {
  const Grid g = spreadGrid();
  std::vector<Object> objs = spreadScene();
  VoxelizeOptions o;
  o.filter.radius = -1.0;
  test::expectError([&] { objectReaches(g, objs, o); }, {"radius"});
  o = VoxelizeOptions{};
  o.region = IndexBox{{0, 0, 0}, {60, 10, 10}};
  test::expectError([&] { objectReaches(g, objs, o); }, {"region"});
}

}  // namespace
}  // namespace vs
