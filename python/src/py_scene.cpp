// volsample.Scene: a scene parsed once and voxelized block by block, the unit
// that volsample.distributed ships to Dask workers (docs/DISTRIBUTED.md).
//
// Contract. Scene(scene) parses a scene dict, JSON text or file (meshes and
// volumes it names are loaded then); Scene.from_mesh(path, res=N) makes the
// `voxelize MESH` shortcut's scene. Then, without parsing again:
//   1. reach(): for each top-level object, the block of the grid it can change
//      (vs::objectReaches), so a caller can cull a tile's objects;
//   2. voxelize(region=, objects=): the voxels of `region` from only those
//      objects. When `objects` holds every object whose reach meets `region`,
//      the bytes equal that block of voxelize(scene) (and of voxelize_mesh for
//      a from_mesh scene) for the same options;
//   3. metadata(): the whole grid's metadata (model, filter, thresholds), as
//      voxelize(scene).metadata has it.
// A Scene pickles as the recipe that made it (the JSON text with an absolute
// base folder, or the mesh path and options), not as parsed geometry: it is
// parsed again where it is unpickled, once per Dask worker, so the files it
// names must be readable there (a shared file system). Methods release the
// GIL; one Scene may be used from several threads at once.
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "long_call.h"
#include "py_args.h"
#include "py_volume.h"
#include "volsample/core/error.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/object_reach.h"
#include "volsample/voxelize/provenance.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_python {

namespace {

// How to make the scene again (what a Scene pickles).
struct SceneRecipe {
  bool isMesh = false;
  // A scene: its JSON text, or its JSON value (a dict's, converted without
  // text; pickled as text); relative paths in it resolve against baseDir.
  std::string text, name, baseDir;
  std::shared_ptr<const nlohmann::json> json;
  // The mesh shortcut: the file and the grid-fitting options.
  std::string meshPath;
  vs::MeshSceneOptions mesh;

  vs::Scene make() const {
    if (isMesh) return vs::meshScene(meshPath, mesh);
    if (json) return vs::parseSceneJson(*json, name, baseDir);
    return vs::parseScene(text, name, baseDir);
  }
};

// JSON text as json.dumps writes it (", " and ": " between items), so a dict
// scene pickles to the size and layout it did when it was dumped in Python.
void dumpSpaced(const nlohmann::json& j, std::string& out) {
  if (j.is_object()) {
    out += '{';
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it != j.begin()) out += ", ";
      out += nlohmann::json(it.key()).dump() + ": ";
      dumpSpaced(it.value(), out);
    }
    out += '}';
  } else if (j.is_array()) {
    out += '[';
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i) out += ", ";
      dumpSpaced(j[i], out);
    }
    out += ']';
  } else {
    out += j.dump();
  }
}

std::string recipeText(const SceneRecipe& r) {
  if (!r.json) return r.text;
  std::string out;
  dumpSpaced(*r.json, out);
  return out;
}

struct SceneHandle {
  SceneRecipe recipe;
  std::shared_ptr<const vs::Scene> scene;
};

SceneHandle build(SceneRecipe recipe, bool warnHere) {
  SceneHandle h;
  h.recipe = std::move(recipe);
  h.scene = runLong(py::none(), [&](const ReportFn&) {
    return std::make_shared<const vs::Scene>(h.recipe.make());
  });
  if (warnHere) {
    warn(h.scene->warnings());
  }
  return h;
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw vs::Error(fmt::format("{}: cannot open scene file", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SceneHandle fromScene(const py::object& sceneArg) {
  const SceneSource src = sceneSource(sceneArg);
  SceneRecipe r;
  r.name = src.name;
  if (src.json || src.text) {
    r.json = src.json;
    if (src.text) r.text = *src.text;
    r.baseDir = std::filesystem::absolute(src.baseDir).string();
  } else {
    // The file's text, so workers need only the files the scene names.
    r.text = readText(src.path);
    r.baseDir = std::filesystem::absolute(src.path).parent_path().string();
  }
  return build(std::move(r), true);
}

SceneHandle fromMesh(const py::object& path, const py::object& res, const py::object& spacing,
                     const py::object& filter, const py::object& radius, const py::object& sigma,
                     const py::object& solid, const py::object& thickness) {
  SceneRecipe r;
  r.isMesh = true;
  r.meshPath = std::filesystem::absolute(pathArg(path, "mesh")).string();
  r.name = r.meshPath;
  r.mesh.res = optInt(res, "res");
  r.mesh.spacing = optNumber(spacing, "spacing");
  // The filter radius sets the grid's margin: the filter is part of the recipe.
  vs::applyOverrides(r.mesh.filter,
                     overridesArg(py::none(), py::none(), filter, radius, sigma, py::none()));
  r.mesh.solid = solidArg(solid);
  r.mesh.thickness = optNumber(thickness, "thickness");
  return build(std::move(r), true);
}

// The keyword options that override the scene's, as voxelize() has them.
// Errors of the library name the scene, as voxelize()'s do.
template <class Work>
auto named(const SceneHandle& h, Work&& work) {
  try {
    return work();
  } catch (const vs::Error& e) {
    throw vs::Error(fmt::format("{}: {}", h.recipe.name, e.what()));
  }
}

// The grid of OME-Zarr level `level` (0: the scene's own), as `voxelize
// --levels` voxelizes it: the same objects, the filter in that level's voxels.
vs::Grid levelGrid(const SceneHandle& h, int level) {
  if (level == 0) return h.scene->grid;
  if (level < 0 || level > 29)
    throw vs::Error(fmt::format("level must be 0 to 29 (got {})", level));
  vs::checkOmeZarrGrid(h.scene->grid, h.recipe.name);
  return vs::omeZarrLevelGrid(h.scene->grid, level);
}

py::array reach(const SceneHandle& h, const py::object& model, const py::object& filter,
                const py::object& radius, const py::object& sigma, int level) {
  const vs::VoxelizeOptions o = vs::voxelizeOptions(
      *h.scene, overridesArg(model, py::none(), filter, radius, sigma, py::none()));
  const vs::Grid grid = levelGrid(h, level);
  std::vector<vs::IndexBox> boxes = runLong(py::none(), [&](const ReportFn&) {
    return named(h, [&] { return vs::objectReaches(grid, h.scene->objects, o); });
  });
  std::vector<std::int64_t> flat;
  flat.reserve(boxes.size() * 6);
  for (const vs::IndexBox& b : boxes) {
    // Empty boxes as lo == hi, so box arithmetic on them stays empty.
    for (int a = 0; a < 3; ++a) flat.push_back(b.empty() ? 0 : b.lo[a]);
    for (int a = 0; a < 3; ++a) flat.push_back(b.empty() ? 0 : b.hi[a]);
  }
  return arrayOwning(std::move(flat), {py::ssize_t(boxes.size()), 2, 3});
}

std::vector<std::size_t> objectsArg(const py::object& objects, std::size_t count) {
  std::vector<std::size_t> picked;
  if (objects.is_none()) {
    for (std::size_t o = 0; o < count; ++o) picked.push_back(o);
    return picked;
  }
  const py::array a = py::module_::import("numpy").attr("asarray")(objects).cast<py::array>();
  const char kind = a.dtype().kind();
  if (a.ndim() != 1 || (a.size() > 0 && kind != 'i' && kind != 'u'))
    throw vs::Error(fmt::format("objects must be a sequence of object indices (got {})",
                                py::repr(objects).cast<std::string>()));
  for (const py::handle v : a.attr("tolist")()) {
    const long long o = v.cast<long long>();
    if (o < 0 || std::size_t(o) >= count)
      throw vs::Error(
          fmt::format("objects: index {} is out of range (the scene has {} objects)", o, count));
    picked.push_back(std::size_t(o));
  }
  return picked;
}

VolumeHandle voxelizeBlock(const SceneHandle& h, const py::object& region,
                           const py::object& objects, const py::object& model,
                           const py::object& dtype, const py::object& filter,
                           const py::object& radius, const py::object& sigma,
                           const py::object& threads, int level) {
  const vs::Scene& scene = *h.scene;
  vs::VoxelizeOptions o =
      vs::voxelizeOptions(scene, overridesArg(model, dtype, filter, radius, sigma, threads));
  const vs::Grid grid = levelGrid(h, level);
  o.region = regionArg(region);
  if (o.region) vs::checkRegion(grid, *o.region, "region");
  const std::vector<std::size_t> picked = objectsArg(objects, scene.objects.size());
  return makeHandle(runLong(py::none(), [&](const ReportFn&) {
    // Objects share their shapes: the subset copies handles, not geometry.
    std::vector<vs::Object> subset;
    subset.reserve(picked.size());
    for (std::size_t i : picked) subset.push_back(scene.objects[i]);
    return named(h, [&] { return vs::voxelize(grid, subset, o).volume; });
  }));
}

py::dict metadata(const SceneHandle& h, const py::object& model, const py::object& dtype,
                  const py::object& filter, const py::object& radius, const py::object& sigma,
                  int level) {
  vs::VoxelizeOptions o =
      vs::voxelizeOptions(*h.scene, overridesArg(model, dtype, filter, radius, sigma, py::none()));
  const vs::Grid grid = levelGrid(h, level);
  // The header is made before any voxel: one voxel's worth of work gives it.
  o.region = vs::IndexBox{{0, 0, 0}, {1, 1, 1}};
  const auto md = runLong(py::none(), [&](const ReportFn&) {
    return named(h, [&] {
      auto m = vs::voxelize(grid, h.scene->objects, o).volume.metadata();
      m.erase(std::string(vs::kRegionKey));
      return m;
    });
  });
  py::dict d;
  for (const auto& [k, v] : md) d[py::str(k)] = py::str(v);
  return d;
}

py::tuple getState(const SceneHandle& h) {
  const SceneRecipe& r = h.recipe;
  if (!r.isMesh) return py::make_tuple("scene", recipeText(r), r.name, r.baseDir);
  const vs::MeshSceneOptions& m = r.mesh;
  auto opt = [](const auto& v) -> py::object { return v ? py::cast(*v) : py::none(); };
  return py::make_tuple("mesh", r.meshPath, opt(m.res), opt(m.spacing),
                        std::string(vs::kernelName(m.filter.kernel)), m.filter.radius,
                        m.filter.sigma, int(m.solid), opt(m.thickness));
}

SceneHandle setState(const py::tuple& t) {
  SceneRecipe r;
  const std::string kind = t[0].cast<std::string>();
  if (kind == "scene" && t.size() == 4) {
    r.text = t[1].cast<std::string>();
    r.name = t[2].cast<std::string>();
    r.baseDir = t[3].cast<std::string>();
  } else if (kind == "mesh" && t.size() == 9) {
    r.isMesh = true;
    r.meshPath = r.name = t[1].cast<std::string>();
    r.mesh.res = t[2].cast<std::optional<int>>();
    r.mesh.spacing = t[3].cast<std::optional<double>>();
    r.mesh.filter.kernel = vs::parseKernel(t[4].cast<std::string>());
    r.mesh.filter.radius = t[5].cast<double>();
    r.mesh.filter.sigma = t[6].cast<double>();
    r.mesh.solid = static_cast<vs::MeshSolid>(t[7].cast<int>());
    r.mesh.thickness = t[8].cast<std::optional<double>>();
  } else {
    throw vs::Error("Scene: not a pickled volsample.Scene");
  }
  // Warnings were issued where the Scene was made, not again on each worker.
  return build(std::move(r), false);
}

}  // namespace

void bindScene(py::module_& m) {
  py::class_<SceneHandle>(m, "Scene", R"doc(
A scene parsed once, voxelized block by block (volsample.distributed uses it).

Scene(scene) takes what voxelize() takes (a dict, a .json path or JSON text)
and parses it now, loading the meshes and volumes it names;
Scene.from_mesh(path, res=N) makes the grid-fitted scene of voxelize_mesh().
scene.voxelize(region=..., objects=...) then voxelizes a block from some of
its objects without parsing again, and scene.reach() says which objects can
reach which block. voxelize(scene) and voxelize_mesh(...) give the same
bytes as scene.voxelize() with all objects.

A Scene pickles as the recipe that made it (the scene's JSON text with its
absolute base folder, or the mesh path and options) and is parsed again
where it is unpickled, so the files it names must be readable there.
)doc")
      .def(py::init(&fromScene), py::arg("scene"),
           "Parse a scene (a dict, a path to a .json file, or JSON text), as voxelize() does.")
      .def_static(
          "from_mesh", &fromMesh, py::arg("mesh"), py::kw_only(), py::arg("res") = py::none(),
          py::arg("spacing") = py::none(), py::arg("filter") = py::none(),
          py::arg("radius") = py::none(), py::arg("sigma") = py::none(), py::arg("solid") = "auto",
          py::arg("thickness") = py::none(),
          R"doc(The scene of voxelize_mesh(mesh, res=N): one mesh file on a grid fitted to it.

Args:
    mesh: a mesh file path (made absolute: workers read the same file).
    res, spacing, filter, radius, sigma, solid, thickness: as for
        voxelize_mesh(); the filter radius sets the grid's margin, so give
        filter options here rather than to voxelize().)doc")
      .def_property_readonly(
          "shape",
          [](const SceneHandle& h) {
            const auto& d = h.scene->grid.dims;
            return py::make_tuple(d[0], d[1], d[2]);
          },
          "(nx, ny, nz): the grid's dimensions.")
      .def_property_readonly(
          "affine", [](const SceneHandle& h) { return affine(h.scene->grid); },
          "(4, 4) float64: world = affine @ [i, j, k, 1], as Volume.affine.")
      .def_property_readonly(
          "dtype", [](const SceneHandle& h) { return numpyDtype(h.scene->dtype); },
          "The scene's stored dtype (its \"dtype\" key, else uint8).")
      .def_property_readonly(
          "model", [](const SceneHandle& h) { return std::string(vs::modelName(h.scene->model)); },
          "The scene's model (its \"model\" key, else \"distance\").")
      .def_property_readonly(
          "object_count", [](const SceneHandle& h) { return h.scene->objects.size(); },
          "Number of top-level objects.")
      .def_property_readonly(
          "name", [](const SceneHandle& h) { return h.recipe.name; },
          "The scene file's path, the mesh's, or \"scene\"; it prefixes error messages.")
      .def("reach", &reach, py::kw_only(), py::arg("model") = py::none(),
           py::arg("filter") = py::none(), py::arg("radius") = py::none(),
           py::arg("sigma") = py::none(), py::arg("level") = 0,
           R"doc(For each top-level object, the block of the grid it can change.

Returns an int64 array of shape (n, 2, 3): [o, 0] = (i0, j0, k0) and
[o, 1] = (i1, j1, k1), the voxels i0 <= i < i1, ... that the voxelizer may
write for object o under these options (its bounds dilated by the filter
support, as the voxelizer itself computes them); an object that reaches no
voxel has i0 == i1 == ... == 0. Objects whose reach misses a block add
nothing to it. level=k: on the grid of OME-Zarr level k (as voxelize()).)doc")
      .def("voxelize", &voxelizeBlock, py::kw_only(), py::arg("region") = py::none(),
           py::arg("objects") = py::none(), py::arg("model") = py::none(),
           py::arg("dtype") = py::none(), py::arg("filter") = py::none(),
           py::arg("radius") = py::none(), py::arg("sigma") = py::none(), py::arg("threads") = 0,
           py::arg("level") = 0,
           R"doc(Voxelize a block of the grid from some of the objects.

Args:
    region: ((i0, j0, k0), (i1, j1, k1)) as in voxelize(); default the grid.
    objects: indices of the top-level objects to voxelize (default all).
        With every object whose reach() meets the region, the bytes equal
        that block of voxelize(scene) for the same options.
    model, dtype, filter, radius, sigma, threads: as in voxelize().
    level: k > 0: on the grid of OME-Zarr level k (dims ceil(dims / 2^k),
        spacing 2^k h, first centre origin + (2^k - 1) h / 2), the same
        objects with the filter in that level's voxels, as voxelize(scene,
        levels=N)[k] and `voxelize --levels N` make it; region and reach()
        are then in that grid's voxels. An oriented grid is refused.

Returns:
    Volume on the region's grid; its metadata describes the objects given.)doc")
      .def("metadata", &metadata, py::kw_only(), py::arg("model") = py::none(),
           py::arg("dtype") = py::none(), py::arg("filter") = py::none(),
           py::arg("radius") = py::none(), py::arg("sigma") = py::none(), py::arg("level") = 0,
           "The metadata voxelize(scene, ...).metadata has (model, filter, thresholds), "
           "without voxelizing; level=k: OME-Zarr level k's (as voxelize()).")
      .def(py::pickle(&getState, &setState))
      .def("__repr__", [](const SceneHandle& h) {
        const auto& d = h.scene->grid.dims;
        return fmt::format("<volsample.Scene {} {}x{}x{}, {} objects>", h.recipe.name, d[0], d[1],
                           d[2], h.scene->objects.size());
      });
}

}  // namespace vs_python
