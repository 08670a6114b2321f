// Triangle meshes: loading (formats, joining, bad input), the mesh shape's
// sign on imperfect meshes (holes, flipped triangles, inside-out files,
// nested shells), shells and thin walls, agreement with the analytic
// primitives per model, the narrow-band path against the generic one, thread
// independence, the scene object and the CLI shortcut. Meshes are made here.
#include "volsample/mesh/mesh.h"

#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_meshes.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/volume_formats.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

namespace fs = std::filesystem;
using Tri = std::array<std::uint32_t, 3>;

// ---------------------------------------------------------------- meshes

using test::boxMesh;
using test::sphereMesh;

Object meshObj(TriangleMesh m, MeshSolid mode = MeshSolid::Auto, double thickness = 1.0) {
  Object o;
  o.type = "mesh";
  o.shape = std::make_shared<MeshShape>(std::move(m), mode, thickness);
  return o;
}

Object shapeObj(const std::string& type, ShapePtr s) {
  Object o;
  o.type = type;
  o.shape = std::move(s);
  return o;
}

// A csg union of one child: the same object through the generic voxelizer.
Object generic(Object child) {
  Object o;
  o.type = "csg";
  o.shape = std::make_shared<CsgShape>(CsgOp::Union, std::vector<ShapePtr>{child.shape});
  o.node = CsgNode{CsgOp::Union, false, {std::move(child)}};
  return o;
}

Grid cube(std::int64_t n) {
  Grid g;
  g.dims = {n, n, n};
  return g;
}

Volume vox(const Grid& g, std::vector<Object> objects, Model model, int threads = 0,
           DType dtype = DType::UInt8) {
  VoxelizeOptions opt;
  opt.model = model;
  opt.dtype = dtype;
  opt.threads = threads;
  return voxelize(g, objects, opt).volume;
}

int maxDiffU8(const Volume& a, const Volume& b) {
  int worst = 0;
  for (std::size_t i = 0; i < a.byteSize(); ++i)
    worst = std::max(worst, std::abs(int(a.data()[i]) - int(b.data()[i])));
  return worst;
}

double mass(const Volume& v) {
  double s = 0;
  for (std::size_t i = 0; i < std::size_t(v.grid().voxelCount()); ++i) s += v.density(i);
  return s;
}

// ---------------------------------------------------------------- files

using test::TempDir;
using test::writeFile;

std::string offText(const TriangleMesh& m) {
  std::ostringstream o;
  o.precision(17);
  o << "OFF\n" << m.vertices.size() << " " << m.triangles.size() << " 0\n";
  for (const Vec3& v : m.vertices) o << v.x << " " << v.y << " " << v.z << "\n";
  for (const Tri& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

std::string objText(const TriangleMesh& m) {
  std::ostringstream o;
  o.precision(17);
  for (const Vec3& v : m.vertices) o << "v " << v.x << " " << v.y << " " << v.z << "\n";
  for (const Tri& t : m.triangles)
    o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return o.str();
}

std::string stlAscii(const TriangleMesh& m) {
  std::ostringstream o;
  o << "solid box\n";
  for (const Tri& t : m.triangles) {
    o << "facet normal 0 0 0\nouter loop\n";
    for (std::uint32_t i : t)
      o << "vertex " << m.vertices[i].x << " " << m.vertices[i].y << " " << m.vertices[i].z << "\n";
    o << "endloop\nendfacet\n";
  }
  o << "endsolid box\n";
  return o.str();
}

std::string stlBinary(const TriangleMesh& m) {
  std::string s(80, ' ');
  const std::uint32_t n = std::uint32_t(m.triangles.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const Tri& t : m.triangles) {
    float f[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) f[3 + 3 * k + a] = float(m.vertices[t[k]][a]);
    s.append(reinterpret_cast<const char*>(f), sizeof f);
    s.append(2, '\0');
  }
  return s;
}

std::string plyAscii(const TriangleMesh& m) {
  std::ostringstream o;
  o << "ply\nformat ascii 1.0\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& v : m.vertices) o << v.x << " " << v.y << " " << v.z << "\n";
  for (const Tri& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

// glTF 2.0 with the buffer embedded as a base64 data URI.
std::string gltf(const TriangleMesh& m) {
  std::string bin;
  for (const Vec3& v : m.vertices)
    for (int a = 0; a < 3; ++a) {
      const float f = float(v[a]);
      bin.append(reinterpret_cast<const char*>(&f), 4);
    }
  const std::size_t posBytes = bin.size();
  for (const Tri& t : m.triangles)
    for (std::uint32_t i : t) {
      const std::uint16_t s = std::uint16_t(i);
      bin.append(reinterpret_cast<const char*>(&s), 2);
    }
  static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string enc;
  for (std::size_t i = 0; i < bin.size(); i += 3) {
    std::uint32_t v = std::uint8_t(bin[i]) << 16;
    if (i + 1 < bin.size()) v |= std::uint8_t(bin[i + 1]) << 8;
    if (i + 2 < bin.size()) v |= std::uint8_t(bin[i + 2]);
    enc += b64[(v >> 18) & 63];
    enc += b64[(v >> 12) & 63];
    enc += i + 1 < bin.size() ? b64[(v >> 6) & 63] : '=';
    enc += i + 2 < bin.size() ? b64[v & 63] : '=';
  }
  Aabb b = m.bounds();
  std::ostringstream o;
  o << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
    << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
    << R"("buffers":[{"byteLength":)" << bin.size()
    << R"(,"uri":"data:application/octet-stream;base64,)" << enc << R"("}],)"
    << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" << posBytes
    << R"(},{"buffer":0,"byteOffset":)" << posBytes << R"(,"byteLength":)" << bin.size() - posBytes
    << R"(}],)"
    << R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" << m.vertices.size()
    << R"(,"type":"VEC3","min":[)" << b.lo.x << "," << b.lo.y << "," << b.lo.z << R"(],"max":[)"
    << b.hi.x << "," << b.hi.y << "," << b.hi.z << R"(]},)"
    << R"({"bufferView":1,"componentType":5123,"count":)" << 3 * m.triangles.size()
    << R"(,"type":"SCALAR"}]})";
  return o.str();
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// ---------------------------------------------------------------- loading

TEST(MeshLoad, EveryFormatGivesTheSameJoinedBox) {
  const TempDir dir;
  const TriangleMesh box = boxMesh(Vec3(1, 2, 3), Vec3(4, 6, 5));
  const std::vector<std::pair<std::string, std::string>> files = {
      {"box.off", offText(box)},    {"box.obj", objText(box)},  {"box.stl", stlAscii(box)},
      {"boxb.stl", stlBinary(box)}, {"box.ply", plyAscii(box)}, {"box.gltf", gltf(box)}};
  for (const auto& [name, text] : files) {
    SCOPED_TRACE(name);
    writeFile(dir / name, text);
    MeshReport rep;
    const TriangleMesh m = loadMesh(dir / name, &rep);
    EXPECT_EQ(m.vertices.size(), 8u);  // STL's 36 corners joined
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_EQ(rep.degenerate, 0u);
    const Aabb b = m.bounds();
    EXPECT_EQ(b.lo, Vec3(1, 2, 3));
    EXPECT_EQ(b.hi, Vec3(4, 6, 5));
    const MeshShape s(m, MeshSolid::Auto, 0.0);
    EXPECT_TRUE(s.analysis().closed);
    EXPECT_TRUE(s.solid());
    EXPECT_NEAR(s.signedDistance(Vec3(2.5, 4, 4)), -1.0, 1e-12);
    EXPECT_NEAR(s.signedDistance(Vec3(6, 4, 4)), 2.0, 1e-12);
  }
}

TEST(MeshLoad, PolygonsAreFanTriangulated) {
  const TempDir dir;
  writeFile(dir / "quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  EXPECT_EQ(loadMesh(dir / "quad.off").triangles.size(), 2u);
}

TEST(MeshLoad, BadFilesFailNamingTheFileAndTheProblem) {
  const TempDir dir;
  const std::string d = dir.path().string();
  writeFile(dir / "empty.obj", "");
  writeFile(dir / "empty.off", "");
  writeFile(dir / "garbage.stl", "this is not a mesh\n");
  writeFile(dir / "trunc.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  writeFile(dir / "truncf.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  writeFile(dir / "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  writeFile(dir / "nan.off", "OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n");
  writeFile(dir / "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
  writeFile(dir / "points.obj", "v 0 0 0\nv 1 0 0\n");
  writeFile(dir / "flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"missing.off", "cannot open"},
      {"empty.obj", "empty"},
      {"empty.off", "empty"},
      {"garbage.stl", "cannot read mesh"},
      {"trunc.off", "truncated: the header promises 3 vertices, found 2"},
      {"truncf.off", "truncated: the header promises 2 faces, found 1"},
      {"index.off", "vertex index 7"},
      {"nan.off", "vertex 2 has a non-finite coordinate"},
      {"inf.obj", "vertex 2 has a non-finite coordinate"},
      {"points.obj", "no triangles"},
      {"flat.off", "all 1 triangles are degenerate"},
  };
  for (const auto& c : cases) {
    const std::string &name = c.first, &want = c.second;  // clang 14: no lambda-captured bindings
    SCOPED_TRACE(name);
    const std::string msg = errorOf([&] { loadMesh(dir / name); });
    EXPECT_NE(msg.find((dir / name).string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(want), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_NE(errorOf([&] { loadMesh(dir.path()); }).find("is a directory"), std::string::npos);
}

TEST(MeshLoad, DegenerateAndDuplicateTrianglesAreSkippedAndCounted) {
  TriangleMesh box = boxMesh(Vec3(0), Vec3(1));
  std::vector<Vec3> v = box.vertices;
  std::vector<Tri> t = box.triangles;
  v.push_back(Vec3(0.5, 0, 0));  // on the edge 0-1: a zero-area triangle
  t.push_back({0, 1, 8});
  t.push_back({2, 2, 3});      // a repeated corner
  v.push_back(Vec3(1, 1, 1));  // a second copy of vertex 7: joined
  t.push_back({3, 9, 5});      // = {3, 7, 5}, a duplicate
  MeshReport rep;
  const TriangleMesh m = cleanMesh(v, t, "test", &rep);
  EXPECT_EQ(rep.degenerate, 2u);
  EXPECT_EQ(rep.duplicate, 1u);
  EXPECT_EQ(rep.joinedVertices, 1u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_TRUE(MeshShape(m, MeshSolid::Auto, 0).analysis().closed);
}

// ---------------------------------------------------------------- accuracy

// The box is placed off the voxel lattice so that no voxel centre lies on a face.
const Vec3 kLo(4.3, 5.6, 3.8), kHi(15.2, 13.7, 16.4);

TEST(MeshModels, TriangulatedBoxEqualsTheAnalyticBoxPerModel) {
  for (Model model : {Model::Distance, Model::Paper, Model::Point, Model::Exact}) {
    SCOPED_TRACE(std::string(modelName(model)));
    // The exact model integrates Eq. 1 near every edge: a smaller box keeps it
    // quick. Its top face lies on voxel centres (z = 10), where the ray
    // intervals start on the surface.
    const bool small = model == Model::Exact;
    const Grid g = cube(small ? 14 : 20);
    const Vec3 lo = small ? kLo - Vec3(1) : kLo, hi = small ? kLo + Vec3(5.3, 4.9, 6.2) : kHi;
    const Volume mesh = vox(g, {meshObj(boxMesh(lo, hi))}, model);
    const Volume box =
        vox(g, {shapeObj("box", std::make_shared<Box>(Box::fromMinMax(lo, hi)))}, model);
    EXPECT_LE(maxDiffU8(mesh, box), 1);
    EXPECT_GT(mass(mesh), 0.9 * (hi - lo).x * (hi - lo).y * (hi - lo).z);
  }
}

TEST(MeshModels, NarrowBandPathEqualsTheGenericPath) {
  const Grid g = cube(20);
  const TriangleMesh sphere = sphereMesh(Vec3(9.7, 10.2, 10.1), 6.0, 24, 12);
  for (Model model : {Model::Distance, Model::Paper, Model::Point}) {
    SCOPED_TRACE(std::string(modelName(model)));
    const Volume fast = vox(g, {meshObj(sphere)}, model, 0, DType::Float32);
    const Volume slow = vox(g, {generic(meshObj(sphere))}, model, 0, DType::Float32);
    // The band path picks the closest triangle in single precision; in the
    // paper model a near tie can pick the neighbouring entity's table (the
    // scheme's seams), so a few voxels there differ by the seam.
    double worst = 0;
    std::size_t off = 0;
    for (std::size_t i = 0; i < std::size_t(g.voxelCount()); ++i) {
      const double d = std::abs(fast.density(i) - slow.density(i));
      worst = std::max(worst, d);
      off += d > 1e-4;
    }
    EXPECT_LT(worst, model == Model::Paper ? 0.03 : 1e-4);
    EXPECT_LT(off, std::size_t(g.voxelCount()) / 1000);
  }
}

TEST(MeshModels, TessellatedSphereConvergesToTheAnalyticSphere) {
  const Grid g = cube(28);
  const Vec3 c(13.6, 14.1, 13.9);
  const double r = 9.0;
  const Volume exact = vox(g, {shapeObj("sphere", std::make_shared<Sphere>(c, r))}, Model::Distance,
                           0, DType::Float32);
  double previous = 1.0;
  for (int n : {12, 24, 48, 96}) {
    SCOPED_TRACE(n);
    const Volume mesh =
        vox(g, {meshObj(sphereMesh(c, r, n, n / 2))}, Model::Distance, 0, DType::Float32);
    double worst = 0;
    for (std::size_t i = 0; i < std::size_t(g.voxelCount()); ++i)
      worst = std::max(worst, std::abs(mesh.density(i) - exact.density(i)));
    EXPECT_LT(worst, 0.6 * previous);  // the error falls with the chord deviation (~1/n^2)
    previous = worst;
  }
  EXPECT_LT(previous, 1.0 / 255);
}

// ---------------------------------------------------------------- robustness

TEST(MeshSign, AMeshWithAHoleIsStillSolid) {
  const Grid g = cube(28);
  const Vec3 c(13.6, 14.1, 13.9);
  TriangleMesh closed = sphereMesh(c, 9.0, 32, 16);
  TriangleMesh holed = closed;
  // A hole around the north pole: the first ring of triangles.
  holed.triangles.erase(holed.triangles.begin(), holed.triangles.begin() + 32);
  const auto shape = std::make_shared<MeshShape>(holed, MeshSolid::Auto, 1.0);
  EXPECT_FALSE(shape->analysis().closed);
  EXPECT_EQ(shape->analysis().boundaryEdges, 32u);
  EXPECT_TRUE(shape->solid());
  EXPECT_GT(shape->analysis().enclosure, 0.4);  // 1/2 less the hole's solid angle
  EXPECT_LT(shape->signedDistance(c), 0.0);
  EXPECT_GT(shape->winding(c), 0.9);
  EXPECT_LT(shape->winding(c + Vec3(0, 0, 12)), 0.1);
  for (Model model : {Model::Distance, Model::Point}) {
    SCOPED_TRACE(std::string(modelName(model)));
    const Volume a = vox(g, {meshObj(closed)}, model);
    const Volume b = vox(g, {shapeObj("mesh", shape)}, model);
    // Identical away from the hole (z below its rim minus the filter radius).
    const double rimZ = c.z + 9.0 * std::cos(kPi / 16);
    int worst = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          if (double(k) < rimZ - 4.0)
            worst = std::max(worst, std::abs(int(a.data()[g.linear(i, j, k)]) -
                                             int(b.data()[g.linear(i, j, k)])));
    EXPECT_EQ(worst, 0);
    EXPECT_NEAR(mass(b), mass(a), 0.01 * mass(a));
    EXPECT_EQ(b.data()[g.linear(14, 14, 20)], 255);  // just below the hole: inside
  }
}

TEST(MeshSign, FlippedTrianglesAndInsideOutFilesAreRepaired) {
  const Grid g = cube(20);
  const TriangleMesh good = boxMesh(kLo, kHi);
  TriangleMesh flipped = good, insideOut = good;
  for (std::size_t t = 0; t < good.triangles.size(); t += 3)
    std::swap(flipped.triangles[t][1], flipped.triangles[t][2]);
  for (Tri& t : insideOut.triangles) std::swap(t[1], t[2]);
  const Volume ref = vox(g, {meshObj(good)}, Model::Distance);
  for (const TriangleMesh* m : {&flipped, &insideOut}) {
    const auto s = std::make_shared<MeshShape>(*m, MeshSolid::Auto, 1.0);
    EXPECT_TRUE(s->analysis().closed);
    EXPECT_GT(s->analysis().flipped, 0u);
    EXPECT_LE(maxDiffU8(vox(g, {shapeObj("mesh", s)}, Model::Distance), ref), 1);
  }
}

TEST(MeshSign, NestedShellsAreOneSolidAndInternalFacesDropped) {
  // A box inside a box, both outward: w = 2 inside the inner one, so its
  // faces bound nothing and the result is the outer box.
  TriangleMesh m = boxMesh(kLo, kHi);
  const TriangleMesh inner = boxMesh(kLo + Vec3(3), kHi - Vec3(3));
  for (const Vec3& v : inner.vertices) m.vertices.push_back(v);
  for (const Tri& t : inner.triangles) m.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  const auto s = std::make_shared<MeshShape>(m, MeshSolid::Auto, 1.0);
  EXPECT_EQ(s->analysis().components, 2u);
  EXPECT_EQ(s->analysis().internal, 12u);
  const Grid g = cube(20);
  EXPECT_EQ(maxDiffU8(vox(g, {shapeObj("mesh", s)}, Model::Distance),
                      vox(g, {meshObj(boxMesh(kLo, kHi))}, Model::Distance)),
            0);
  // An inward inner box is a cavity: kept.
  TriangleMesh cavity = boxMesh(kLo, kHi);
  for (const Vec3& v : inner.vertices) cavity.vertices.push_back(v);
  for (const Tri& t : inner.triangles) cavity.triangles.push_back({t[0] + 8, t[2] + 8, t[1] + 8});
  const MeshShape c(cavity, MeshSolid::Auto, 1.0);
  EXPECT_EQ(c.analysis().internal, 0u);
  EXPECT_GT(c.signedDistance(0.5 * (kLo + kHi)), 0.0);
}

// The BVH and the feature tables are built on the first query that needs
// them: a first query from many threads at once sees the same tables as a
// serial one, and a repaired mesh's tables (from the orientation's half-edges,
// renumbered for the flipped triangles) equal those of the mesh that needed no
// repair, bit for bit.
TEST(MeshLazy, FirstQueriesFromManyThreadsAndRepairedMeshesGiveTheSameAnswers) {
  const TriangleMesh good = sphereMesh(Vec3(10.1, 9.7, 10.3), 6.2, 24, 12);
  TriangleMesh flipped = good;
  for (std::size_t t = 0; t < flipped.triangles.size(); t += 3)
    std::swap(flipped.triangles[t][1], flipped.triangles[t][2]);
  std::vector<Vec3> points;
  for (int i = 0; i < 4000; ++i)
    points.push_back(Vec3(2.0 + 0.0041 * i, 3.0 + 0.0029 * (i % 1000), 4.0 + 0.011 * (i % 97)));
  auto answers = [&](const MeshShape& s, bool parallel) {
    std::vector<double> d(points.size());
    std::vector<EntityHit> e(points.size());
    auto one = [&](std::size_t i) {
      d[i] = s.signedDistance(points[i]);
      e[i] = s.nearestEntity(points[i]);
    };
    if (parallel)
      tbb::parallel_for(std::size_t(0), points.size(), one);
    else
      for (std::size_t i = 0; i < points.size(); ++i) one(i);
    return std::make_pair(d, e);
  };
  const MeshShape serial(good, MeshSolid::Auto, 1.0), concurrent(good, MeshSolid::Auto, 1.0),
      repaired(flipped, MeshSolid::Auto, 1.0);
  ASSERT_GT(repaired.analysis().flipped, 0u);
  const auto a = answers(serial, false), b = answers(concurrent, true), c = answers(repaired, true);
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(a.first[i], b.first[i]) << i;
    ASSERT_EQ(a.first[i], c.first[i]) << i;
    ASSERT_EQ(a.second[i].classIndex, c.second[i].classIndex) << i;
    ASSERT_EQ(a.second[i].distance, c.second[i].distance) << i;
  }
  EXPECT_EQ(serial.entityClasses(), repaired.entityClasses());
  EXPECT_EQ(serial.bvh().nodeCount(), concurrent.bvh().nodeCount());
  EXPECT_EQ(serial.analysis().area, repaired.analysis().area);
}

// ---------------------------------------------------------------- shells

TEST(MeshShell, AnOpenSheetIsAShellOfTheGivenThickness) {
  TriangleMesh sheet;
  sheet.vertices = {{3, 3, 10.3}, {17, 3, 10.3}, {17, 17, 10.3}, {3, 17, 10.3}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  const auto s = std::make_shared<MeshShape>(sheet, MeshSolid::Auto, 2.0);
  EXPECT_FALSE(s->solid());  // a flat sheet encloses nothing
  EXPECT_NEAR(s->analysis().enclosure, 0.0, 1e-9);
  const Grid g = cube(20);
  const auto plate = std::make_shared<Polygon>(sheet.vertices, 2.0);
  for (Model model : {Model::Distance, Model::Point, Model::Paper}) {
    SCOPED_TRACE(std::string(modelName(model)));
    const Volume a = vox(g, {shapeObj("mesh", s)}, model);
    const Volume b = vox(g, {shapeObj("polygon", plate)}, model);
    // Away from the rim the shell is the plate (slab) exactly.
    int worst = 0;
    for (std::int64_t k = 0; k < 20; ++k)
      for (std::int64_t j = 7; j <= 13; ++j)
        for (std::int64_t i = 7; i <= 13; ++i)
          worst = std::max(
              worst, std::abs(int(a.data()[g.linear(i, j, k)]) - int(b.data()[g.linear(i, j, k)])));
    EXPECT_LE(worst, 1);
  }
  EXPECT_THROW(vox(g, {shapeObj("mesh", s)}, Model::Exact), Error);
}

TEST(MeshShell, WallsThinnerThanAVoxelKeepTheirFilteredMass) {
  TriangleMesh sheet;
  sheet.vertices = {{2, 2, 10.0}, {18, 2, 10.0}, {18, 18, 10.0}, {2, 18, 10.0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  const Grid g = cube(20);
  const auto shell = std::make_shared<MeshShape>(sheet, MeshSolid::Shell, 0.3);
  // Paper model: the slab table of the wall, Eq. 1's filtered mass. With
  // Bartlett R = 3 a plate of thickness t holds about t * p(0) = t / 3 at
  // its centre, and t per unit area in all.
  VoxelizeOptions opt;
  opt.dtype = DType::Float32;
  opt.model = Model::Paper;
  const VoxelizeResult r = voxelize(g, {shapeObj("mesh", shell)}, opt);
  EXPECT_NEAR(r.volume.density(10, 10, 10), 0.3 / 3, 0.01);
  double column = 0;
  for (std::int64_t k = 0; k < 20; ++k) column += r.volume.density(10, 10, k);
  EXPECT_NEAR(column, 0.3, 0.01);
  // Its own threshold (recorded in the header) finds it.
  EXPECT_LT(r.objects[0].surfaceDensity, r.volume.density(10, 10, 10));
  EXPECT_GT(r.objects[0].surfaceDensity, 0.0);
  // Distance model: the wall's faces are the 0.5 level, so it never vanishes.
  opt.model = Model::Distance;
  EXPECT_GT(voxelize(g, {shapeObj("mesh", shell)}, opt).volume.density(10, 10, 10), 0.5);
  // A thin closed wall (a solid 0.3 thick) under the exact model: Eq. 1's
  // filtered mass, below the 0.5 threshold but not zero.
  // (One voxel, through ObjectDensity: the model integrates Eq. 1 there.)
  const Object wall = meshObj(boxMesh(Vec3(-4, -4, 5.85), Vec3(16, 16, 6.15)));
  const ObjectDensity exact(wall, Model::Exact, Eq1Tables::forFilter(Filter(FilterSpec{})), 1.0);
  EXPECT_NEAR(exact.at(Vec3(6, 6, 6)), 0.3 / 3, 0.01);
}

// ---------------------------------------------------------------- threads, scene

TEST(MeshThreads, OutputIsIdenticalForOneAndTwoThreads) {
  const Grid g = cube(32);
  TriangleMesh m = sphereMesh(Vec3(15.3, 16.2, 15.8), 11.0, 40, 20);
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 40);  // with a hole
  for (Model model : {Model::Distance, Model::Paper, Model::Point}) {
    SCOPED_TRACE(std::string(modelName(model)));
    const Volume a = vox(g, {meshObj(m)}, model, 1);
    const Volume b = vox(g, {meshObj(m)}, model, 2);
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.byteSize()), 0);
  }
}

TEST(MeshScene, MeshObjectsLoadTransformAndReportProblems) {
  const TempDir dir;
  TriangleMesh box = boxMesh(Vec3(0), Vec3(2));
  box.vertices.push_back(Vec3(1, 0, 0));
  box.triangles.push_back({0, 1, 8});  // degenerate
  writeFile(dir / "box.off", offText(box));
  const std::string scene = R"({ "grid": { "dims": [20, 20, 20] }, "objects": [
      { "type": "mesh", "file": "box.off", "scale": 3, "translate": [5, 6, 4] } ] })";
  writeFile(dir / "scene.json", scene);
  const Scene s = loadScene(dir / "scene.json");
  ASSERT_EQ(s.objects.size(), 1u);
  ASSERT_EQ(s.objectInfo[0].warnings.size(), 1u);
  EXPECT_NE(s.objectInfo[0].warnings[0].find("skipped 1 degenerate triangle"), std::string::npos);
  // Scale 3 about the file's origin, then translate: [0, 6] + t (docs/INTERFACE.md "Scene file").
  const Aabb b = s.objects[0].shape->bounds();
  EXPECT_NEAR(b.lo.x, 5.0, 1e-12);
  EXPECT_NEAR(b.hi.y, 12.0, 1e-12);
  EXPECT_NEAR(b.hi.z, 10.0, 1e-12);
  const Volume v = voxelize(s.grid, s.objects, {}).volume;
  const Volume ref = vox(
      s.grid,
      {shapeObj("box", std::make_shared<Box>(Box::fromMinMax(Vec3(5, 6, 4), Vec3(11, 12, 10))))},
      Model::Distance);
  EXPECT_LE(maxDiffU8(v, ref), 1);

  // world = translate + R(rotate) * (scale * v): the file's corner (2, 0, 0)
  // scales to (4, 0, 0), turns 90 degrees about z to (0, 4, 0), then moves by t;
  // an explicit pivot still wins.
  const auto boundsOf = [&](const std::string& obj) {
    writeFile(dir / "t.json", R"({ "grid": { "dims": [8, 8, 8] }, "objects": [ )" + obj + "] }");
    return loadScene(dir / "t.json").objects[0].shape->bounds();
  };
  const Aabb r = boundsOf(
      R"({"type": "mesh", "file": "box.off", "scale": 2, "rotate": [0, 0, 90], "translate": [10, 0, 1]})");
  EXPECT_NEAR(r.lo.x, 6.0, 1e-9);
  EXPECT_NEAR(r.hi.x, 10.0, 1e-9);
  EXPECT_NEAR(r.lo.y, 0.0, 1e-9);
  EXPECT_NEAR(r.hi.y, 4.0, 1e-9);
  EXPECT_NEAR(r.lo.z, 1.0, 1e-9);
  const Aabb p = boundsOf(R"({"type": "mesh", "file": "box.off", "scale": 2, "pivot": [1, 1, 1]})");
  EXPECT_NEAR(p.lo.x, -1.0, 1e-9);
  EXPECT_NEAR(p.hi.x, 3.0, 1e-9);

  auto bad = [&](const std::string& obj) {
    writeFile(dir / "bad.json", R"({ "grid": { "dims": [8, 8, 8] }, "objects": [ )" + obj + "] }");
    return errorOf([&] { loadScene(dir / "bad.json"); });
  };
  EXPECT_NE(bad(R"({"type": "mesh", "file": "nope.off"})").find("objects[0].file: "),
            std::string::npos);
  EXPECT_NE(bad(R"({"type": "mesh", "file": "box.off", "solid": "maybe"})")
                .find("objects[0].solid: must be true, false or \"auto\""),
            std::string::npos);
  EXPECT_NE(bad(R"({"type": "mesh", "file": "box.off", "colour": 1})").find("unknown key"),
            std::string::npos);
  EXPECT_NE(bad(R"({"type": "mesh", "file": "box.off", "thickness": -1})").find("thickness"),
            std::string::npos);
}

TEST(MeshScene, ShortcutFitsTheGridToTheBoundsPlusTheMargin) {
  const TempDir dir;
  writeFile(dir / "box.obj", objText(boxMesh(Vec3(0, 0, 0), Vec3(10, 5, 2))));
  MeshSceneOptions o;
  o.res = 40;
  const Scene s = meshScene(dir / "box.obj", o);
  // h = 10 / 40; margin ceil(3 + 0.5) + 1 = 5 voxels (Auto reserves half a shell voxel).
  EXPECT_DOUBLE_EQ(s.grid.spacing.x, 0.25);
  EXPECT_EQ(s.grid.dims[0], 40 + 1 + 2 * 5);
  EXPECT_EQ(s.grid.dims[1], 20 + 1 + 2 * 5);
  EXPECT_EQ(s.grid.dims[2], 8 + 1 + 2 * 5);
  EXPECT_DOUBLE_EQ(s.grid.origin.x, -1.25);
  o.res.reset();
  EXPECT_NE(errorOf([&] { meshScene(dir / "box.obj", o); }).find("--res N or --spacing S"),
            std::string::npos);
  o.spacing = 1e-9;
  EXPECT_NE(errorOf([&] { meshScene(dir / "box.obj", o); }).find("voxels along x"),
            std::string::npos);
}

// ---------------------------------------------------------------- CLI

#ifdef VOLSAMPLE_CLI
using test::CliRun;
CliRun cli(const TempDir& dir, const std::string& args) { return test::runCli(dir, args); }

TEST(MeshCli, VoxelizesAMeshFileWithoutAScene) {
  const TempDir dir;
  writeFile(dir / "box.stl", stlBinary(boxMesh(Vec3(0), Vec3(4, 3, 2))));
  const CliRun r = cli(dir, "voxelize box.stl --res 16 -o box.nrrd");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Volume v = readVolume((dir / "box.nrrd").string());
  EXPECT_EQ(v.grid().dims[0], 16 + 1 + 2 * 5);
  EXPECT_EQ(v.metadata().at("volsample_object0_type"), "mesh");
  EXPECT_EQ(v.density(v.grid().dims[0] / 2, v.grid().dims[1] / 2, v.grid().dims[2] / 2), 1.0);
  EXPECT_EQ(v.density(0, 0, 0), 0.0);
  // --spacing and --solid false give a shell.
  const CliRun s = cli(dir, "voxelize box.stl --spacing 0.25 --solid false -o shell.nrrd");
  ASSERT_EQ(s.rc, 0) << s.err;
  const Volume sh = readVolume((dir / "shell.nrrd").string());
  EXPECT_EQ(sh.density(sh.grid().dims[0] / 2, sh.grid().dims[1] / 2, sh.grid().dims[2] / 2), 0.0);
}

TEST(MeshCli, BadMeshInputFailsWithOneLineAndNoOutput) {
  const TempDir dir;
  writeFile(dir / "nan.off", "OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n");
  writeFile(dir / "empty.stl", "");
  writeFile(dir / "ok.off", offText(boxMesh(Vec3(0), Vec3(1))));
  writeFile(dir / "s.json", R"({"grid": {"dims": [4, 4, 4]}, "objects": []})");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"voxelize nan.off --res 8 -o o.nrrd", "nan.off: vertex 2 has a non-finite coordinate"},
      {"voxelize empty.stl --res 8 -o o.nrrd", "empty.stl: empty file"},
      {"voxelize missing.obj --res 8 -o o.nrrd", "missing.obj: cannot open mesh file"},
      {"voxelize ok.off -o o.nrrd", "ok.off: a mesh needs exactly one of --res N or --spacing S"},
      {"voxelize ok.off --res 100000 -o o.nrrd", "--res must be between 1 and"},
      {"voxelize ok.off --res 0 -o o.nrrd", "--res"},
      {"voxelize s.json --res 8 -o o.nrrd", "apply to mesh files only"},
  };
  for (const auto& [args, want] : cases) {
    SCOPED_TRACE(args);
    const CliRun r = cli(dir, args);
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("volsample: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "o.nrrd"));
  }
}

TEST(MeshCli, DegenerateTrianglesAreAWarning) {
  const TempDir dir;
  TriangleMesh box = boxMesh(Vec3(0), Vec3(1));
  box.triangles.push_back({0, 0, 1});
  writeFile(dir / "box.off", offText(box));
  const CliRun r = cli(dir, "voxelize box.off --res 8 -o o.nrrd");
  EXPECT_EQ(r.rc, 0);
  EXPECT_EQ(r.err, "volsample: warning: box.off: skipped 1 degenerate triangle\n");
  EXPECT_EQ(cli(dir, "voxelize box.off --res 8 -o o.nrrd -q").err, "");
}
#endif

}  // namespace
}  // namespace vs
