// Regions and sinks: a region of the grid (`--region`) is bit for bit the
// same block of the whole grid's result, for every model, dtype and object
// kind (primitives, CSG, meshes), at the grid's edges too; a sink that takes
// the output in thin z-slabs gets exactly the dense volume; bad regions are
// refused with a message that names them.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "test_meshes.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/nrrd.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxel_sink.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

constexpr Model kModels[] = {Model::Paper, Model::Distance, Model::Exact, Model::Point};
constexpr DType kDTypes[] = {DType::UInt8, DType::UInt16, DType::Float32};

using test::leaf;

// A few objects that overlap, cross the grid's edges and sit off the voxel
// lattice, so every writer path (inside fills, band runs clipped mid-brick,
// the mesh's row fills) meets the region's faces.
std::vector<Object> scene(bool withMesh, bool exact) {
  std::vector<Object> objs;
  objs.push_back(leaf("sphere", std::make_shared<Sphere>(Vec3(13.3, 14.1, 12.7), 9.2)));
  objs.push_back(leaf("box", std::make_shared<Box>(Vec3(30.2, 20.5, 16.3), Vec3(7.5, 6.0, 9.0),
                                                   rotationFromEulerDeg(Vec3(10, 25, -30)))));
  objs.push_back(leaf("sphere", std::make_shared<Sphere>(Vec3(-2.0, 30.0, 25.0), 8.0)));
  if (!exact) {
    // CSG and tilted box edges under `exact` integrate numerically: slow.
    Object csg;
    csg.type = "csg";
    csg.node = CsgNode{
        CsgOp::Difference,
        false,
        {leaf("box", std::make_shared<Box>(Box::fromMinMax(Vec3(4, 24, 4), Vec3(20, 38, 14)))),
         leaf("sphere", std::make_shared<Sphere>(Vec3(12, 31, 9), 6.0))}};
    csg.shape = std::make_shared<CsgShape>(
        CsgOp::Difference, std::vector<ShapePtr>{csg.children()[0].shape, csg.children()[1].shape});
    objs.push_back(std::move(csg));
  }
  if (withMesh) {
    Object m = leaf(
        "mesh", std::make_shared<MeshShape>(test::sphereMesh(Vec3(30.5, 32.25, 28.0), 10.5, 24, 12),
                                            MeshSolid::Solid, 0.0));
    objs.push_back(std::move(m));
  }
  return objs;
}

Grid testGrid() {
  Grid g;
  g.dims = {41, 44, 37};
  g.origin = Vec3(0.25, -0.5, 0.75);
  g.spacing = Vec3(1.0, 1.0, 1.0);
  return g;
}

VoxelizeOptions options(Model m, DType t) {
  VoxelizeOptions o;
  o.model = m;
  o.dtype = t;
  return o;
}

using test::blockBytes;

std::size_t differing(const Volume& region, const std::vector<std::uint8_t>& want) {
  EXPECT_EQ(region.byteSize(), want.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < std::min(want.size(), region.byteSize()); ++i)
    bad += region.data()[i] != want[i];
  return bad;
}

TEST(Region, EqualsTheBlockOfTheWholeGridForEveryModelAndDtype) {
  const Grid g = testGrid();
  // Interior, at the low and high edges, one voxel thin, mid-brick starts.
  const IndexBox blocks[] = {{{5, 7, 3}, {29, 30, 22}},
                             {{0, 0, 0}, {13, 9, 37}},
                             {{27, 31, 20}, {41, 44, 37}},
                             {{17, 0, 11}, {18, 44, 12}},
                             {{3, 5, 9}, {38, 6, 33}}};
  for (Model m : kModels) {
    const auto objs = scene(m != Model::Exact, m == Model::Exact);
    for (DType t : kDTypes) {
      SCOPED_TRACE(std::string(modelName(m)) + " " + std::string(dtypeName(t)));
      const VoxelizeResult whole = voxelize(g, objs, options(m, t));
      for (const IndexBox& b : blocks) {
        VoxelizeOptions o = options(m, t);
        o.region = b;
        const VoxelizeResult part = voxelize(g, objs, o);
        EXPECT_EQ(part.volume.grid().dims, b.dims());
        EXPECT_EQ(differing(part.volume, blockBytes(whole.volume, b)), 0u)
            << "region " << b.lo[0] << " " << b.lo[1] << " " << b.lo[2] << " .. " << b.hi[0] << " "
            << b.hi[1] << " " << b.hi[2];
      }
    }
  }
}

TEST(Region, GridPlacesTheRegionWhereTheWholeGridHasIt) {
  Grid g = testGrid();
  g.spacing = Vec3(0.5, 0.75, 1.25);
  VoxelizeOptions o = options(Model::Distance, DType::UInt8);
  o.region = IndexBox{{4, 6, 8}, {20, 21, 22}};
  const VoxelizeResult r = voxelize(g, scene(false, false), o);
  const Grid& rg = r.volume.grid();
  const Vec3 want = g.worldFromIndex(4, 6, 8);
  EXPECT_EQ(rg.origin, want);
  EXPECT_EQ(rg.spacing, g.spacing);
  EXPECT_EQ(r.volume.metadata().at("volsample_region"), "4 6 8 20 21 22");
}

TEST(Region, AnEmptyRegionOfTheSceneIsAllZeroAndCostsNoBand) {
  const Grid g = testGrid();
  VoxelizeOptions o = options(Model::Distance, DType::UInt8);
  std::vector<Object> objs{leaf("sphere", std::make_shared<Sphere>(Vec3(8, 8, 8), 4))};
  o.region = IndexBox{{25, 25, 25}, {41, 44, 37}};
  const VoxelizeResult r = voxelize(g, objs, o);
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < r.volume.byteSize(); ++i) nonzero += r.volume.data()[i] != 0;
  EXPECT_EQ(nonzero, 0u);
  EXPECT_EQ(r.stats.bandVoxels, 0u);
  EXPECT_EQ(r.stats.interiorVoxels, 0u);
}

TEST(Region, CostFollowsTheBlock) {
  Grid g;
  g.dims = {96, 96, 96};
  std::vector<Object> objs{leaf("sphere", std::make_shared<Sphere>(Vec3(47.3, 48.1, 46.6), 40.0))};
  const VoxelizeResult whole = voxelize(g, objs, options(Model::Distance, DType::UInt8));
  VoxelizeOptions o = options(Model::Distance, DType::UInt8);
  o.region = IndexBox{{0, 0, 0}, {96, 96, 24}};
  const VoxelizeResult quarter = voxelize(g, objs, o);
  // The band voxels evaluated are those of the block (bricks clipped to it).
  EXPECT_LT(quarter.stats.bandVoxels, whole.stats.bandVoxels / 2);
  EXPECT_GT(quarter.stats.bandVoxels, 0u);
}

TEST(Region, BadRegionsAreRefusedNamingThem) {
  const Grid g = testGrid();
  for (const IndexBox& b :
       {IndexBox{{0, 0, 0}, {0, 10, 10}}, IndexBox{{5, 5, 5}, {4, 10, 10}},
        IndexBox{{-1, 0, 0}, {10, 10, 10}}, IndexBox{{0, 0, 0}, {42, 44, 37}}}) {
    VoxelizeOptions o = options(Model::Distance, DType::UInt8);
    o.region = b;
    try {
      voxelize(g, scene(false, false), o);
      ADD_FAILURE() << "accepted a bad region";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--region"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("41, 44, 37"), std::string::npos) << e.what();
    }
  }
}

// A sink that asks for thin slabs and assembles them: the slab path must give
// the dense volume exactly, whatever the depth.
class AssemblingSink : public VoxelSink {
 public:
  explicit AssemblingSink(std::int64_t depth) : depth_(depth) {}
  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    region_ = region;
    next_ = region.lo[2];
    out_ = Volume(grid.subGrid(region), dtype);
    out_.metadata() = metadata;
  }
  std::int64_t slabDepth() const override { return depth_; }
  SlabView acquire(const IndexBox& box) override {
    EXPECT_EQ(box.lo[0], region_.lo[0]);
    EXPECT_EQ(box.hi[1], region_.hi[1]);
    EXPECT_LE(box.size(2), depth_);
    EXPECT_EQ(box.lo[2], next_);
    buffer_.assign(std::size_t(box.voxelCount()) * dtypeSize(out_.dtype()), 0);  // zero-filled
    return {box, out_.dtype(), buffer_.data()};
  }
  void commit(const SlabView& slab) override {
    const std::size_t plane =
        std::size_t(region_.size(0) * region_.size(1)) * dtypeSize(slab.dtype);
    std::memcpy(out_.data() + std::size_t(slab.box.lo[2] - region_.lo[2]) * plane, slab.data,
                plane * std::size_t(slab.box.size(2)));
    next_ = slab.box.hi[2];
    ++slabs_;
  }
  void finish() override { EXPECT_EQ(next_, region_.hi[2]); }
  Volume out_;
  int slabs_ = 0;

 private:
  std::int64_t depth_;
  IndexBox region_;
  std::int64_t next_ = 0;
  std::vector<std::uint8_t> buffer_;
};

TEST(Sink, ThinSlabsGiveTheDenseVolumeExactly) {
  const Grid g = testGrid();
  for (Model m : {Model::Distance, Model::Paper, Model::Point}) {
    const auto objs = scene(true, false);
    const VoxelizeResult dense = voxelize(g, objs, options(m, DType::UInt16));
    for (std::int64_t depth : {1, 3, 8}) {
      SCOPED_TRACE(std::string(modelName(m)) + " depth " + std::to_string(depth));
      AssemblingSink sink(depth);
      const VoxelizeSummary s = voxelizeToSink(g, objs, options(m, DType::UInt16), sink);
      EXPECT_EQ(sink.slabs_, int((g.dims[2] + depth - 1) / depth));
      EXPECT_EQ(differing(sink.out_, blockBytes(dense.volume, g.box())), 0u);
      EXPECT_EQ(sink.out_.metadata(), dense.volume.metadata());
      EXPECT_EQ(s.stats.bandVoxels, dense.stats.bandVoxels);
    }
  }
}

TEST(Sink, SlabsOfARegionGiveTheRegion) {
  const Grid g = testGrid();
  const auto objs = scene(true, false);
  VoxelizeOptions o = options(Model::Distance, DType::UInt8);
  o.region = IndexBox{{6, 3, 5}, {35, 40, 30}};
  const VoxelizeResult dense = voxelize(g, objs, o);
  AssemblingSink sink(8);
  voxelizeToSink(g, objs, o, sink);
  EXPECT_EQ(differing(sink.out_, blockBytes(dense.volume, dense.volume.grid().box())), 0u);
}

TEST(Sink, SliceTapSeesTheMiddleSliceOfTheOutput) {
  const Grid g = testGrid();
  const auto objs = scene(false, false);
  const VoxelizeResult dense = voxelize(g, objs, options(Model::Distance, DType::UInt8));
  AssemblingSink inner(4);
  SliceTap tap(inner);
  int calls = 0;
  std::vector<std::uint8_t> seen;
  tap.onSlice([&](const Volume& v) {
    ++calls;
    EXPECT_EQ(v.grid().dims[2], 1);
    EXPECT_EQ(v.grid().origin, g.worldFromIndex(0, 0, g.dims[2] / 2));
    seen.assign(v.data(), v.data() + v.byteSize());
  });
  voxelizeToSink(g, objs, options(Model::Distance, DType::UInt8), tap);
  EXPECT_EQ(calls, 1);
  IndexBox mid = g.box();
  mid.lo[2] = g.dims[2] / 2;
  mid.hi[2] = mid.lo[2] + 1;
  EXPECT_EQ(seen, blockBytes(dense.volume, mid));
}

// The streaming NRRD sink writes, slab by slab through the streaming gzip
// writer, the very bytes writeNrrd writes for the dense volume: here more
// than the gzip writer's nine blocks in flight, in slabs that do not divide
// its 1 MiB blocks.
TEST(Sink, StreamedNrrdIsByteIdenticalToTheDenseWriter) {
  test::TempDir d;
  Grid g;
  g.dims = {333, 301, 140};  // 14 MB of uint8
  g.origin = Vec3(-1.5, 2.0, 0.25);
  std::vector<Object> objs{
      leaf("sphere", std::make_shared<Sphere>(Vec3(160.2, 150.7, 70.1), 60.0)),
      leaf("box", std::make_shared<Box>(Vec3(60.2, 80.5, 50.3), Vec3(40.5, 30.0, 20.0),
                                        rotationFromEulerDeg(Vec3(10, 25, -30))))};
  for (NrrdEncoding enc : {NrrdEncoding::Gzip, NrrdEncoding::Raw}) {
    for (DType t : {DType::UInt8, DType::Float32}) {
      const VoxelizeResult dense = voxelize(g, objs, options(Model::Distance, t));
      writeNrrd(dense.volume, d.file("dense.nrrd"), enc);
      auto sink = nrrdSink(d.file("stream.nrrd"), enc);
      voxelizeToSink(g, objs, options(Model::Distance, t), *sink);
      EXPECT_GT(sink->slabDepth(), 0);
      EXPECT_LT(sink->slabDepth(), g.dims[2]);
      EXPECT_TRUE(test::readFile(d / "dense.nrrd") == test::readFile(d / "stream.nrrd"))
          << dtypeName(t) << (enc == NrrdEncoding::Gzip ? " gzip" : " raw");
    }
  }
}

}  // namespace
}  // namespace vs
