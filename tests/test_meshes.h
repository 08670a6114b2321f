// Meshes made in code for the mesh tests and benchmarks (tests/mesh_test.cpp,
// bench/mesh_bench.cpp), so neither needs a file.
#pragma once

#include <cmath>
#include <cstdint>

#include "volsample/core/math.h"
#include "volsample/mesh/mesh.h"

namespace vs::test {

inline TriangleMesh boxMesh(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
  // Outward, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// A latitude/longitude sphere with its vertices on the sphere.
inline TriangleMesh sphereMesh(const Vec3& c, double r, int nLon, int nLat) {
  TriangleMesh m;
  m.vertices.push_back(c + Vec3(0, 0, r));
  for (int i = 1; i < nLat; ++i) {
    const double th = kPi * i / nLat;
    for (int j = 0; j < nLon; ++j) {
      const double ph = 2 * kPi * j / nLon;
      m.vertices.push_back(
          c + r * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  m.vertices.push_back(c - Vec3(0, 0, r));
  auto at = [&](int ring, int j) { return std::uint32_t(1 + (ring - 1) * nLon + (j % nLon)); };
  const std::uint32_t south = std::uint32_t(m.vertices.size() - 1);
  for (int j = 0; j < nLon; ++j) m.triangles.push_back({0, at(1, j), at(1, j + 1)});
  for (int i = 1; i + 1 < nLat; ++i)
    for (int j = 0; j < nLon; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  for (int j = 0; j < nLon; ++j)
    m.triangles.push_back({at(nLat - 1, j), south, at(nLat - 1, j + 1)});
  return m;
}

}  // namespace vs::test
