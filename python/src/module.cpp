// volsample._core: the Python binding of libvolsample (docs/PYTHON.md).
//
// Contract (docs/INTERFACE.md "Python"). voxelize(), voxelize_mesh(), load(),
// save() and render() take Python values, convert them with the GIL held
// (py_args.h), then run the library off the GIL on a worker thread
// (long_call.h), exactly as `volsample voxelize` / `render` do: the same
// parsing, the same option overrides, the same voxels, the same one-line
// errors. Volumes come back without a copy (py_volume.h). Every vs::Error is
// raised as volsample.Error, a subclass of ValueError.
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "long_call.h"
#include "py_args.h"
#include "py_registry.h"
#include "py_volume.h"
#include "volsample/core/error.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/io/volume_formats.h"
#include "volsample/io/zarr.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_python {

void bindFormats(py::module_& m);
void bindRender(py::module_& m);
void bindScene(py::module_& m);
void bindThreadLimit(py::module_& m);
void bindZarrChunks(py::module_& m);  // py_zarr_chunks.cpp

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// `threads` bounds the whole call (mesh analysis, writers), as --threads does.
struct ThreadLimit {
  std::optional<tbb::global_control> control;
  explicit ThreadLimit(int threads) {
    if (threads > 0)
      control.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  }
};

// The keywords of voxelize() and voxelize_mesh() (cli/voxelize_command.cpp's options).
struct VoxelizeCall {
  vs::SceneOverrides overrides;
  std::optional<vs::IndexBox> region;
  bool labels = false, fractions = false;

  VoxelizeCall(const py::object& modelArg, const py::object& dtypeArg, const py::object& filterArg,
               const py::object& radiusArg, const py::object& sigmaArg,
               const py::object& threadsArg_, const py::object& regionArg_)
      : overrides(overridesArg(modelArg, dtypeArg, filterArg, radiusArg, sigmaArg, threadsArg_)),
        region(regionArg(regionArg_)) {}

  int threads() const { return overrides.threads.value_or(0); }

  vs::VoxelizeOptions options(const vs::Scene& scene, const ReportFn& report) const {
    vs::VoxelizeOptions o = vs::voxelizeOptions(scene, overrides);
    o.region = region;
    o.progress = report;
    o.labels = labels;
    o.fractions = fractions;
    return o;
  }
};

struct Voxelized {
  vs::Volume volume;
  VolumeStats stats;
  vs::Volume labels, fractions;
  std::int64_t objects = 0;
};

// Voxelizes a prepared scene; errors of the voxelizer name the input, as the CLI's do.
Voxelized voxelizeScene(const vs::Scene& scene, const std::string& name, const VoxelizeCall& ov,
                        const ReportFn& report, double setupSeconds) {
  if (ov.region) vs::checkRegion(scene.grid, *ov.region, "region");
  const vs::VoxelizeOptions options = ov.options(scene, report);
  const auto t0 = Clock::now();
  vs::VoxelizeResult r;
  try {
    r = vs::voxelize(scene.grid, scene.objects, options);
  } catch (const vs::Error& e) {
    throw vs::Error(fmt::format("{}: {}", name, e.what()));
  }
  Voxelized out{std::move(r.volume),
                {},
                std::move(r.labels),
                std::move(r.fractions),
                std::int64_t(scene.objects.size())};
  out.stats.present = true;
  out.stats.voxelizeSeconds = secondsSince(t0);
  out.stats.setupSeconds = setupSeconds;
  out.stats.bandVoxels = r.stats.bandVoxels;
  out.stats.interiorVoxels = r.stats.interiorVoxels;
  out.stats.skippedBricks = r.stats.skippedBricks;
  for (const std::string& w : scene.warnings()) out.stats.warnings.push_back(w);
  return out;
}

VolumeHandle finish(Voxelized&& v) {
  warn(v.stats.warnings);
  VolumeHandle h = makeHandle(std::move(v.volume), std::move(v.stats));
  if (v.labels.byteSize()) h.labels = makeHandle(std::move(v.labels)).volume;
  if (v.fractions.byteSize()) h.fractions = makeHandle(std::move(v.fractions)).volume;
  h.objects = v.objects;
  return h;
}

// voxelize(levels=N): the OME-Zarr pyramid's levels (io/ome_zarr.h), each
// voxelized on its own grid, as `volsample voxelize --levels N` writes them.
py::list voxelizeLevels(const SceneSource& src, const VoxelizeCall& ov, int levels,
                        const py::object& progress) {
  if (levels < 1 || levels > 30)
    throw vs::Error(fmt::format("levels must be 1 to 30 (got {})", levels));
  if (ov.region || ov.labels || ov.fractions)
    throw vs::Error("levels= does not combine with region=, labels= or fractions=");
  std::vector<Voxelized> out = runLong(progress, [&](const ReportFn& report) {
    const ThreadLimit limit(ov.threads());
    const auto t0 = Clock::now();
    vs::Scene scene = src.load();
    vs::checkOmeZarrGrid(scene.grid, src.name);
    const vs::Grid fine = scene.grid;
    std::vector<Voxelized> v;
    for (int k = 0; k < levels; ++k) {
      scene.grid = vs::omeZarrLevelGrid(fine, k);
      v.push_back(voxelizeScene(scene, src.name, ov, report, k == 0 ? secondsSince(t0) : 0.0));
    }
    return v;
  });
  py::list l;
  for (Voxelized& v : out) l.append(finish(std::move(v)));
  return l;
}

py::object voxelize(const py::object& sceneArg, const py::object& model, const py::object& dtype,
                    const py::object& filter, const py::object& radius, const py::object& sigma,
                    const py::object& threads, const py::object& region, const py::object& progress,
                    bool labels, bool fractions, const py::object& levels) {
  const SceneSource src = sceneSource(sceneArg);
  VoxelizeCall ov(model, dtype, filter, radius, sigma, threads, region);
  ov.labels = labels;
  ov.fractions = fractions;
  if (const std::optional<int> n = optInt(levels, "levels"))
    return voxelizeLevels(src, ov, *n, progress);
  return py::cast(finish(runLong(progress, [&](const ReportFn& report) {
    const ThreadLimit limit(ov.threads());
    const auto t0 = Clock::now();
    const vs::Scene scene = src.load();
    return voxelizeScene(scene, src.name, ov, report, secondsSince(t0));
  })));
}

VolumeHandle voxelizeMesh(const py::object& meshArg, const py::object& res,
                          const py::object& spacing, const py::object& model,
                          const py::object& dtype, const py::object& filter,
                          const py::object& radius, const py::object& sigma,
                          const py::object& solid, const py::object& thickness,
                          const py::object& threads, const py::object& region,
                          const py::object& progress) {
  const VoxelizeCall ov(model, dtype, filter, radius, sigma, threads, region);
  vs::MeshSceneOptions mo;
  mo.res = optInt(res, "res");
  mo.spacing = optNumber(spacing, "spacing");
  vs::applyOverrides(mo.filter, ov.overrides);  // the filter radius sets the margin
  mo.solid = solidArg(solid);
  mo.thickness = optNumber(thickness, "thickness");

  if (isPathLike(meshArg)) {
    const std::filesystem::path path = pathArg(meshArg, "mesh");
    return finish(runLong(progress, [&](const ReportFn& report) {
      const ThreadLimit limit(ov.threads());
      const auto t0 = Clock::now();
      const vs::Scene scene = vs::meshScene(path, mo);
      return voxelizeScene(scene, path.string(), ov, report, secondsSince(t0));
    }));
  }
  RawMesh raw = meshArrays(meshArg);
  return finish(runLong(progress, [&](const ReportFn& report) {
    const ThreadLimit limit(ov.threads());
    const auto t0 = Clock::now();
    vs::MeshReport meshReport;
    vs::TriangleMesh mesh =
        vs::cleanMesh(std::move(raw.vertices), raw.triangles, "mesh", &meshReport);
    const vs::Scene scene = vs::meshScene(std::move(mesh), "mesh", mo, &meshReport);
    return voxelizeScene(scene, "mesh", ov, report, secondsSince(t0));
  }));
}

VolumeHandle load(const py::object& pathArg_, const py::object& regionArg_,
                  const py::object& levelArg) {
  const std::filesystem::path path = pathArg(pathArg_, "path");
  const std::optional<vs::IndexBox> region = regionArg(regionArg_);
  const std::optional<int> level = optInt(levelArg, "level");
  return makeHandle(runLong(py::none(), [&](const ReportFn&) {
    // A block: only the chunks it meets where the format can (Zarr); an
    // OME-Zarr group: any level.
    if (region) return vs::readVolumeRegion(path.string(), *region);
    if (level) return vs::readOmeZarr(path.string(), *level);
    return vs::readVolume(path.string());
  }));
}

void save(const py::object& volumeArg, const py::object& pathArg_, const py::object& encoding,
          const py::object& compression, const py::object& chunks) {
  const std::filesystem::path path = pathArg(pathArg_, "path");
  vs::VolumeWriteOptions options;
  // Checked by the registry: "encoding must be "gzip" or "raw" (got ...)".
  options.format["encoding"] = optString(encoding, "encoding").value_or("gzip");
  // Checked by the registry too; None: each format's default.
  if (py::isinstance<py::int_>(compression))
    options.format["compression"] = std::to_string(compression.cast<int>());
  else if (const auto c = optString(compression, "compression"))
    options.format["compression"] = *c;
  if (const std::optional<int> c = optInt(chunks, "chunks"))
    options.format["chunks"] = std::to_string(*c);  // Zarr: a cubic chunk edge
  // A list of volumes: the levels of an OME-Zarr pyramid (voxelize(levels=N)).
  if (py::isinstance<py::list>(volumeArg) || py::isinstance<py::tuple>(volumeArg)) {
    std::vector<std::shared_ptr<vs::Volume>> keep;
    for (const py::handle& v : volumeArg) keep.push_back(v.cast<const VolumeHandle&>().volume);
    runLong(py::none(), [&](const ReportFn&) {
      vs::checkFormatOptions(options.format);
      std::vector<const vs::Volume*> levels;
      for (const auto& v : keep) levels.push_back(v.get());
      vs::writeOmeZarrLevels(levels, path.string(), vs::zarrWriteOptions(options.format));
      return true;
    });
    return;
  }
  const std::shared_ptr<vs::Volume> keep = volumeArg.cast<const VolumeHandle&>().volume;
  runLong(py::none(), [&](const ReportFn&) {
    vs::writeVolume(*keep, path.string(), options);
    return true;
  });
}

}  // namespace

}  // namespace vs_python

PYBIND11_MODULE(_core, m) {
  using namespace vs_python;
  m.doc() = R"doc(volsample's C++ core (pybind11 over libvolsample); import volsample instead.)doc";

  static py::exception<vs::Error> error(m, "Error", PyExc_ValueError);
  error.doc() = R"doc(Bad input to volsample: a bad scene, mesh, file, option or region.

A subclass of ValueError. str(e) is the one-line message the command line
prints, naming the file (or "scene" / "mesh" for Python objects) and the key,
e.g. "scene: objects[0].radius: must be positive (got -1)".)doc";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const vs::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  bindVolume(m);
  bindFormats(m);

  // Docstrings that list names take them from the registries (py_registry.h);
  // static: pybind11 keeps the pointer.
  static const std::string voxelizeDoc =
      fmt::format(R"doc(Voxelize a scene into a Volume, as `volsample voxelize SCENE -o OUT` does.

Args:
    scene: a dict in the scene-file format (docs/SCENE.md: "grid", "filter",
        "model", "dtype", "objects", ...; numpy numbers and arrays are
        accepted as values; relative file paths resolve against the current
        directory), a path to a scene .json file (relative paths resolve
        against its folder), or JSON text.
    model: {models}. Default: the scene's "model", else "distance".
    dtype: "uint8" (round(255 D)), "uint16" (round(65535 D)) or "float32" (D).
        Default: the scene's "dtype", else "uint8".
    filter: the filter weight, {kernels}. Default: the scene's filter kernel,
        else "bartlett".
    radius: filter support radius in voxels (of the smallest spacing).
        Default: the scene's, else 3.
    sigma: gaussian sigma in voxels. Default: radius / 2.
    threads: worker threads, 0 = all cores (as --threads; the limit is
        process-wide while the call runs).
    region: ((i0, j0, k0), (i1, j1, k1)): only voxels i0 <= i < i1, j0 <= j < j1,
        k0 <= k < k1 of the scene's grid (as --region). The volume has dims
        (i1-i0, j1-j0, k1-k0), its voxel (0, 0, 0) is the grid's (i0, j0, k0),
        and its values equal that block of the whole grid's result bit for bit.
    progress: optional callable progress(fraction, label), called on this
        thread with the GIL held, in order, fraction in [0, 1] non-decreasing
        for each label (one label per object, e.g. "object 2/3 (sphere)").
        An exception raised in it stops the voxelization and propagates.
    labels: also make vol.labels (as --labels): 1 + the index of the object
        with the largest density where it is at least 0.5, else 0.
    fractions: also make vol.fractions (as --fractions): shape (nx, ny, nz,
        objects), each object's densities alone.
    levels: N: a list of N Volumes instead, the levels of an OME-Zarr
        pyramid (as --levels N): level k on the grid of dims ceil(dims / 2^k),
        spacing 2^k h, first centre origin + (2^k - 1) h / 2, voxelized on it
        with the filter in its own voxels. save(levels, "x.ome.zarr") writes
        them. Axis-aligned grids only; not with region, labels or fractions.

Returns:
    Volume: the voxels (vol.data, no copy), vol.affine and vol.metadata (the
    model, filter and per-object surface thresholds, as in the NRRD header).

Raises:
    volsample.Error: any bad input, with the command line's one-line message.

The GIL is released while the library works; Ctrl-C interrupts it.)doc",
                  fmt::arg("models", modelChoicesDoc()), fmt::arg("kernels", kernelChoicesDoc()));
  static const std::string loadDoc =
      fmt::format(R"doc(Read a volume file: {extensions} (any format `volsample info` reads).

uint8 and uint16 files keep their stored dtype (NIfTI when scl_slope is
1/255 or 1/65535); other sample types become float32 with their (scaled)
values.

Args:
    path: the file (a .zarr or .ome.zarr directory).
    region: ((i0, j0, k0), (i1, j1, k1)): only that block (a .zarr array
        reads only the chunks it meets; other formats are read, then cut).
    level: the level of an .ome.zarr pyramid (default 0).

Raises:
    volsample.Error: unreadable or unknown files, naming the file.)doc",
                  fmt::arg("extensions", extensionsDoc(false)));
  static const std::string saveDoc = fmt::format(
      R"doc(Write a volume, in the format its extension names ({extensions}).

The file is written under a temporary name and renamed when complete. NIfTI
gets the affine as sform and qform and scl_slope = 1/255 (uint8) or 1/65535
(uint16), so a reader's scaled data is D; .vdb gets a sparse FloatGrid
"density" of D; .mrc / .map an MRC2014 map (mode 2, or mode 6 holding the
uint8 or uint16 values; voxel_size = spacing; axis-aligned grids only); .zarr
a Zarr array (a directory), .ome.zarr a one-level OME-Zarr group.

Args:
    volume: the Volume.
    path: output path; its extension picks the format.
    encoding: NRRD data encoding, "gzip" (default) or "raw".
    compression: how hard compressed formats ({compressed}) compress:
        "fast", "default", "best", or a level 1-9. None: "default".
    chunks: Zarr chunk edge in voxels (cubic chunks, default 128, cut to
        the volume).

A list of Volumes (voxelize(levels=N)) is written to an .ome.zarr path as
the levels of one OME-Zarr pyramid.

Raises:
    volsample.Error: an unknown extension (listing those that work), or a
    write error.)doc",
      fmt::arg("extensions", extensionsDoc(true)), fmt::arg("compressed", compressedFormatsDoc()));

  m.def("voxelize", &voxelize, py::arg("scene"), py::kw_only(), py::arg("model") = py::none(),
        py::arg("dtype") = py::none(), py::arg("filter") = py::none(),
        py::arg("radius") = py::none(), py::arg("sigma") = py::none(), py::arg("threads") = 0,
        py::arg("region") = py::none(), py::arg("progress") = py::none(), py::arg("labels") = false,
        py::arg("fractions") = false, py::arg("levels") = py::none(), voxelizeDoc.c_str());

  m.def("voxelize_mesh", &voxelizeMesh, py::arg("mesh"), py::kw_only(), py::arg("res") = py::none(),
        py::arg("spacing") = py::none(), py::arg("model") = py::none(),
        py::arg("dtype") = py::none(), py::arg("filter") = py::none(),
        py::arg("radius") = py::none(), py::arg("sigma") = py::none(), py::arg("solid") = "auto",
        py::arg("thickness") = py::none(), py::arg("threads") = 0, py::arg("region") = py::none(),
        py::arg("progress") = py::none(),
        R"doc(Voxelize a triangle mesh on a grid fitted to it, as `volsample voxelize MESH --res N`.

The grid covers the mesh's bounding box plus a margin of ceil(R) + 1 voxels
(R the filter radius; shells add half their thickness), voxel centres
starting at the margin.

Args:
    mesh: a mesh file path (OBJ, STL, PLY, OFF, glTF, ... everything assimp
        reads), or (vertices, faces): a float (n, 3) array of positions and an
        integer (m, 3) array of vertex indices (0-based). A meshio.Mesh (its
        points and "triangle" cells) or an object with .vertices and .faces
        (e.g. trimesh) works too. Arrays are copied once into the library.
    res: voxels along the longest side of the mesh's bounding box.
    spacing: or the voxel size in the mesh's units. Give exactly one.
    model, dtype, filter, radius, sigma, threads, region, progress: as for
        voxelize() (defaults "distance", "uint8", "bartlett", 3).
    solid: True (a solid), False (a shell `thickness` thick) or "auto"
        (closed meshes, and open ones whose winding numbers still enclose a
        volume, are solids). Default "auto".
    thickness: shell thickness in the mesh's units. Default: one voxel.

Returns:
    Volume. Non-fatal mesh problems (skipped degenerate or duplicate
    triangles) are issued as UserWarning and listed in vol.stats["warnings"].

Raises:
    volsample.Error: an unreadable file, NaN or infinite vertices, indices out
    of range, wrong array shapes, no triangles, bad options.)doc");

  m.def("load", &load, py::arg("path"), py::kw_only(), py::arg("region") = py::none(),
        py::arg("level") = py::none(), loadDoc.c_str());

  m.def("save", &save, py::arg("volume"), py::arg("path"), py::kw_only(),
        py::arg("encoding") = "gzip", py::arg("compression") = py::none(),
        py::arg("chunks") = py::none(), saveDoc.c_str());

  bindRender(m);
  bindScene(m);
  bindThreadLimit(m);
  bindZarrChunks(m);
  bindRegistry(m);

  m.def("_live_volume_count", &liveVolumeCount,
        "Volumes whose voxels Python still holds (Volume objects or numpy views); for tests.");
  m.attr("__version__") = "0.1.0";
}
