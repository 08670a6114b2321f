// Python arguments to library inputs, with the GIL held: scenes, meshes,
// regions and option values. Every bad value throws vs::Error (raised as
// volsample.Error) whose message names the argument.
#pragma once

#include <pybind11/pybind11.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/mesh/mesh.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_python {

namespace py = pybind11;

/// A scene argument, converted with the GIL held and parsed later without it
/// (parsing reads mesh and volume files).
struct SceneSource {
  std::string name;                            // the path as given, or "scene" (prefixes errors)
  std::shared_ptr<const nlohmann::json> json;  // a dict, converted without text
  std::optional<std::string> text;             // JSON text given as a string
  std::filesystem::path path;                  // else the scene file
  std::filesystem::path baseDir;               // relative paths in text resolve here (the cwd)

  vs::Scene load() const;
};

/// A dict in the scene-file format (converted to JSON in C++ as json.dumps
/// would write it: numpy scalars and arrays become numbers and lists, paths
/// strings), JSON text starting with '{', or a path.
SceneSource sceneSource(const py::object& scene);

/// A file-system path (str, bytes or os.PathLike).
std::filesystem::path pathArg(const py::object& path, const char* what);

/// None or a string / a real number / an integer.
std::optional<std::string> optString(const py::object& value, const char* what);
std::optional<double> optNumber(const py::object& value, const char* what);
std::optional<int> optInt(const py::object& value, const char* what);
int threadsArg(const py::object& value);  // None = 0 (all cores); must be >= 0

/// solid=None/"auto", True/"solid" or False/"shell" (a mesh's inside/outside).
vs::MeshSolid solidArg(const py::object& solid);

/// The keywords that override a scene's voxelization settings (model, dtype,
/// filter, radius, sigma, threads), as the CLI's options do: their types are
/// checked here (errors name the keyword), names parsed by the registries;
/// vs::applyOverrides / vs::voxelizeOptions apply them (scene/overrides.h).
vs::SceneOverrides overridesArg(const py::object& model, const py::object& dtype,
                                const py::object& filter, const py::object& radius,
                                const py::object& sigma, const py::object& threads);

/// region=((i0, j0, k0), (i1, j1, k1)) or (i0, j0, k0, i1, j1, k1): integers.
std::optional<vs::IndexBox> regionArg(const py::object& region);

/// A mesh in memory before cleaning: (vertices, faces) arrays, a meshio.Mesh
/// (points, cells_dict["triangle"]) or an object with .vertices and .faces.
struct RawMesh {
  std::vector<vs::Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};
RawMesh meshArrays(const py::object& mesh);

/// Whether `mesh` names a file (str, bytes, os.PathLike) rather than arrays.
bool isPathLike(const py::object& value);

/// Issues each line as a Python UserWarning.
void warn(const std::vector<std::string>& lines);

}  // namespace vs_python
