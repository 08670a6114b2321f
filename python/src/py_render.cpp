// volsample.render(): the ray tracer of `volsample render` (cli/render_command.cpp)
// from Python, returning the image (and the AOVs) as numpy arrays.
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>

#include "long_call.h"
#include "py_args.h"
#include "py_volume.h"
#include "volsample/core/error.h"
#include "volsample/render/render.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_python {

namespace {

// The range checks the CLI's options have (CLI11 ranges, checkOption).
template <class T>
std::optional<T> inRange(std::optional<T> v, const char* name, double lo, double hi) {
  if (v && !(double(*v) >= lo && double(*v) <= hi))
    throw vs::Error(fmt::format("{}: must be in [{:g}, {:g}] (got {})", name, lo, hi, *v));
  return v;
}

struct RenderArgs {
  vs::SceneOverrides scene;  // the keywords that override the scene's voxelization ...
  vs::RenderOverrides o;     // ... and its render block
  int threads = 0;
  std::shared_ptr<vs::Volume> volume;
};

py::object render(const py::object& sceneArg, const py::object& width, const py::object& height,
                  const py::object& volume, const py::object& model, const py::object& dtype,
                  const py::object& filter, const py::object& radius, const py::object& sigma,
                  const py::object& threads, const py::object& tracer, const py::object& antialias,
                  const py::object& shading, const py::object& normals, const py::object& spp,
                  const py::object& step, const py::object& threshold, const py::object& maxDepth,
                  const py::object& bisection, const py::object& shadows,
                  const py::object& softShadows, const py::object& reconstruction, bool aovs) {
  const SceneSource src = sceneSource(sceneArg);
  RenderArgs a;
  a.o.width = inRange(optInt(width, "width"), "width", 1, 16384);
  a.o.height = inRange(optInt(height, "height"), "height", 1, 16384);
  a.o.spp = inRange(optInt(spp, "spp"), "spp", 1, 4096);
  a.o.maxDepth = inRange(optInt(maxDepth, "max_depth"), "max_depth", 0, 16);
  a.o.bisectionLevels = inRange(optInt(bisection, "bisection_levels"), "bisection_levels", 0, 40);
  a.o.step = inRange(optNumber(step, "step"), "step", 0.01, 4.0);
  a.o.threshold = inRange(optNumber(threshold, "threshold"), "threshold", 1e-6, 1.0 - 1e-6);
  const auto radiusValue = inRange(optNumber(radius, "radius"), "radius", 1e-6, 64.0);
  const auto sigmaValue = inRange(optNumber(sigma, "sigma"), "sigma", 1e-6, 1e6);
  a.o.tracer = optString(tracer, "tracer");
  if (a.o.tracer && *a.o.tracer != "discrete" && *a.o.tracer != "analytic")
    throw vs::Error(
        fmt::format("tracer must be \"discrete\" or \"analytic\" (got \"{}\")", *a.o.tracer));
  a.o.antialias = optString(antialias, "antialias");
  if (a.o.antialias) vs::parseAntialias(*a.o.antialias);  // validates
  a.o.shading = optString(shading, "shading");
  if (a.o.shading && *a.o.shading != "phong" && *a.o.shading != "flat")
    throw vs::Error(
        fmt::format("shading must be \"phong\" or \"flat\" (got \"{}\")", *a.o.shading));
  a.o.normals = optString(normals, "normals");
  if (a.o.normals) vs::parseGradientMethod(*a.o.normals);
  a.o.reconstruction = optString(reconstruction, "reconstruction");
  if (a.o.reconstruction) vs::parseReconstruction(*a.o.reconstruction);
  a.scene = overridesArg(model, dtype, filter, py::none(), py::none(), py::none());
  a.scene.radius = radiusValue;
  a.scene.sigma = sigmaValue;
  if (!shadows.is_none()) a.o.shadows = py::bool_(shadows).cast<bool>();
  if (!softShadows.is_none()) a.o.softShadows = py::bool_(softShadows).cast<bool>();
  a.threads = threadsArg(threads);
  if (!volume.is_none()) {
    if (!py::isinstance<VolumeHandle>(volume)) throw vs::Error("volume must be a volsample.Volume");
    a.volume = volume.cast<const VolumeHandle&>().volume;
  }

  vs::RenderOutput out = runLong(py::none(), [&](const ReportFn&) {
    std::optional<tbb::global_control> limit;
    if (a.threads > 0)
      limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(a.threads));
    vs::Scene scene = src.load();
    vs::applyOverrides(scene, a.scene);
    vs::RenderOverrides o = a.o;  // keyword options override the scene, as the CLI's do
    if (a.threads) o.threads = a.threads;
    // The volume: the one given (on the scene's grid), or voxelized now.
    vs::Volume made;
    std::function<const vs::Volume&()> given;
    if (a.volume) given = [&]() -> const vs::Volume& { return *a.volume; };
    const vs::RenderInputs in = vs::prepareRender(scene, src.name, o, given, "volume", made);
    return vs::render(in);
  });

  const py::ssize_t h = out.height, w = out.width;
  py::array image = arrayOwning(vs::toSrgb8(out.color), {h, w, 3});
  if (!aovs) return image;
  py::dict extra;
  extra["position"] = arrayOwning(std::move(out.position), {h, w, 3});
  extra["normal"] = arrayOwning(std::move(out.normal), {h, w, 3});
  extra["color"] = arrayOwning(std::move(out.color), {h, w, 3});
  return py::make_tuple(image, extra);
}

}  // namespace

void bindRender(py::module_& m) {
  m.def("render", &render, py::arg("scene"), py::arg("width") = py::none(),
        py::arg("height") = py::none(), py::kw_only(), py::arg("volume") = py::none(),
        py::arg("model") = py::none(), py::arg("dtype") = py::none(),
        py::arg("filter") = py::none(), py::arg("radius") = py::none(),
        py::arg("sigma") = py::none(), py::arg("threads") = 0, py::arg("tracer") = py::none(),
        py::arg("antialias") = py::none(), py::arg("shading") = py::none(),
        py::arg("normals") = py::none(), py::arg("spp") = py::none(), py::arg("step") = py::none(),
        py::arg("threshold") = py::none(), py::arg("max_depth") = py::none(),
        py::arg("bisection_levels") = py::none(), py::arg("shadows") = py::none(),
        py::arg("soft_shadows") = py::none(), py::arg("reconstruction") = py::none(),
        py::arg("aovs") = false,
        R"doc(Ray trace a scene, as `volsample render SCENE -o IMAGE.png` does.

The scene is voxelized (or `volume` is traced) and rendered by the paper's
discrete ray tracer (Fig. 4) with the scene's "camera", "lights" and
"render" blocks (docs/RENDER.md). Keyword options override the scene.

Args:
    scene: a dict in the scene-file format, a path to a scene .json, or JSON text.
    width, height: image size in pixels (1..16384). Default: render.width /
        render.height, else 512.
    volume: a Volume to trace instead of voxelizing the scene; it must lie
        on the scene's grid. Its volsample_* metadata gives the model, the
        filter and the surface thresholds.
    model, dtype, filter, radius, sigma: the voxelization (as voxelize()).
    threads: worker threads, 0 = all cores.
    tracer: "discrete" (through the volume) or "analytic" (exact intersections).
    antialias: "off", "closeness" or "coverage".
    shading: "phong" or "flat".
    normals: "central", "catmull-rom" or "bspline" (the trilinear reconstruction's).
    reconstruction: "trilinear" (the paper's), "cubic", "distance" (the
        default: the distance model's inverted profile; cubic for volumes
        without volsample provenance) or "creases" (distance, with sharp
        edges from the voxels' tangent planes). docs/RENDER.md
        "Reconstructions".
    spp: analytic tracer samples per pixel (1..4096).
    step: ray step in voxels (0.01..4).
    threshold: surface density for every object.
    max_depth: reflection depth (0..16).
    bisection_levels: binary search levels (0..40).
    shadows: False for no shadow rays; soft_shadows: False for hard shadows.
    aovs: also return the primary rays' AOVs.

Returns:
    (H, W, 3) uint8 sRGB image, row 0 at the top (as the PNG). With aovs=True,
    (image, {"position", "normal", "color"}): float32 (H, W, 3) arrays, the
    first hit's world position and unit normal (NaN where the ray missed)
    and the pixel's linear RGB before the sRGB encoding.

Raises:
    volsample.Error: any bad input, with the command line's one-line message.)doc");
}

}  // namespace vs_python
