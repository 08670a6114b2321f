// Zarr v2 arrays (io/zarr.h) and OME-Zarr 0.4 groups (io/ome_zarr.h): round
// trips of every dtype and codec, the streaming sink against the dense
// voxelization, chunks that are all 0 left out, the grid without the chunks,
// oriented affines, regions that read only their chunks, damaged input named,
// atomic replacement, and the OME-Zarr levels against `volsample voxelize` on
// each level's grid.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/volume.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/io/volume_formats.h"
#include "volsample/io/zarr.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

namespace fs = std::filesystem;
using vs::test::expectError;
using vs::test::readFile;
using vs::test::TempDir;
using vs::test::writeFile;

using vs::test::kDTypes;
using vs::test::oddGrid;

// A ball of density in a corner of the grid: most chunks stay all 0.
vs::Volume ball(vs::DType t, const vs::Grid& g, vs::Vec3 c, double r) {
  vs::Volume v(g, t);
  vs::withSampleType(t, [&](auto s) {
    using T = decltype(s);
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const double d = r - glm::length(vs::Vec3(double(i), double(j), double(k)) - c) + 0.5;
          v.as<T>()[g.linear(i, j, k)] = vs::quantizeAs<T>(float(std::clamp(d, 0.0, 1.0)));
        }
  });
  v.metadata() = {{"volsample_model", "distance"}, {"volsample_object0_name", "a \"name\"\n"}};
  return v;
}

void expectSame(const vs::Volume& got, const vs::Volume& want) {
  EXPECT_EQ(got.dtype(), want.dtype());
  EXPECT_EQ(got.grid().dims, want.grid().dims);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(got.grid().origin[a], want.grid().origin[a]);
    EXPECT_EQ(got.grid().spacing[a], want.grid().spacing[a]);
  }
  ASSERT_EQ(got.byteSize(), want.byteSize());
  EXPECT_EQ(std::memcmp(got.data(), want.data(), got.byteSize()), 0);
  EXPECT_EQ(got.metadata(), want.metadata());
}

// The chunk files under an array (names relative to it, no dot files).
std::set<std::string> chunkFiles(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.')
      out.insert(fs::relative(e.path(), dir).string());
  return out;
}

vs::ZarrWriteOptions small(vs::ZarrCodec codec = vs::ZarrCodec::Blosc) {
  vs::ZarrWriteOptions o;
  o.chunks = {8, 8, 4};  // edge chunks on every axis of the 19 x 14 x 11 grid
  o.codec = codec;
  return o;
}

}  // namespace

TEST(Zarr, EveryDTypeAndCodecRoundTripsExactly) {
  TempDir d;
  for (vs::ZarrCodec codec : {vs::ZarrCodec::Blosc, vs::ZarrCodec::Zlib, vs::ZarrCodec::None})
    for (vs::DType t : kDTypes) {
      SCOPED_TRACE(std::string(vs::dtypeName(t)) + " codec " + std::to_string(int(codec)));
      const vs::Volume v = ball(t, oddGrid(), vs::Vec3(9.3, 6.8, 5.1), 4.6);
      const std::string path = d.file("v.zarr");
      vs::writeZarr(v, path, small(codec));
      expectSame(vs::readZarr(path), v);
      // The registry reads it too (and writes it with the default chunks).
      expectSame(vs::readVolume(path), v);
      vs::writeVolume(v, d.file("w.zarr"));
      expectSame(vs::readVolume(d.file("w.zarr")), v);
    }
  // The outputs only: no temporaries, no old copies.
  EXPECT_EQ(d.entries().size(), 2u);
}

TEST(Zarr, HeaderIsTheLayoutOfThePythonWriter) {
  TempDir d;
  const vs::Volume v = ball(vs::DType::UInt16, oddGrid(), vs::Vec3(9, 7, 5), 4);
  vs::writeZarr(v, d.file("v.zarr"), small());
  const auto z = nlohmann::json::parse(readFile(d / "v.zarr" / ".zarray"));
  EXPECT_EQ(z["zarr_format"], 2);
  EXPECT_EQ(z["shape"], nlohmann::json::array({19, 14, 11}));
  EXPECT_EQ(z["chunks"], nlohmann::json::array({8, 8, 4}));
  EXPECT_EQ(z["dtype"], "<u2");
  EXPECT_EQ(z["order"], "F");
  EXPECT_EQ(z["fill_value"], 0);
  EXPECT_EQ(z["dimension_separator"], "/");
  EXPECT_EQ(z["compressor"]["id"], "blosc");
  EXPECT_EQ(z["compressor"]["cname"], "lz4");
  const auto a = nlohmann::json::parse(readFile(d / "v.zarr" / ".zattrs"));
  EXPECT_EQ(a["volsample"]["volsample_model"], "distance");
  const glm::dmat4 m = oddGrid().worldFromIndexMatrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(a["affine"][r][c].get<double>(), m[c][r]);
}

TEST(Zarr, ChunksThatAreAllZeroAreNotStored) {
  TempDir d;
  // The ball meets only chunks (0..1, 0..1, 0..2) of 3 x 2 x 3.
  const vs::Volume v = ball(vs::DType::UInt8, oddGrid(), vs::Vec3(4, 4, 4), 3);
  vs::writeZarr(v, d.file("v.zarr"), small());
  std::set<std::string> want;
  for (int ci = 0; ci < 3; ++ci)
    for (int cj = 0; cj < 2; ++cj)
      for (int ck = 0; ck < 3; ++ck) {
        bool any = false;
        for (std::int64_t k = ck * 4; k < std::min<std::int64_t>(11, ck * 4 + 4); ++k)
          for (std::int64_t j = cj * 8; j < std::min<std::int64_t>(14, cj * 8 + 8); ++j)
            for (std::int64_t i = ci * 8; i < std::min<std::int64_t>(19, ci * 8 + 8); ++i)
              any = any || v.data()[v.grid().linear(i, j, k)] != 0;
        if (any) want.insert(fmt::format("{}/{}/{}", ci, cj, ck));
      }
  EXPECT_LT(want.size(), 18u);
  EXPECT_GT(want.size(), 1u);
  EXPECT_EQ(chunkFiles(d / "v.zarr"), want);
}

TEST(Zarr, StreamingSinkEqualsTheDenseVoxelization) {
  TempDir d;
  const vs::Scene scene = vs::parseScene(R"({"grid": {"dims": [37, 29, 23], "origin": [1, 2, 3]},
      "dtype": "uint16", "objects": [{"type": "sphere", "center": [15, 12, 9], "radius": 6},
      {"type": "box", "min": [25, 3, 14], "max": [33, 9, 21]}]})",
                                         "s.json");
  const vs::VoxelizeOptions opt = vs::voxelizeOptions(scene, {});
  const vs::Volume dense = vs::voxelize(scene.grid, scene.objects, opt).volume;
  vs::ZarrWriteOptions o = small();
  auto sink = vs::zarrSink(d.file("s.zarr"), o);
  vs::voxelizeToSink(scene.grid, scene.objects, opt, *sink);
  expectSame(vs::readZarr(d.file("s.zarr")), dense);
  // Through the registry's sink (128-voxel chunks cut to the grid) as well.
  auto reg = vs::outputSink(d.file("r.zarr"));
  vs::voxelizeToSink(scene.grid, scene.objects, opt, *reg);
  expectSame(vs::readVolume(d.file("r.zarr")), dense);
}

TEST(Zarr, GridComesFromTheHeadersWithoutReadingAChunk) {
  TempDir d;
  const vs::Volume v = ball(vs::DType::Float32, oddGrid(), vs::Vec3(9, 7, 5), 4);
  vs::writeZarr(v, d.file("v.zarr"), small());
  // Every chunk damaged: the grid (`--like`) still reads, the data does not.
  for (const std::string& c : chunkFiles(d / "v.zarr")) writeFile(d / "v.zarr" / c, "junk");
  const vs::ReferenceGrid ref = vs::readVolumeGrid(d.file("v.zarr"));
  EXPECT_EQ(ref.grid.dims, oddGrid().dims);
  EXPECT_EQ(ref.grid.origin, oddGrid().origin);
  EXPECT_EQ(ref.grid.spacing, oddGrid().spacing);
  expectError([&] { vs::readVolume(d.file("v.zarr")); }, {"v.zarr/", "damaged blosc chunk"});
}

TEST(Zarr, OrientedGridKeepsItsAffine) {
  TempDir d;
  vs::Grid g = oddGrid();
  const double c = std::cos(0.3), s = std::sin(0.3);
  g.directions = vs::Mat3(vs::Vec3(c, s, 0), vs::Vec3(-s, c, 0), vs::Vec3(0, 0, 1));
  const vs::Volume v = ball(vs::DType::UInt8, g, vs::Vec3(9, 7, 5), 4);
  vs::writeZarr(v, d.file("o.zarr"), small());
  const vs::Grid back = vs::readZarrGrid(d.file("o.zarr"));
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(back.directions[a][b], g.directions[a][b], 1e-12);
  const glm::dmat4 m = g.worldFromIndexMatrix(), n = back.worldFromIndexMatrix();
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) EXPECT_NEAR(n[a][b], m[a][b], 1e-12);
  EXPECT_EQ(std::memcmp(vs::readZarr(d.file("o.zarr")).data(), v.data(), v.byteSize()), 0);
  // OME-Zarr 0.4 cannot say it: refused, no output.
  expectError([&] { vs::writeVolume(v, d.file("o.ome.zarr")); },
              {"o.ome.zarr", "cannot express an oriented grid"});
  EXPECT_FALSE(fs::exists(d / "o.ome.zarr"));
}

TEST(Zarr, RegionReadsOnlyTheChunksItMeets) {
  TempDir d;
  const vs::Volume v = ball(vs::DType::UInt16, oddGrid(), vs::Vec3(9, 7, 5), 6);
  vs::writeZarr(v, d.file("v.zarr"), small());
  writeFile(d / "v.zarr" / "2" / "1" / "2", "not a chunk");  // outside the block below
  const vs::IndexBox box{{3, 2, 1}, {16, 8, 8}};
  const vs::Volume part = vs::readZarrRegion(d.file("v.zarr"), box);
  EXPECT_EQ(part.grid().dims, box.dims());
  EXPECT_EQ(part.grid().origin, oddGrid().worldFromIndex(3, 2, 1));
  const auto want = vs::test::blockBytes(v, box);
  ASSERT_EQ(part.byteSize(), want.size());
  EXPECT_EQ(std::memcmp(part.data(), want.data(), want.size()), 0);
  EXPECT_EQ(part.metadata().at("volsample_region"), "3 2 1 16 8 8");
  expectError(
      [&] {
        vs::readZarrRegion(d.file("v.zarr"), {{0, 0, 0}, {20, 1, 1}});
      },
      {"v.zarr", "region"});
}

TEST(Zarr, DamagedOrForeignInputNamesTheFile) {
  TempDir d;
  const vs::Volume v = ball(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  vs::writeZarr(v, d.file("v.zarr"), small());
  const fs::path chunk = d / "v.zarr" / "1" / "0" / "1";
  ASSERT_TRUE(fs::exists(chunk));
  const std::string bytes = readFile(chunk);
  writeFile(chunk, bytes.substr(0, bytes.size() / 2));  // truncated
  expectError([&] { vs::readVolume(d.file("v.zarr")); }, {chunk.string(), "truncated"});
  // zlib, truncated.
  vs::writeZarr(v, d.file("z.zarr"), small(vs::ZarrCodec::Zlib));
  const fs::path zc = d / "z.zarr" / "1" / "0" / "1";
  writeFile(zc, readFile(zc).substr(0, 20));
  expectError([&] { vs::readVolume(d.file("z.zarr")); }, {zc.string(), "truncated"});
  // No .zarray; a dtype volsample does not read; not 3D; not JSON.
  fs::create_directory(d / "empty.zarr");
  expectError([&] { vs::readVolume(d.file("empty.zarr")); }, {"empty.zarr", "no .zarray"});
  auto withHeader = [&](const std::string& name, const std::string& key,
                        const nlohmann::json& value) {
    vs::writeZarr(v, d.file(name), small());
    auto z = nlohmann::json::parse(readFile(d / name / ".zarray"));
    z[key] = value;
    writeFile(d / name / ".zarray", z.dump());
  };
  withHeader("i8.zarr", "dtype", "<i8");
  expectError([&] { vs::readVolume(d.file("i8.zarr")); }, {"i8.zarr/.zarray", "dtype \"<i8\""});
  withHeader("4d.zarr", "shape", nlohmann::json::array({19, 14, 11, 2}));
  expectError([&] { vs::readVolumeGrid(d.file("4d.zarr")); }, {"4d.zarr", "3D array"});
  // Chunks that do not hold the bytes .zarray's chunk shape says.
  withHeader("chunks.zarr", "chunks", nlohmann::json::array({8, 8, 5}));
  expectError([&] { vs::readVolume(d.file("chunks.zarr")); }, {"chunks.zarr/", "damaged"});
  writeFile(d / "i8.zarr" / ".zarray", "{");
  expectError([&] { vs::readVolume(d.file("i8.zarr")); }, {"i8.zarr", "not valid JSON"});
}

TEST(Zarr, WritingReplacesAnOlderArrayButNothingElse) {
  TempDir d;
  const vs::Volume a = ball(vs::DType::UInt8, oddGrid(), vs::Vec3(9, 7, 5), 4);
  const vs::Volume b = ball(vs::DType::UInt8, oddGrid(), vs::Vec3(3, 3, 3), 2);
  vs::writeZarr(a, d.file("v.zarr"), small());
  vs::writeZarr(b, d.file("v.zarr"), small());
  expectSame(vs::readZarr(d.file("v.zarr")), b);
  EXPECT_EQ(d.entries(), std::vector<std::string>{"v.zarr"});
  // A file or a folder of other things is not replaced.
  writeFile(d / "f.zarr", "precious");
  expectError([&] { vs::writeZarr(a, d.file("f.zarr")); }, {"f.zarr", "refusing to replace"});
  fs::create_directory(d / "dir.zarr");
  writeFile(d / "dir.zarr" / "notes.txt", "precious");
  expectError([&] { vs::writeVolume(a, d.file("dir.zarr")); }, {"dir.zarr", "refusing"});
  EXPECT_EQ(readFile(d / "f.zarr"), "precious");
  EXPECT_EQ(d.entries().size(), 3u);
  // A sink that never finishes leaves nothing.
  {
    auto sink = vs::zarrSink(d.file("never.zarr"), small());
    const vs::Grid g = oddGrid();
    sink->begin(g, g.box(), vs::DType::UInt8, {});
  }
  EXPECT_EQ(d.entries().size(), 3u);
}

TEST(Zarr, FractionsAreA4DArrayOneObjectPerChunk) {
  TempDir d;
  vs::Grid g = oddGrid();
  g.dims[2] *= 2;  // two frames of 11 slices
  const vs::Volume v = ball(vs::DType::Float32, g, vs::Vec3(9, 7, 10), 6);
  vs::VolumeWriteOptions o;
  o.content = vs::VolumeContent::Fractions;
  o.frames = 2;
  vs::writeVolume(v, d.file("f.zarr"), o);
  const auto z = nlohmann::json::parse(readFile(d / "f.zarr" / ".zarray"));
  EXPECT_EQ(z["shape"], nlohmann::json::array({19, 14, 11, 2}));
  EXPECT_EQ(z["chunks"], nlohmann::json::array({19, 14, 11, 1}));
  EXPECT_TRUE(fs::exists(d / "f.zarr" / "0" / "0" / "0" / "1"));
  expectError([&] { vs::writeVolume(v, d.file("f.ome.zarr"), o); }, {"f.ome.zarr", "fractions"});
}

// ================================================================== OME-Zarr

TEST(OmeZarr, LevelGridsHalveDimsDoubleSpacingAndCentreTheCoarseVoxels) {
  vs::Grid g = oddGrid();
  const vs::Grid l2 = vs::omeZarrLevelGrid(g, 2);
  EXPECT_EQ(l2.dims, (std::array<std::int64_t, 3>{5, 4, 3}));
  for (int a = 0; a < 3; ++a) {
    EXPECT_DOUBLE_EQ(l2.spacing[a], 4 * g.spacing[a]);
    // The centre of coarse voxel 0 is the mean of fine voxels 0..3's centres.
    EXPECT_DOUBLE_EQ(l2.origin[a], g.origin[a] + 1.5 * g.spacing[a]);
  }
  const vs::Grid l0 = vs::omeZarrLevelGrid(g, 0);
  EXPECT_EQ(l0.dims, g.dims);
  EXPECT_EQ(l0.origin, g.origin);
}

#ifdef VOLSAMPLE_CLI
TEST(OmeZarr, EachLevelIsWhatVoxelizeGivesOnThatGrid) {
  TempDir d;
  const std::string objects = R"("objects": [{"type": "sphere", "center": [9, 8, 7], "radius": 5},
      {"type": "torus", "center": [20, 14, 12], "axis": [0.2, 1, 0.3], "major": 6, "minor": 2}])";
  writeFile(d / "s.json", R"({"grid": {"dims": [37, 29, 23], "origin": [0.5, -1, 2],
      "spacing": 0.75}, "dtype": "uint16", "filter": {"radius": 2.5}, )" +
                              objects + "}");
  const auto r = vs::test::runCli(d, "voxelize s.json -q -o p.ome.zarr --levels 3");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(vs::omeZarrLevels(d.file("p.ome.zarr")), 3);
  const vs::Grid fine = vs::parseScene(readFile(d / "s.json"), "s.json").grid;
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const vs::Grid g = vs::omeZarrLevelGrid(fine, k);
    writeFile(
        d / "l.json",
        fmt::format(R"({{"grid": {{"dims": [{}, {}, {}], "origin": [{:.17g}, {:.17g}, {:.17g}],
        "spacing": {:.17g}}}, "dtype": "uint16", "filter": {{"radius": 2.5}}, {}}})",
                    g.dims[0], g.dims[1], g.dims[2], g.origin.x, g.origin.y, g.origin.z,
                    g.spacing.x, objects));
    const auto rk = vs::test::runCli(d, "voxelize l.json -q -o l.nrrd");
    ASSERT_EQ(rk.rc, 0) << rk.err;
    const vs::Volume want = vs::readVolume(d.file("l.nrrd"));
    const vs::Volume got = vs::readOmeZarr(d.file("p.ome.zarr"), k);
    EXPECT_EQ(got.grid().dims, want.grid().dims);
    for (int a = 0; a < 3; ++a) {
      EXPECT_DOUBLE_EQ(got.grid().origin[a], want.grid().origin[a]);
      EXPECT_DOUBLE_EQ(got.grid().spacing[a], want.grid().spacing[a]);
    }
    ASSERT_EQ(got.byteSize(), want.byteSize());
    EXPECT_EQ(std::memcmp(got.data(), want.data(), got.byteSize()), 0) << "level " << k;
  }
  // The group's metadata: version 0.4, axes z y x, scale and translation (z, y, x).
  const auto a = nlohmann::json::parse(readFile(d / "p.ome.zarr" / ".zattrs"));
  const auto& ms = a["multiscales"][0];
  EXPECT_EQ(ms["version"], "0.4");
  EXPECT_EQ(ms["axes"][0]["name"], "z");
  EXPECT_EQ(ms["axes"][2]["type"], "space");
  EXPECT_EQ(ms["datasets"][1]["path"], "1");
  EXPECT_EQ(ms["datasets"][1]["coordinateTransformations"][0]["scale"],
            nlohmann::json::array({1.5, 1.5, 1.5}));
  EXPECT_EQ(ms["datasets"][1]["coordinateTransformations"][1]["translation"],
            nlohmann::json::array({2.375, -0.625, 0.875}));
  const auto z1 = nlohmann::json::parse(readFile(d / "p.ome.zarr" / "1" / ".zarray"));
  EXPECT_EQ(z1["shape"], nlohmann::json::array({12, 15, 19}));  // (z, y, x)
  EXPECT_EQ(z1["order"], "C");
  // Level 0 is what the registry reads (`info`, vs.load, --like).
  EXPECT_EQ(vs::readVolumeGrid(d.file("p.ome.zarr")).grid.dims,
            (std::array<std::int64_t, 3>{37, 29, 23}));
  EXPECT_EQ(vs::test::runCli(d, "info p.ome.zarr").rc, 0);
}

TEST(OmeZarr, LevelsNeedAnOmeZarrOutputAndAnAxisAlignedGrid) {
  TempDir d;
  writeFile(d / "s.json", R"({"grid": {"dims": [16, 16, 16]},
      "objects": [{"type": "sphere", "center": [8, 8, 8], "radius": 4}]})");
  auto r = vs::test::runCli(d, "voxelize s.json -q -o p.zarr --levels 2");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("--levels writes an OME-Zarr pyramid"), std::string::npos) << r.err;
  writeFile(d / "o.json", R"({"grid": {"dims": [16, 16, 16],
      "directions": [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]},
      "objects": [{"type": "sphere", "center": [8, 8, 8], "radius": 4}]})");
  r = vs::test::runCli(d, "voxelize o.json -q -o p.ome.zarr --levels 2");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("cannot express an oriented grid"), std::string::npos) << r.err;
  r = vs::test::runCli(d, "voxelize s.json -q -o p.ome.zarr --levels 2 --region 0 0 0 8 8 8");
  EXPECT_NE(r.rc, 0);
  r = vs::test::runCli(d, "voxelize s.json -q -o p.nrrd --fractions f.ome.zarr");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("f.ome.zarr: an OME-Zarr pyramid holds one volume"), std::string::npos)
      << r.err;
  std::vector<std::string> left = d.entries();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"o.json", "s.json"}));
}

TEST(CliZarr, InfoSliceRenderAndVolumeObjectsReadZarr) {
  TempDir d;
  const std::string scene = R"({"grid": {"dims": [24, 24, 24]}, "model": "paper",
      "objects": [{"type": "sphere", "center": [12, 12, 12], "radius": 7}],
      "camera": {"type": "pinhole", "eye": [12, -30, 12], "look_at": [12, 12, 12], "fov_deg": 30}})";
  writeFile(d / "s.json", scene);
  ASSERT_EQ(vs::test::runCli(d, "voxelize s.json -q -o v.zarr").rc, 0);
  ASSERT_EQ(vs::test::runCli(d, "voxelize s.json -q -o v.nrrd").rc, 0);
  const auto info = vs::test::runCli(d, "info v.zarr");
  EXPECT_EQ(info.rc, 0) << info.err;
  EXPECT_NE(info.out.find("24 x 24 x 24"), std::string::npos) << info.out;
  ASSERT_EQ(vs::test::runCli(d, "slice v.zarr -o a.png").rc, 0);
  ASSERT_EQ(vs::test::runCli(d, "slice v.nrrd -o b.png").rc, 0);
  EXPECT_EQ(readFile(d / "a.png"), readFile(d / "b.png"));
  auto r = vs::test::runCli(d, "render s.json -o ra.png --volume v.zarr --width 24 --height 24");
  ASSERT_EQ(r.rc, 0) << r.err;
  ASSERT_EQ(
      vs::test::runCli(d, "render s.json -o rb.png --volume v.nrrd --width 24 --height 24").rc, 0);
  EXPECT_EQ(readFile(d / "ra.png"), readFile(d / "rb.png"));
  // A "volume" object reads it, and --like takes its grid.
  for (const char* f : {"v.zarr", "v.nrrd"}) {
    writeFile(d / "vo.json", fmt::format(R"({{"grid": {{"like": "{}"}},
        "objects": [{{"type": "volume", "file": "{}"}}]}})",
                                         f, f));
    r = vs::test::runCli(d, std::string("voxelize vo.json -q -o from-") + f + ".nrrd");
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  EXPECT_EQ(vs::readVolume(d.file("from-v.zarr.nrrd")).metadata(),
            vs::readVolume(d.file("from-v.nrrd.nrrd")).metadata());
  EXPECT_EQ(readFile(d / "from-v.zarr.nrrd"), readFile(d / "from-v.nrrd.nrrd"));
  r = vs::test::runCli(d, "voxelize s.json -q -o like.zarr --like v.zarr --labels l.zarr");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(vs::readVolume(d.file("l.zarr")).grid().dims,
            (std::array<std::int64_t, 3>{24, 24, 24}));
}

TEST(CliZarr, SliceReadsOnlyTheChunksOfItsPlane) {
  TempDir d;
  writeFile(d / "s.json", R"({"grid": {"dims": [40, 36, 44]},
      "objects": [{"type": "sphere", "center": [20, 18, 22], "radius": 12}]})");
  for (const char* dtype : {"uint8", "float32"}) {
    const std::string v = std::string("v_") + dtype;
    ASSERT_EQ(vs::test::runCli(d, "voxelize s.json -q --dtype " + std::string(dtype) + " -o " + v +
                                      ".zarr --chunks 16")
                  .rc,
              0);
    ASSERT_EQ(vs::test::runCli(
                  d, "voxelize s.json -q --dtype " + std::string(dtype) + " -o " + v + ".nrrd")
                  .rc,
              0);
    for (const char* axis : {"x", "y", "z"}) {
      const std::string args = std::string(" --axis ") + axis + " --index 17 -o ";
      ASSERT_EQ(vs::test::runCli(d, "slice " + v + ".zarr" + args + "a.png").rc, 0);
      ASSERT_EQ(vs::test::runCli(d, "slice " + v + ".nrrd" + args + "b.png").rc, 0);
      EXPECT_EQ(readFile(d / "a.png"), readFile(d / "b.png")) << v << " " << axis;
    }
    // A damaged chunk away from the plane z = 17 (chunk row 1 of 16) is never read...
    std::filesystem::path far = d / (v + ".zarr") / "1" / "1" / "2";
    ASSERT_TRUE(std::filesystem::exists(far)) << far;
    writeFile(far, "broken");
    EXPECT_EQ(vs::test::runCli(d, "slice " + v + ".zarr --index 17 -o c.png").rc, 0);
    // ... while a whole read names it.
    const auto info = vs::test::runCli(d, "info " + v + ".zarr");
    EXPECT_NE(info.rc, 0);
  }
}
#endif
