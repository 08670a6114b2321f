// Oriented (oblique) grids, `--like`, labels and fractions (issue 14): the
// densities on a rotated, anisotropic or mirrored grid are the distance
// model's profile of the exact signed distance at each voxel centre; an
// axis-aligned grid gives today's bytes; every writer keeps the affine; a
// grid taken from a NIfTI, NRRD or OpenVDB file is that file's grid; labels
// agree with the fractions.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nifti/nifti1.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "nifti_files.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/nifti.h"
#include "volsample/io/volume_formats.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/render/render.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

using test::TempDir;

// Rotation about a unit axis (Rodrigues), columns the rotated world axes.
Mat3 rotation(const Vec3& axis, double deg) { return rotationFromAxisAngle(axis, deg); }

// A rotated, anisotropic grid around the origin; `mirror` flips its k axis
// (determinant -1, as NIfTI's qfac = -1).
Grid obliqueGrid(bool mirror = false) {
  Grid g;
  g.dims = {34, 30, 26};
  g.spacing = Vec3(0.5, 0.6, 0.7);
  g.directions = rotation(glm::normalize(Vec3(1, 2, 3)), 37.0);
  if (mirror) g.directions[2] = -g.directions[2];
  // Centred on the world origin.
  const Vec3 half = 0.5 * Vec3(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1) * g.spacing;
  g.origin = -(g.directions * half);
  return g;
}

using test::leaf;

void expectAffine(const Grid& g, const glm::dmat4& want) {
  const glm::dmat4 got = g.worldFromIndexMatrix();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(got[c][r], want[c][r], 1e-6) << c << "," << r;
}

// FNV-1a of a volume's bytes.
std::uint64_t fnv(const Volume& v) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < v.byteSize(); ++i) h = (h ^ v.data()[i]) * 0x100000001b3ull;
  return h;
}

// Every voxel of `v` is H(sd(centre) / u): the distance model's profile.
void expectDistanceProfile(const Volume& v, const Shape& exact, double tol) {
  const Grid& g = v.grid();
  const auto tables = Eq1Tables::forFilter(Filter(FilterSpec{}));
  const double u = g.voxelUnit();
  double worst = 0;
  std::int64_t partial = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const double want =
            tables->halfSpace()(exact.signedDistance(g.worldFromIndex(i, j, k)) / u);
        const double got = v.density(i, j, k);
        worst = std::max(worst, std::abs(got - want));
        partial += got > 0 && got < 1;
      }
  EXPECT_LT(worst, tol);
  EXPECT_GT(partial, 100);  // the surface is on the grid
}

TEST(OrientedGrid, SphereAndBoxAreTheDistanceProfileOfTheExactDistance) {
  for (bool mirror : {false, true}) {
    const Grid g = obliqueGrid(mirror);
    const Sphere sphere(Vec3(0.4, -0.3, 0.2), 4.1);
    // A box turned against the grid and the world.
    const Box box(Vec3(0.5, 0.2, -0.4), Vec3(3.5, 2.5, 3.0), rotation(Vec3(0, 0, 1), 20.0));
    VoxelizeOptions opt;
    opt.dtype = DType::Float32;
    for (const Shape* s : {static_cast<const Shape*>(&sphere), static_cast<const Shape*>(&box)}) {
      std::vector<Object> objs{leaf("shape", s == &sphere
                                                 ? ShapePtr(std::make_shared<Sphere>(sphere))
                                                 : ShapePtr(std::make_shared<Box>(box)))};
      const VoxelizeResult r = voxelize(g, objs, opt);
      SCOPED_TRACE(mirror ? "mirrored" : "rotated");
      expectDistanceProfile(r.volume, *s, 2e-5);
    }
  }
}

// A closed box as a mesh: its narrow band works in the grid's frame itself.
TEST(OrientedGrid, MeshBandIsTheDistanceProfile) {
  TriangleMesh m;
  const Vec3 lo(-3, -2.5, -2), hi(3.5, 2, 2.5);
  for (int c = 0; c < 8; ++c)
    m.vertices.push_back(Vec3(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z));
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  const Box exact = Box::fromMinMax(lo, hi);
  for (bool mirror : {false, true}) {
    std::vector<Object> objs{leaf("mesh", std::make_shared<MeshShape>(m, MeshSolid::Solid, 0.0))};
    VoxelizeOptions opt;
    opt.dtype = DType::Float32;
    const VoxelizeResult r = voxelize(obliqueGrid(mirror), objs, opt);
    SCOPED_TRACE(mirror ? "mirrored" : "rotated");
    expectDistanceProfile(r.volume, exact, 2e-5);
  }
}

// The bytes the voxelizer wrote before grids had directions (volsample at
// 359eecf, `voxelize --encoding raw`, FNV-1a of the samples).
TEST(OrientedGrid, AxisAlignedGridIsTodaysOutput) {
  const Scene s = parseScene(R"({"grid": {"dims": [40, 36, 30], "origin": [-10, -9, -7.5],
      "spacing": [0.5, 0.55, 0.6], "directions": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
      "objects": [{"type": "sphere", "center": [0.3, 0.2, 0.1], "radius": 5},
                  {"type": "box", "min": [-3, -4, -2], "max": [6, 2, 3]},
                  {"type": "cylinder", "base": [0,0,-5], "top": [2,1,5], "radius": 2}]})",
                             "aa.json");
  ASSERT_TRUE(s.grid.axisAligned());
  VoxelizeOptions opt;
  opt.dtype = DType::Float32;
  EXPECT_EQ(fnv(voxelize(s.grid, s.objects, opt).volume), 0x326bd2460e45ea8ull);
  opt.dtype = DType::UInt8;
  opt.model = Model::Paper;
  EXPECT_EQ(fnv(voxelize(s.grid, s.objects, opt).volume), 0x1c7f97e5dc0f03c8ull);
}

TEST(OrientedGrid, RegionIsTheBlockOfTheWholeGrid) {
  const Grid g = obliqueGrid(true);
  std::vector<Object> objs{leaf("sphere", std::make_shared<Sphere>(Vec3(0.5, 0, 0), 4.0))};
  VoxelizeOptions opt;
  const Volume whole = voxelize(g, objs, opt).volume;
  opt.region = IndexBox{{3, 5, 2}, {30, 21, 19}};
  const Volume block = voxelize(g, objs, opt).volume;
  EXPECT_EQ(test::blockBytes(whole, *opt.region),
            std::vector<std::uint8_t>(block.data(), block.data() + block.byteSize()));
  EXPECT_EQ(block.grid().directions, g.directions);
  EXPECT_NEAR(glm::length(block.grid().origin - g.worldFromIndex(3, 5, 2)), 0, 1e-12);
}

// The discrete ray tracer walks an oriented grid in its index space: a sphere
// looks the same through an oblique grid as through an axis-aligned one.
TEST(OrientedGrid, RenderedSphereIsTheSameOnAnObliqueGrid) {
  const std::string objects = R"("objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 6}],
      "camera": {"type": "orthographic", "eye": [0, -40, 0], "look_at": [0, 0, 0],
                 "up": [0, 0, 1], "width": 18},
      "lights": [{"type": "directional", "direction": [1, 2, -1]}],
      "render": {"width": 48, "height": 48, "max_depth": 0}})";
  const Scene aligned = parseScene(R"({"grid": {"dims": [32, 32, 32], "origin": [-9.3, -9.3, -9.3],
      "spacing": 0.6}, )" + objects,
                                   "aligned.json");
  // Turned about z and centred on the sphere: origin = -9.3 (a + b + c).
  const Scene oblique =
      parseScene(R"({"grid": {"dims": [32, 32, 32], "origin": [-1.86, -13.02, -9.3],
      "spacing": 0.6, "directions": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]]}, )" +
                     objects,
                 "oblique.json");
  Volume va, vb;
  const RenderOutput a = render(prepareRender(aligned, "aligned.json", {}, {}, "", va));
  const RenderOutput b = render(prepareRender(oblique, "oblique.json", {}, {}, "", vb));
  ASSERT_EQ(a.color.size(), b.color.size());
  double diff = 0, lit = 0;
  for (std::size_t i = 0; i < a.color.size(); ++i) {
    diff += std::abs(a.color[i] - b.color[i]);
    lit += a.color[i];
  }
  EXPECT_GT(lit, 0);
  EXPECT_LT(diff / lit, 0.03);
}

// "grid": {"from": NAME} on an oblique scan: its own lattice, so the scan is
// copied, not resampled, with primitives voxelized onto the same voxels.
TEST(OrientedGrid, ObliqueScanGivesItsOwnGrid) {
  TempDir d;
  Volume scan(obliqueGrid(true), DType::Float32);
  for (std::size_t n = 0; n < std::size_t(scan.grid().voxelCount()); ++n)
    scan.as<float>()[n] = float((n * 7919) % 1000) / 1000.0f;
  writeVolume(scan, d.file("scan.nrrd"));
  test::writeFile(d.file("s.json"), R"({"grid": {"from": "scan"}, "dtype": "float32",
      "objects": [{"type": "volume", "name": "scan", "file": "scan.nrrd", "window": [0, 1]}]})");
  const Scene s = loadScene(d.file("s.json"));
  expectAffine(s.grid, scan.grid().worldFromIndexMatrix());
  VoxelizeOptions opt;
  opt.dtype = DType::Float32;
  const Volume out = voxelize(s.grid, s.objects, opt).volume;
  EXPECT_EQ(fnv(out), fnv(scan));
}

TEST(OrientedGrid, EveryWriterKeepsTheAffine) {
  TempDir d;
  for (bool mirror : {false, true}) {
    Volume v(obliqueGrid(mirror), DType::UInt8);
    v.data()[v.grid().linear(3, 4, 5)] = 200;
    const glm::dmat4 want = v.grid().worldFromIndexMatrix();
    for (const char* ext : {".nrrd", ".nii", ".nii.gz", ".vdb"}) {
      const std::string path = d.file(std::string("v") + ext);
      writeVolume(v, path);
      for (const Grid& g : {readVolume(path).grid(), readVolumeGrid(path).grid}) {
        const glm::dmat4 got = g.worldFromIndexMatrix();
        EXPECT_EQ(g.dims, v.grid().dims) << ext;
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 3; ++r) EXPECT_NEAR(got[c][r], want[c][r], 1e-6) << ext;
      }
      EXPECT_EQ(readVolume(path).density(3, 4, 5), 200.0 / 255.0) << ext;
    }
  }
}

// NIfTI references made by hand: 6 x 5 x 4 voxels of 2 x 3 x 4.
std::string niftiReference(TempDir& d, const std::string& name, int sformCode, int qformCode,
                           bool flipX, int dims = 3, int volumes = 1) {
  nifti_1_header h = test::int16Header1(6, 5, dims == 2 ? 1 : 4);
  h.dim[0] = short(dims);
  h.dim[4] = short(volumes);
  h.sform_code = short(sformCode);
  h.qform_code = short(qformCode);
  // sform: i along -x when flipped; qform: 30 degrees about z, offset (1, 2, 3).
  const float sx[4] = {flipX ? -2.0f : 2.0f, 0, 0, 10}, sy[4] = {0, 3, 0, -6}, sz[4] = {0, 0, 4, 1};
  std::memcpy(h.srow_x, sx, sizeof sx);
  std::memcpy(h.srow_y, sy, sizeof sy);
  std::memcpy(h.srow_z, sz, sizeof sz);
  h.quatern_d = float(std::sin(kPi / 12));  // 30 degrees about z
  h.qoffset_x = 1, h.qoffset_y = 2, h.qoffset_z = 3;
  const std::size_t n = std::size_t(6 * 5 * (dims == 2 ? 1 : 4) * volumes);
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0');
  bytes += std::string(2 * n, '\0');
  const std::string path = d.file(name);
  test::writeFile(path, bytes);
  return path;
}

TEST(Like, NiftiSformQformBothAndFlipped) {
  TempDir d;
  glm::dmat4 sform(1.0), sformFlipped(1.0), qform(1.0);
  sform[0][0] = 2, sform[1][1] = 3, sform[2][2] = 4, sform[3] = {10, -6, 1, 1};
  sformFlipped = sform;
  sformFlipped[0][0] = -2;
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  qform[0] = {2 * c, 2 * s, 0, 0}, qform[1] = {-3 * s, 3 * c, 0, 0}, qform[2] = {0, 0, 4, 0};
  qform[3] = {1, 2, 3, 1};
  struct Case {
    const char* name;
    int sformCode, qformCode;
    bool flip;
    glm::dmat4 want;
  } cases[] = {{"sform.nii", 2, 0, false, sform},
               {"qform.nii", 0, 1, false, qform},
               {"both.nii", 4, 1, false, sform},  // the sform wins
               {"flipped.nii", 2, 0, true, sformFlipped}};
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    const std::string ref = niftiReference(d, k.name, k.sformCode, k.qformCode, k.flip);
    const ReferenceGrid r = readVolumeGrid(ref);
    EXPECT_EQ(r.grid.dims, (std::array<std::int64_t, 3>{6, 5, 4}));
    expectAffine(r.grid, k.want);
    EXPECT_EQ(intOption(r.writeOptions, "sform_code"), k.sformCode);
    EXPECT_EQ(intOption(r.writeOptions, "qform_code"), k.qformCode);
  }
}

TEST(Like, SceneAndCliKeepTheReferenceGridAndCodes) {
  TempDir d;
  const std::string ref = niftiReference(d, "q.nii", 0, 1, false);
  test::writeFile(d.file("s.json"), R"({"grid": {"like": "q.nii"},
      "objects": [{"type": "sphere", "center": [5, 8, 8], "radius": 4}]})");
  const Scene s = loadScene(d.file("s.json"));
  expectAffine(s.grid, readVolumeGrid(ref).grid.worldFromIndexMatrix());
  EXPECT_EQ(intOption(s.outputOptions, "qform_code"), 1);
  test::writeFile(d.file("t.json"), R"({"grid": {"dims": [4, 4, 4]},
      "objects": [{"type": "sphere", "center": [5, 8, 8], "radius": 4}]})");
  for (const char* scene : {"s.json", "t.json"}) {
    const auto run = test::runCli(
        d, fmt::format("voxelize {} --like {} -o {} -q", d.file(scene), ref, d.file("o.nii.gz")));
    ASSERT_EQ(run.rc, 0) << run.err;
    const NiftiVolume out = readNifti(d.file("o.nii.gz"));
    EXPECT_EQ(out.sformCode, 0);
    EXPECT_EQ(out.qformCode, 1);
    expectAffine(out.volume.grid(), readVolumeGrid(ref).grid.worldFromIndexMatrix());
  }
}

TEST(Like, NrrdAndVdbReferences) {
  TempDir d;
  Volume v(obliqueGrid(true), DType::UInt8);
  for (const char* ext : {".nrrd", ".vdb"}) {
    const std::string ref = d.file(std::string("ref") + ext);
    v.data()[v.grid().linear(1, 2, 3)] = 255;  // an OpenVDB file needs an active voxel
    writeVolume(v, ref);
    test::writeFile(d.file("s.json"), fmt::format(R"({{"grid": {{"like": "ref{}"}},
        "objects": [{{"type": "sphere", "center": [0, 0, 0], "radius": 3}}]}})",
                                                  ext));
    const Scene s = loadScene(d.file("s.json"));
    EXPECT_EQ(s.grid.dims, v.grid().dims) << ext;
    expectAffine(s.grid, v.grid().worldFromIndexMatrix());
  }
}

TEST(Like, MeshShortcutTakesTheReferenceGrid) {
  TempDir d;
  Volume ref(obliqueGrid(), DType::UInt8);
  writeVolume(ref, d.file("ref.nrrd"));
  test::writeFile(d.file("cube.off"),
                  "OFF\n8 12 0\n-3 -3 -3\n3 -3 -3\n-3 3 -3\n3 3 -3\n-3 -3 3\n3 -3 3\n-3 3 3\n"
                  "3 3 3\n3 0 2 3\n3 0 3 1\n3 4 5 7\n3 4 7 6\n3 0 1 5\n3 0 5 4\n3 2 6 7\n"
                  "3 2 7 3\n3 0 4 6\n3 0 6 2\n3 1 3 7\n3 1 7 5\n");
  auto run = test::runCli(d, fmt::format("voxelize {} --like {} -o {} -q --dtype float32",
                                         d.file("cube.off"), d.file("ref.nrrd"), d.file("o.nrrd")));
  ASSERT_EQ(run.rc, 0) << run.err;
  const Volume out = readVolume(d.file("o.nrrd"));
  expectAffine(out.grid(), ref.grid().worldFromIndexMatrix());
  expectDistanceProfile(out, Box(Vec3(0.0), Vec3(3.0)), 2e-5);
  run = test::runCli(d, fmt::format("voxelize {} --like {} --res 20 -o {}", d.file("cube.off"),
                                    d.file("ref.nrrd"), d.file("o2.nrrd")));
  EXPECT_NE(run.rc, 0);
  EXPECT_NE(run.err.find("--like gives the grid"), std::string::npos) << run.err;
}

TEST(Like, MissingTwoDAndFourDReferencesAreErrors) {
  TempDir d;
  test::expectError([&] { readVolumeGrid(d.file("none.nii")); }, {"none.nii", "cannot open"});
  const std::string flat = niftiReference(d, "flat.nii", 2, 0, false, 2);
  test::expectError([&] { readVolumeGrid(flat); }, {"flat.nii", "2D"});
  const std::string series = niftiReference(d, "series.nii", 2, 0, false, 4, 3);
  test::expectError([&] { readVolumeGrid(series); }, {"series.nii", "4D", "3 volumes"});
  test::writeFile(d.file("s.json"), R"({"grid": {"like": "flat.nii"}, "objects": []})");
  test::expectError([&] { loadScene(d.file("s.json")); }, {"s.json", "grid.like", "2D"});
  const auto run = test::runCli(d, fmt::format("voxelize {} --like {} -o {}", d.file("s.json"),
                                               d.file("gone.nrrd"), d.file("o.nrrd")));
  EXPECT_NE(run.rc, 0);
  EXPECT_NE(run.err.find("--like"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("gone.nrrd"), std::string::npos) << run.err;
}

TEST(Labels, AgreeWithTheFractionsAndKeepTheMainOutput) {
  const Grid g = obliqueGrid();
  std::vector<Object> objs{
      leaf("sphere", std::make_shared<Sphere>(Vec3(-1, 0, 0), 3.0)),
      leaf("sphere", std::make_shared<Sphere>(Vec3(1.5, 0, 0), 3.0)),
      leaf("box", std::make_shared<Box>(Box::fromMinMax(Vec3(-2, -5, -1), Vec3(2, -3, 1))))};
  VoxelizeOptions opt;
  opt.dtype = DType::Float32;
  const VoxelizeResult plain = voxelize(g, objs, opt);
  opt.labels = opt.fractions = true;
  const VoxelizeResult r = voxelize(g, objs, opt);
  EXPECT_EQ(fnv(r.volume), fnv(plain.volume));
  ASSERT_EQ(r.labels.dtype(), DType::UInt8);
  ASSERT_EQ(r.fractions.grid().dims[2], 3 * g.dims[2]);
  const std::int64_t nz = g.dims[2];
  std::int64_t labelled[4] = {0, 0, 0, 0};
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        int want = 0;
        double best = 0, top = 0;
        for (int o = 0; o < 3; ++o) {
          const double f = r.fractions.density(i, j, k + o * nz);
          top = std::max(top, f);
          if (f >= 0.5 && f > best) best = f, want = o + 1;
        }
        EXPECT_EQ(r.volume.density(i, j, k), top);  // the union is the largest fraction
        const int got = r.labels.as<std::uint8_t>()[g.linear(i, j, k)];
        ASSERT_EQ(got, want) << i << " " << j << " " << k;
        ++labelled[got];
      }
  for (int o = 0; o < 4; ++o) EXPECT_GT(labelled[o], 10) << o;
}

// Under exact, overlapping objects are Eq. 1 of their set union (the indexed pass), not the
// maximum: asking for labels and fractions must not change that output, and each fraction is
// still the object's own density.
TEST(Labels, ExactUnionOutputIsKeptAndFractionsAreEachObjectsOwn) {
  Grid g;
  g.dims = {24, 20, 18};
  g.origin = Vec3(-6, -5, -4.5);
  g.spacing = Vec3(0.5);
  std::vector<Object> objs{leaf("sphere", std::make_shared<Sphere>(Vec3(-1, 0, 0), 2.5)),
                           leaf("sphere", std::make_shared<Sphere>(Vec3(1, 0, 0), 2.5))};
  VoxelizeOptions opt;
  opt.model = Model::Exact;
  opt.dtype = DType::Float32;
  const VoxelizeResult plain = voxelize(g, objs, opt);
  opt.labels = opt.fractions = true;
  const VoxelizeResult r = voxelize(g, objs, opt);
  EXPECT_EQ(fnv(r.volume), fnv(plain.volume));
  opt.labels = opt.fractions = false;
  for (std::size_t o = 0; o < objs.size(); ++o) {
    const VoxelizeResult alone = voxelize(g, {objs[o]}, opt);
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          ASSERT_EQ(r.fractions.density(i, j, k + std::int64_t(o) * g.dims[2]),
                    alone.volume.density(i, j, k))
              << o << ": " << i << " " << j << " " << k;
  }
}

TEST(Labels, CliWritesThemAndRefusesVdb) {
  TempDir d;
  test::writeFile(d.file("s.json"), R"({"grid": {"dims": [20, 20, 20], "directions":
      [[0.6, 0.8, 0], [-0.8, 0.6, 0], [0, 0, 1]]},
      "objects": [{"type": "sphere", "center": [4, 10, 8], "radius": 4},
                  {"type": "sphere", "center": [-4, 12, 10], "radius": 3}]})");
  auto run = test::runCli(
      d, fmt::format("voxelize {} -o {} --labels {} --fractions {} -q", d.file("s.json"),
                     d.file("o.nii.gz"), d.file("l.nii.gz"), d.file("f.nrrd")));
  ASSERT_EQ(run.rc, 0) << run.err;
  const NiftiVolume labels = readNifti(d.file("l.nii.gz"), {.keepDensityDType = false});
  double top = 0;
  for (std::size_t n = 0; n < 8000; ++n) top = std::max(top, double(labels.volume.as<float>()[n]));
  EXPECT_EQ(top, 2.0);  // the stored labels, unscaled
  const std::string f = test::readFile(d.file("f.nrrd"));
  EXPECT_NE(f.find("sizes: 20 20 20 2\n"), std::string::npos);
  EXPECT_NE(f.find("kinds: domain domain domain list\n"), std::string::npos);
  run = test::runCli(d, fmt::format("voxelize {} -o {} --labels {}", d.file("s.json"),
                                    d.file("o2.nrrd"), d.file("l.vdb")));
  EXPECT_NE(run.rc, 0);
  EXPECT_NE(run.err.find("l.vdb"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("labels"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("o2.nrrd")));
}

}  // namespace
}  // namespace vs
