#include "volsample/scene/mesh_scene.h"

#include <fmt/format.h>
#include <oneapi/tbb/task_group.h>

#include <cmath>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/filters/eq1_tables.h"

namespace vs {

constexpr std::int64_t kMaxDim = 1 << 16;  // voxels along an axis, as for scene grids

static Scene fitScene(TriangleMesh mesh, const MeshReport& report, const std::string& name,
                      const MeshSceneOptions& o, const Filter& filter);

bool isMeshPath(const std::filesystem::path& path) {
  return lower(path.extension().string()) != ".json";
}

// Checks the options and returns the filter (which validates the radius).
static Filter checkedFilter(const std::string& name, const MeshSceneOptions& o) {
  if (o.grid && (o.res || o.spacing))
    throw Error(fmt::format("{}: --like gives the grid; --res and --spacing do not apply", name));
  if (!o.grid && o.res.has_value() == o.spacing.has_value())
    throw Error(fmt::format("{}: a mesh needs exactly one of --res N or --spacing S", name));
  if (o.res && (*o.res < 1 || *o.res > kMaxDim - 64))
    throw Error(fmt::format("--res must be between 1 and {} (got {})", kMaxDim - 64, *o.res));
  if (o.spacing && !(*o.spacing > 0.0 && std::isfinite(*o.spacing)))
    throw Error(fmt::format("--spacing must be a positive number (got {})", *o.spacing));
  if (o.thickness && !(*o.thickness >= 0.0 && std::isfinite(*o.thickness)))
    throw Error(fmt::format("--thickness must be >= 0 (got {})", *o.thickness));
  return Filter(o.filter);
}

// The Eq. 1 tables are built once per process, on first use (Eq1Tables); the
// one every mesh writer reads (the half-space profile) is built now, on another
// core while the mesh is read and analysed, off the command's critical path.
template <class F>
static Scene withTablesBuilt(const Filter& filter, F&& makeScene) {
  tbb::task_group tables;
  // (The cell filter has no tables: its writer reads none.)
  if (filter.info().radial) tables.run([&] { Eq1Tables::forFilter(filter)->halfSpace(); });
  try {
    Scene scene = makeScene();
    tables.wait();
    return scene;
  } catch (...) {
    tables.wait();
    throw;
  }
}

Scene meshScene(const std::filesystem::path& file, const MeshSceneOptions& o) {
  const Filter filter = checkedFilter(file.string(), o);
  return withTablesBuilt(filter, [&] {
    MeshReport report;
    TriangleMesh mesh = loadMesh(file, &report);
    Scene scene = fitScene(std::move(mesh), report, file.string(), o, filter);
    scene.file = file;
    scene.objects.front().name = file.filename().string();
    return scene;
  });
}

Scene meshScene(TriangleMesh mesh, const std::string& name, const MeshSceneOptions& o,
                const MeshReport* report) {
  const Filter filter = checkedFilter(name, o);
  if (mesh.triangles.empty()) throw Error(fmt::format("{}: the mesh has no triangles", name));
  return withTablesBuilt(filter, [&] {
    return fitScene(std::move(mesh), report ? *report : MeshReport{}, name, o, filter);
  });
}

static Scene fitScene(TriangleMesh mesh, const MeshReport& report, const std::string& name,
                      const MeshSceneOptions& o, const Filter& filter) {
  const Aabb b = mesh.bounds();
  const Vec3 ext = b.hi - b.lo;
  const double longest = std::max(ext.x, std::max(ext.y, ext.z));
  const double h = o.grid ? o.grid->voxelUnit() : o.spacing ? *o.spacing : longest / *o.res;
  if (!(h > 0.0)) throw Error(fmt::format("{}: the mesh has no extent", name));
  const double thickness = o.thickness ? *o.thickness : h;

  Scene scene;
  scene.filter = o.filter;
  if (o.grid) {
    scene.grid = *o.grid;
  } else {
    const double shell = o.solid == MeshSolid::Shell ? 0.5 * thickness : 0.0;
    // Shells from Auto are only known after the analysis; half a thickness of
    // margin more is cheap, so Auto reserves it too.
    const double extra = o.solid == MeshSolid::Auto ? 0.5 * thickness : shell;
    const auto margin = static_cast<std::int64_t>(std::ceil(filter.radius() + extra / h)) + 1;
    for (int a = 0; a < 3; ++a) {
      const double n = std::ceil(ext[a] / h - 1e-9) + 1.0 + 2.0 * double(margin);
      if (!(n <= double(kMaxDim)))
        throw Error(fmt::format("{}: voxel size {:g} gives {:.0f} voxels along {} (at most {})",
                                name, h, n, "xyz"[a], kMaxDim));
      scene.grid.dims[a] = static_cast<std::int64_t>(n);
    }
    scene.grid.spacing = Vec3(h);
    scene.grid.origin = b.lo - double(margin) * h;
  }

  Object obj;
  obj.type = "mesh";
  obj.name = name;
  std::shared_ptr<MeshShape> shape;
  try {
    shape = std::make_shared<MeshShape>(std::move(mesh), o.solid, thickness);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", name, e.what()));
  }
  obj.shape = shape;
  scene.objects.push_back(std::move(obj));
  scene.objectInfo.push_back(SceneObjectInfo{nlohmann::json(), meshWarnings(name, report)});
  return scene;
}

}  // namespace vs
