// The structural check before OpenVDB reads a .vdb (src/io/vdb_precheck.cpp): every file that
// OpenVDB itself writes passes it and reads back as OpenVDB reads it, whatever the compression,
// half floats, transform, other grids or stream; the fuzzing findings V1-V3 and every truncation
// are refused with a vs::Error before OpenVDB sees them.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>

#include <fstream>

#include "test_support.h"
#include "volsample/io/volume_formats.h"

namespace {

namespace fs = std::filesystem;
using openvdb::Coord;
using openvdb::FloatGrid;
using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;
#define EXPECT_ERROR_HAS(fn, ...) vs::test::expectError([&] { (void)(fn); }, {__VA_ARGS__})

// A fog-like grid with the features the reader has to walk: leaves with some voxels active and
// inactive values that differ from the background (every mask-compression flag), an active
// leaf-level tile and a root tile, and children under several root entries.
FloatGrid::Ptr sampleGrid() {
  openvdb::initialize();
  FloatGrid::Ptr grid = FloatGrid::create(0.0f);
  grid->setName("density");
  // Unregistered accessors: destroying a tree with registered ones walks oneTBB 2021.8's
  // concurrent_hash_map, whose iterator UBSan reports (a misaligned downcast in oneTBB's header).
  auto acc = grid->getUnsafeAccessor();
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 24; j += 3)
      for (int k = 0; k < 20; k += 2) acc.setValueOn(Coord(i, j, k), 0.01f * float(i + j + k));
  acc.setValueOff(Coord(3, 3, 4), -0.5f);  // an inactive non-background value
  acc.setValueOff(Coord(5, 6, 8), 0.25f);
  grid->tree().addTile(1, Coord(64, 0, 0), 1.0f, true);      // a leaf-level tile
  grid->tree().addTile(3, Coord(8192, 0, 0), 0.75f, false);  // a root tile (inactive)
  acc.setValueOff(Coord(-4096, 17, 5), 0.5f);                // another root child
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  return grid;
}

void writeWithFile(const std::string& path, openvdb::GridPtrVec grids, std::uint32_t compression) {
  openvdb::io::File file(path);
  file.setCompression(compression);
  file.write(grids);
  file.close();
}

// OpenVDB's own reading of the same file, for comparison.
FloatGrid::Ptr readWithOpenVdb(const std::string& path) {
  openvdb::io::File file(path);
  file.open(false);
  auto grid = openvdb::gridPtrCast<FloatGrid>(file.readGrid("density"));
  file.close();
  return grid;
}

void expectSameVoxels(const vs::Volume& v, const FloatGrid& grid) {
  const auto acc = grid.getConstUnsafeAccessor();
  const openvdb::CoordBBox bb = grid.evalActiveVoxelBoundingBox();
  for (int a = 0; a < 3; ++a) ASSERT_EQ(v.grid().dims[a], bb.dim()[a]);
  std::size_t nonzero = 0;
  for (std::int64_t k = 0; k < v.grid().dims[2]; ++k)
    for (std::int64_t j = 0; j < v.grid().dims[1]; ++j)
      for (std::int64_t i = 0; i < v.grid().dims[0]; ++i) {
        const Coord c = bb.min() + Coord(int(i), int(j), int(k));
        const float expected = acc.isValueOn(c) ? acc.getValue(c) : 0.0f;
        ASSERT_FLOAT_EQ(float(v.density(i, j, k)), expected) << c;
        nonzero += expected != 0.0f;
      }
  EXPECT_GT(nonzero, 1000u);
}

}  // namespace

TEST(VdbPrecheck, EveryCompressionAndHalfFloatsPassAndReadAsOpenVdbReadsThem) {
  using namespace openvdb::io;
  TempDir d;
  for (std::uint32_t compression : std::initializer_list<std::uint32_t>{
           COMPRESS_NONE, COMPRESS_ZIP, COMPRESS_BLOSC, COMPRESS_ACTIVE_MASK,
           COMPRESS_ZIP | COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK}) {
    for (bool asHalf : {false, true}) {
      SCOPED_TRACE(compressionToString(compression) + (asHalf ? ", half" : ""));
      FloatGrid::Ptr grid = sampleGrid();
      grid->setSaveFloatAsHalf(asHalf);
      // Other grids before and after: io::File seeks past them.
      auto vel = openvdb::Vec3SGrid::create();
      vel->setName("vel");
      vel->tree().setValueOn(Coord(1, 2, 3), openvdb::Vec3s(1, 2, 3));
      auto ids = openvdb::Int32Grid::create();
      ids->setName("ids");
      ids->tree().setValueOn(Coord(4, 5, 6), 7);
      const std::string path = d.file("g.vdb");
      writeWithFile(path, {vel, grid, ids}, compression);
      const vs::Volume v = vs::readVolume(path);
      expectSameVoxels(v, *readWithOpenVdb(path));
    }
  }
}

TEST(VdbPrecheck, EveryLinearTransformTypePasses) {
  using namespace openvdb::math;
  TempDir d;
  const std::vector<MapBase::Ptr> maps{
      std::make_shared<AffineMap>(Mat4d(2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1)),
      std::make_shared<UnitaryMap>(),
      std::make_shared<ScaleMap>(Vec3d(2, 2, 2)),
      std::make_shared<UniformScaleMap>(2.0),
      std::make_shared<TranslationMap>(Vec3d(1, 2, 3)),
      std::make_shared<ScaleTranslateMap>(Vec3d(2, 2, 2), Vec3d(1, 2, 3)),
      std::make_shared<UniformScaleTranslateMap>(2.0, Vec3d(1, 2, 3)),
  };
  for (const MapBase::Ptr& map : maps) {
    SCOPED_TRACE(map->type());
    FloatGrid::Ptr grid = sampleGrid();
    grid->setTransform(std::make_shared<Transform>(map));
    const std::string path = d.file("t.vdb");
    writeWithFile(path, {grid}, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    EXPECT_NO_THROW(vs::readVolume(path));
  }
  // The frustum map is refused by name.
  FloatGrid::Ptr grid = sampleGrid();
  grid->setTransform(
      Transform::createFrustumTransform(openvdb::BBoxd(Vec3d(0), Vec3d(10)), 0.5, 2.0, 1.0));
  writeWithFile(d.file("f.vdb"), {grid}, openvdb::io::COMPRESS_ZIP);
  EXPECT_ERROR_HAS(vs::readVolume(d.file("f.vdb")), "f.vdb", "frustum");
}

TEST(VdbPrecheck, AStreamWrittenFileWithoutOffsetsPasses) {
  TempDir d;
  FloatGrid::Ptr first = sampleGrid();
  first->setName("other");
  FloatGrid::Ptr grid = sampleGrid();
  {
    std::ofstream os(d.file("s.vdb"), std::ios::binary);
    openvdb::io::Stream(os).write({first, grid});
  }
  const vs::Volume v = vs::readVolume(d.file("s.vdb"));
  expectSameVoxels(v, *grid);
  // A non-float grid cannot be walked, and io::Stream would read it: refused by name.
  auto vel = openvdb::Vec3SGrid::create();
  vel->setName("vel");
  {
    std::ofstream os(d.file("v.vdb"), std::ios::binary);
    openvdb::io::Stream(os).write({vel, grid});
  }
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v.vdb")), "v.vdb", "grid 'vel' is a Tree_vec3s_5_4_3",
                   "without grid offsets");
}

TEST(VdbPrecheck, EveryTruncationIsRefusedBeforeOpenVdbReads) {
  TempDir d;
  writeWithFile(d.file("full.vdb"), {sampleGrid()},
                openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
  const std::string bytes = readFile(d / "full.vdb");
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 16) {
    SCOPED_TRACE(n);
    writeFile(d / "cut.vdb", bytes.substr(0, n));
    EXPECT_THROW(vs::readVolume(d.file("cut.vdb")), vs::Error);
  }
}

// V2, V3 and V1 of docs/RELIABILITY.md: a blosc chunk claiming 64 GiB, a corrupt leaf that made
// OpenVDB's bloscFromStream overflow its buffer, and a truncated child that OpenVDB leaked.
TEST(ReliabilityFindings, VdbChunkSizesAreCheckedBeforeOpenVdbReads) {
  TempDir d;
  const fs::path corpus = fs::path(VOLSAMPLE_SOURCE_DIR) / "fuzz/corpus/vdb";
  writeFile(d / "v2.vdb", readFile(corpus / "regress-v2-blosc-size.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v2.vdb")), "v2.vdb: corrupt or truncated OpenVDB file",
                   "needs 68719476736 bytes");
  writeFile(d / "v3.vdb", readFile(corpus / "regress-v3-blosc-overflow.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v3.vdb")), "v3.vdb: corrupt or truncated OpenVDB file");
  writeFile(d / "v1.vdb", readFile(corpus / "regress-openvdb-readtopology-leak.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v1.vdb")), "v1.vdb: corrupt or truncated OpenVDB file");
}

// V4: NaN values in a grid whose volsample_dtype is uint8 were converted to an integer (undefined
// behaviour); quantizing stores NaN as 0.
TEST(ReliabilityFindings, NanValuesQuantizeToZero) {
  EXPECT_EQ(vs::quantizeU8(std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(vs::quantizeU16(-std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(vs::quantizeU8(0.5f), 128);
  EXPECT_EQ(vs::quantizeU16(2.0f), 65535);
  TempDir d;
  writeFile(d / "v4.vdb", readFile(fs::path(VOLSAMPLE_SOURCE_DIR) /
                                   "fuzz/corpus/vdb/regress-v4-nan-as-uint8.vdb"));
  const vs::Volume v = vs::readVolume(d.file("v4.vdb"));
  EXPECT_EQ(v.dtype(), vs::DType::UInt8);
}

// V5: a grid whose transform is singular made OpenVDB throw its own ArithmeticError out of
// readVdb; it is now a vs::Error naming the file.
TEST(ReliabilityFindings, ASingularVdbTransformIsAnError) {
  TempDir d;
  writeFile(d / "v5.vdb", readFile(fs::path(VOLSAMPLE_SOURCE_DIR) /
                                   "fuzz/corpus/vdb/regress-v5-singular-transform.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v5.vdb")), "v5.vdb: ");
}

// V6: a root tile's active flag of 93 was loaded into a bool by OpenVDB (undefined behaviour).
TEST(ReliabilityFindings, AVdbTileFlagThatIsNotABoolIsRefused) {
  TempDir d;
  writeFile(d / "v6.vdb",
            readFile(fs::path(VOLSAMPLE_SOURCE_DIR) / "fuzz/corpus/vdb/regress-v6-tile-bool.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v6.vdb")), "v6.vdb: corrupt or truncated OpenVDB file",
                   "active flag is 93");
}

// V7: the grid metadata "is_saved_as_half_float" decides how OpenVDB reads the values (it
// replaces what the descriptor's "_HalfFloat" set); as a string it made the precheck walk full
// floats where OpenVDB read half floats, and OpenVDB then asked for 2.7 EB. It is refused by
// name; a consistent half-float grid still reads (EveryCompressionAndHalfFloatsPass...).
TEST(ReliabilityFindings, AVdbHalfFloatFlagIsReadAsOpenVdbReadsIt) {
  TempDir d;
  writeFile(d / "v7.vdb", readFile(fs::path(VOLSAMPLE_SOURCE_DIR) /
                                   "fuzz/corpus/vdb/regress-v7-half-flag-string.vdb"));
  EXPECT_ERROR_HAS(vs::readVolume(d.file("v7.vdb")), "v7.vdb: corrupt or truncated OpenVDB file",
                   "is_saved_as_half_float", "where a bool is expected");
}
