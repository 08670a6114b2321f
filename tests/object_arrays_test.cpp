// Scene arrays (object_arrays.h): spheres and capsules inline and from .xyz,
// .pdb, .csv and .npy files, lattices and their cells, and errors that name
// the key, the element or the file's row.
#include "volsample/scene/object_arrays.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "volsample/core/error.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"

namespace vs {
namespace {

namespace fs = std::filesystem;

fs::path tempDir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("volsample-arrays-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

fs::path writeFile(const std::string& name, const std::string& text) {
  const fs::path p = tempDir() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string scene(const std::string& object) {
  return R"({ "grid": { "dims": [32, 32, 32] }, "objects": [ )" + object + " ] }";
}

Scene parse(const std::string& object) { return parseScene(scene(object), "s.json", tempDir()); }

std::string errorOf(const std::string& object) {
  try {
    parse(object);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

const Sphere& sphereAt(const Scene& s, std::size_t i) {
  return dynamic_cast<const Sphere&>(*s.objects.at(i).shape);
}

TEST(ObjectArrays, InlineSpheresAndCapsules) {
  const Scene s = parse(R"({ "type": "spheres", "name": "atoms", "material": {"color": [1, 0, 0]},
                            "centers": [[1, 2, 3], [4, 5, 6], [7, 8, 9]], "radii": [1, 2, 3] },
                          { "type": "sphere", "center": [16, 16, 16], "radius": 4 },
                          { "type": "capsules", "a": [[0, 0, 0], [1, 1, 1]], "b": [[5, 0, 0], [1, 6, 1]],
                            "radius": 0.5 })");
  ASSERT_EQ(s.objects.size(), 6u);
  EXPECT_EQ(s.objects[1].type, "sphere");
  EXPECT_EQ(s.objects[1].name, "atoms");
  EXPECT_EQ(s.objectInfo[2].material["color"][0], 1);
  EXPECT_EQ(sphereAt(s, 2).center(), Vec3(7, 8, 9));
  EXPECT_EQ(sphereAt(s, 2).radius(), 3.0);
  EXPECT_EQ(sphereAt(s, 3).radius(), 4.0);
  const auto& c = dynamic_cast<const Capsule&>(*s.objects[5].shape);
  EXPECT_EQ(s.objects[5].type, "segment");
  EXPECT_EQ(c.a(), Vec3(1, 1, 1));
  EXPECT_NEAR(c.length(), 5.0, 1e-12);
  EXPECT_EQ(c.radius(), 0.5);
}

TEST(ObjectArrays, ErrorsNameTheKeyAndTheElement) {
  EXPECT_EQ(errorOf(R"({ "type": "spheres", "centers": [[1, 2, 3], [4, 5]], "radius": 1 })"),
            "s.json: objects[0].centers[1]: must be an array of 3 numbers, got [4,5]");
  EXPECT_EQ(errorOf(R"({ "type": "spheres", "centers": [[1, 2, 3]], "radii": [1, 2] })"),
            "s.json: objects[0].radii: has 2 entries but centers has 1");
  EXPECT_EQ(
      errorOf(R"({ "type": "spheres", "centers": [[1, 2, 3], [1, 2, 3]], "radii": [1, -2] })"),
      "s.json: objects[0].radii[1]: must be positive (got -2)");
  EXPECT_NE(errorOf(R"({ "type": "spheres", "centers": [[1, 2, 3]] })").find("needs radii"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({ "type": "spheres", "centers": [], "radius": 1, "rotate": [1, 2, 3] })")
                .find("objects[0].rotate: unknown key"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({ "type": "csg", "op": "union", "children": [
                          { "type": "spheres", "centers": [], "radius": 1 } ] })")
                .find("may only appear in the top-level objects list"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({ "type": "lattice", "cell": "hexagonal", "cell_size": 4, "radius": 1,
                         "cells": [1, 1, 1] })")
                .find("objects[0].cell: unknown lattice cell 'hexagonal'"),
            std::string::npos);
}

TEST(ObjectArrays, SphereFiles) {
  writeFile("a.xyz", "3\nwater and a carbon\nO 0 0 0\nH 0.96 0 0\nc 1 2 3\n");
  writeFile("a.pdb",
            "HEADER    TEST\n"
            "ATOM      1  N   GLY A   1      11.104   6.134  -6.504  1.00  0.00           N\n"
            "ATOM      2  CA  GLY A   1      11.639   6.071  -5.147  1.00  0.00\n"
            "HETATM    3 FE   HEM A   2       1.000   2.000   3.000  1.00  0.00          FE\n"
            "END\n");
  writeFile("a.csv", "x,y,z,r\n1,2,3,0.5\n# a comment\n\n4, 5, 6, 1.5\n");
  Scene s = parse(R"({ "type": "spheres", "file": "a.xyz" })");
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(sphereAt(s, 0).radius(), 1.52);  // oxygen, Bondi
  EXPECT_EQ(sphereAt(s, 1).radius(), 1.20);
  EXPECT_EQ(sphereAt(s, 2).radius(), 1.70);  // element symbols are case-insensitive
  s = parse(R"({ "type": "spheres", "file": "a.pdb", "radius_scale": 0.5 })");
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(sphereAt(s, 0).center(), Vec3(11.104, 6.134, -6.504));
  EXPECT_EQ(sphereAt(s, 0).radius(), 0.5 * 1.55);
  EXPECT_EQ(sphereAt(s, 1).radius(), 0.5 * 1.70);  // no element column: the atom name's C
  EXPECT_EQ(sphereAt(s, 2).radius(), 0.5 * 1.94);
  s = parse(R"({ "type": "spheres", "file": "a.csv" })");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(sphereAt(s, 1).center(), Vec3(4, 5, 6));
  EXPECT_EQ(sphereAt(s, 1).radius(), 1.5);

  // .npy: float64 (n, 4) and float32 (n, 3) with a radius.
  const auto npy = [](const std::string& descr, int cols, const std::string& body, int rows) {
    std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" +
                         std::to_string(rows) + ", " + std::to_string(cols) + "), }";
    while ((10 + header.size() + 1) % 64) header += ' ';
    header += '\n';
    std::string out = "\x93NUMPY";
    out += char(1), out += char(0);
    out += char(header.size() & 0xff), out += char(header.size() >> 8);
    return out + header + body;
  };
  const double d[8] = {1, 2, 3, 0.25, 5, 6, 7, 0.75};
  writeFile("a.npy", npy("<f8", 4, std::string(reinterpret_cast<const char*>(d), sizeof d), 2));
  s = parse(R"({ "type": "spheres", "file": "a.npy" })");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(sphereAt(s, 1).center(), Vec3(5, 6, 7));
  EXPECT_EQ(sphereAt(s, 1).radius(), 0.75);
  const float f[3] = {9, 8, 7};
  writeFile("b.npy", npy("<f4", 3, std::string(reinterpret_cast<const char*>(f), sizeof f), 1));
  s = parse(R"({ "type": "spheres", "file": "b.npy", "radius": 2 })");
  EXPECT_EQ(sphereAt(s, 0).center(), Vec3(9, 8, 7));
  EXPECT_EQ(sphereAt(s, 0).radius(), 2.0);
  EXPECT_NE(errorOf(R"({ "type": "spheres", "file": "b.npy" })").find("shape must be (n, 4)"),
            std::string::npos);
}

TEST(ObjectArrays, FileErrorsNameTheRow) {
  writeFile("bad.csv", "1,2,3,1\n1,2,x,1\n");
  writeFile("bad.xyz", "2\n\nC 0 0 0\nXx 1 1 1\n");
  writeFile("count.xyz", "3\n\nC 0 0 0\n");
  writeFile("caps.csv", "0,0,0,1,1,1,0.5\n1,2,3\n");
  const std::string dir = tempDir().string();
  EXPECT_EQ(errorOf(R"({ "type": "spheres", "file": "bad.csv" })"),
            "s.json: objects[0].file: " + dir +
                "/bad.csv:2: expected 4 numbers (x, y, z, radius), got '1,2,x,1'");
  EXPECT_EQ(errorOf(R"({ "type": "spheres", "file": "bad.xyz" })"),
            "s.json: objects[0].file: " + dir +
                "/bad.xyz:4: unknown element 'Xx' (no van der Waals radius; give \"radius\")");
  EXPECT_NE(errorOf(R"({ "type": "spheres", "file": "count.xyz" })").find("says 3 atoms"),
            std::string::npos);
  EXPECT_EQ(errorOf(R"({ "type": "capsules", "file": "caps.csv" })"),
            "s.json: objects[0].file: " + dir +
                "/caps.csv:2: expected 7 numbers (ax, ay, az, bx, by, bz, radius), got '1,2,3'");
  EXPECT_NE(errorOf(R"({ "type": "spheres", "file": "nothere.csv" })").find("cannot open"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({ "type": "spheres", "file": "a.txt" })").find("unknown sphere file"),
            std::string::npos);
}

TEST(ObjectArrays, LatticeCellsShareTheirStruts) {
  // Struts of n^3 cells, each shared strut once.
  const auto count = [](const std::string& cell, std::int64_t n) {
    return latticeStruts(cell, Vec3(0.0), Vec3(1.0), {n, n, n}).size();
  };
  const std::size_t edges2 = 3 * 2 * 3 * 3;  // the edges of a 3^3-node grid
  EXPECT_EQ(count("cubic", 1), 12u);
  EXPECT_EQ(count("cubic", 2), edges2);
  EXPECT_EQ(count("bcc", 1), 20u);
  EXPECT_EQ(count("bcc", 2), edges2 + 8 * 8);
  EXPECT_EQ(count("fcc", 1), 24u);
  EXPECT_EQ(count("fcc", 2), 8 * 24 - 12 * 4u);  // 12 inner faces shared
  EXPECT_EQ(count("octet", 1), 36u);
  EXPECT_EQ(count("bcc", 20), 3u * 20 * 21 * 21 + 8u * 8000);
  // Every octet strut has the length of half a face diagonal.
  for (const auto& [a, b] : latticeStruts("octet", Vec3(1.0), Vec3(2.0), {2, 1, 1}))
    EXPECT_NEAR(glm::length(b - a), std::sqrt(2.0), 1e-12);

  const Scene s =
      parse(R"({ "type": "lattice", "cell": "bcc", "cell_size": [4, 4, 6], "radius": 0.5,
                            "cells": [2, 1, 1], "origin": [4, 4, 4] })");
  EXPECT_EQ(s.objects.size(),
            20u + 16u);  // the edges of 3 x 2 x 2 nodes, 8 half-diagonals per cell
  const auto& first = dynamic_cast<const Capsule&>(*s.objects[0].shape);
  EXPECT_EQ(first.a(), Vec3(4, 4, 4));
  EXPECT_EQ(first.radius(), 0.5);
  // Clipped by a sphere: only struts with both ends inside it.
  const Scene c = parse(R"({ "type": "lattice", "cell": "cubic", "cell_size": 2, "radius": 0.3,
                            "clip": { "type": "sphere", "center": [16, 16, 16], "radius": 5 } })");
  ASSERT_FALSE(c.objects.empty());
  for (const Object& o : c.objects) {
    const auto& k = dynamic_cast<const Capsule&>(*o.shape);
    EXPECT_LE(glm::length(k.a() - Vec3(16.0)), 5.0 + 1e-9);
    EXPECT_LE(glm::length(k.b() - Vec3(16.0)), 5.0 + 1e-9);
  }
}

}  // namespace
}  // namespace vs
