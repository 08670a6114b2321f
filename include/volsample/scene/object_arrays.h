// Scene objects that stand for many: arrays of spheres or capsules (inline or
// from a file) and strut lattices. Each expands, while the scene is read, into
// ordinary top-level `sphere` and `segment` objects, which the voxelizer and
// the renderer then find through their object indexes (voxelize/object_bins.h,
// render/object_bvh.h).
//
// Inputs (docs/SCENE.md#many-objects has every key):
//   - "spheres": {"centers": [[x, y, z], ...], "radii": [...] | "radius": r}
//     or {"file": F}: F is .xyz or .pdb (atoms, per-element van der Waals
//     radii, Bondi 1964), .csv (rows x, y, z[, r]) or .npy ((n, 3) or (n, 4)
//     float32/float64);
//   - "capsules": {"a": [...], "b": [...], "radii" | "radius"} or {"file": F}:
//     .csv rows ax, ay, az, bx, by, bz[, r], or .npy (n, 6) / (n, 7);
//   - "lattice": a unit cell of struts ("cubic", "bcc", "fcc", "octet") tiled
//     over "cells" from "origin", or over an object's bounds and kept where
//     both ends of a strut lie inside it ("clip").
// Errors name the key and the array index, or the file and its row.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "volsample/core/json_at.h"
#include "volsample/core/math.h"
#include "volsample/models/object.h"

namespace vs {

/// The array types above, in the order the docs list them.
const std::vector<std::string>& objectArrayTypes();
/// Whether a scene "type" is one of them.
bool isObjectArrayType(const std::string& type);

struct ObjectArrayContext {
  std::filesystem::path baseDir;  // relative files resolve against it
  /// Parses one ordinary scene object (a lattice's "clip").
  std::function<Object(const JsonAt&)> parseObject;
  /// Checks a "material" as on any scene object; shared by all the objects.
  std::function<nlohmann::json(const JsonAt&)> parseMaterial;
};

/// Appends the objects `n` stands for to `out` and returns their shared
/// checked "material" (null when absent), for the scene's SceneObjectInfo. Throws
/// vs::Error naming the key, the array index or the file row.
nlohmann::json expandObjectArray(const JsonAt& n, const ObjectArrayContext& context,
                                 std::vector<Object>& out);

struct SphereList {
  std::vector<Vec3> centers;
  std::vector<double> radii;
  std::vector<std::string> elements;  // atoms only (.xyz, .pdb)
};

/// Reads spheres from .xyz, .pdb, .csv or .npy (see above). `radius` > 0
/// gives every sphere that radius (required for 3-column files).
SphereList readSphereFile(const std::filesystem::path& file, double radius);

struct CapsuleList {
  std::vector<Vec3> a, b;
  std::vector<double> radii;
};

/// Reads capsules from .csv or .npy (see above).
CapsuleList readCapsuleFile(const std::filesystem::path& file, double radius);

/// The van der Waals radius (angstroms, Bondi 1964) of an element symbol
/// (case-insensitive), or 0 when unknown.
double vanDerWaalsRadius(const std::string& element);

/// The struts of a unit cell ("cubic", "bcc", "fcc", "octet") tiled over
/// `cells` cells of `cellSize` from `origin`, each shared strut once, in a
/// fixed order (cells in z, y, x order). Throws vs::Error for an unknown cell.
std::vector<std::pair<Vec3, Vec3>> latticeStruts(const std::string& cell, const Vec3& origin,
                                                 const Vec3& cellSize,
                                                 const std::array<std::int64_t, 3>& cells);

}  // namespace vs
