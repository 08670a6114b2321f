// Triangle meshes: the indexed triangle list that mesh files are read into.
//
// loadMesh() reads OBJ, STL (ASCII and binary), PLY, OFF, glTF and the other
// formats assimp knows, applies the file's node transforms, fan-triangulates
// polygons and joins vertices at identical positions, so that triangles that
// share a corner share its index (edges are then shared, which the sign and
// the paper model's edge entities rely on). Bad input is an error that names
// the file (see docs/MESHES.md for the policy):
//   - unreadable, empty or truncated files, no triangles: error;
//   - a NaN or infinite coordinate: error naming the vertex index;
//   - degenerate triangles (two corners at one position, or zero area):
//     skipped and counted in MeshReport::degenerate (the CLI warns);
//   - duplicate triangles (the same three corners): all but the first skipped.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  Aabb bounds() const;
  /// Applies world = f(local) to every vertex.
  template <class F>
  void transform(F&& f) {
    for (Vec3& v : vertices) v = f(v);
  }
};

/// What loading and cleaning found (for warnings and tests).
struct MeshReport {
  std::size_t inputVertices = 0;   // before joining
  std::size_t inputTriangles = 0;  // after triangulation
  std::size_t degenerate = 0;      // skipped triangles
  std::size_t duplicate = 0;       // skipped repeats of a triangle (same corners, any order)
  std::size_t joinedVertices = 0;  // vertices merged into an earlier one at the same position
};

/// The report's non-fatal problems as warning lines ("<file>: skipped 3 degenerate triangles").
std::vector<std::string> meshWarnings(const std::string& file, const MeshReport& report);

/// Reads a mesh file. Throws vs::Error "<file>: <problem>".
TriangleMesh loadMesh(const std::filesystem::path& path, MeshReport* report = nullptr);

/// Validates and cleans raw triangles: NaN/inf vertex -> vs::Error naming `source`
/// and the vertex index; out-of-range index -> vs::Error; joins identical
/// positions; drops degenerate triangles (counted). Throws when none is left.
TriangleMesh cleanMesh(std::vector<Vec3> vertices,
                       const std::vector<std::array<std::uint32_t, 3>>& triangles,
                       const std::string& source, MeshReport* report = nullptr);

}  // namespace vs
