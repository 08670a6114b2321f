// The mesh shortcut of `volsample voxelize MESH --res N | --spacing S`: a
// scene of one mesh object on a grid fitted to it (docs/MESHES.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "volsample/filters/filter.h"
#include "volsample/mesh/mesh.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/scene.h"

namespace vs {

struct MeshSceneOptions {
  std::optional<int> res;         // voxel spacings along the longest side of the bounds
  std::optional<double> spacing;  // or the voxel size (world units)
  FilterSpec filter;              // its radius sets the margin
  MeshSolid solid = MeshSolid::Auto;
  std::optional<double> thickness;  // shells; default one voxel
  /// A given grid instead of a fitted one (`--like FILE`): then neither res
  /// nor spacing, and the default thickness is its voxel unit.
  std::optional<Grid> grid;
};

/// Loads the mesh and fits the grid: the bounds plus a margin of ceil(R) + 1
/// voxels (R the filter radius; shells add half their thickness) on each
/// side, voxel centres at the margin's start. Throws vs::Error naming the
/// file or the option on bad input.
Scene meshScene(const std::filesystem::path& file, const MeshSceneOptions& options);

/// The same for a mesh already in memory (Python's voxelize_mesh((vertices,
/// faces))): `mesh` must be clean (cleanMesh), `name` names it in messages and
/// is the object's name, `report` (optional) gives the cleaning's warnings.
Scene meshScene(TriangleMesh mesh, const std::string& name, const MeshSceneOptions& options,
                const MeshReport* report = nullptr);

/// True when `path` looks like a mesh file rather than a scene (not .json).
bool isMeshPath(const std::filesystem::path& path);

}  // namespace vs
