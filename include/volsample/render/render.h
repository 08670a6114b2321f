// Rendering a scene: inputs, outputs and the mode dispatch of `volsample render`.
//
// A render mode (render key "mode") is one entry of renderModes(): its name,
// the render keys only it accepts, and its function. "surface" (the default)
// is the ray tracer of this issue (integrator.h over the discrete tracer of
// Fig. 4 or the analytic one); a new mode, e.g. direct volume rendering, adds
// one entry in src/render/render_modes.cpp and nothing else here.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/models/density_model.h"
#include "volsample/render/camera.h"
#include "volsample/render/light.h"
#include "volsample/render/material.h"
#include "volsample/render/render_settings.h"
#include "volsample/render/tracer.h"
#include "volsample/scene/scene.h"

namespace vs {

class DensityTable;
class Eq1Tables;

/// Everything a mode needs. The scene and the volume are borrowed.
struct RenderInputs {
  const Scene* scene = nullptr;
  const Volume* volume = nullptr;  // null when the mode needs none (analytic tracer)
  Model model = Model::Distance;   // the model that made the volume
  FilterSpec filter;               // the filter that made it (coverage inverts its profile)
  std::vector<double> thresholds;  // surface density per top-level object
  std::vector<Material> materials;
  std::vector<Light> lights;
  Camera camera;
  RenderSettings settings;
};

struct RenderStats {
  std::uint64_t primaryRays = 0, shadowRays = 0, reflectionRays = 0;
  std::uint64_t samples = 0;  // trilinear samples taken (discrete tracer)
  double seconds = 0.0;
};

/// Linear RGB plus the primary rays' first hit (spec AOVs): rows top to
/// bottom, 3 floats per pixel; position and normal are NaN where the ray missed.
struct RenderOutput {
  int width = 0, height = 0;
  std::vector<float> color, position, normal;
  RenderStats stats;
};

/// One pixel: its linear RGB and its primary ray's first hit (for the AOVs).
struct PixelSample {
  Vec3 color{0.0};
  bool hit = false;
  Vec3 position{0.0}, normal{0.0};
};

/// Runs pixel(x, y, counters) for every pixel of a width x height image over
/// 16x16 oneTBB tiles. Each pixel is written once, by one task, from its own
/// rays alone, so the image is bit-identical for any thread count. Colours are
/// clamped to [0, 1]; the stats get the counters' sums (primaryRays is left to
/// the caller, who knows its rays per pixel).
RenderOutput renderPixels(int width, int height,
                          const std::function<PixelSample(int, int, TraceCounters&)>& pixel);

using RenderFn = RenderOutput (*)(const RenderInputs&);

struct RenderMode {
  std::string name;
  std::vector<std::string> keys;  // render keys only this mode accepts
  bool needsVolume = true;        // when false for the settings, no voxelization
  RenderFn render = nullptr;
};

/// The known modes ("surface", ...). An unknown mode is an error.
const std::vector<RenderMode>& renderModes();
const RenderMode* findRenderMode(std::string_view name);

/// The inputs a scene's own blocks give: render settings, camera, lights and
/// one material per object; `scene` must outlive them. Errors are prefixed with
/// `sourceName` (the scene file), e.g. "scene.json: camera.fov_deg: ...".
RenderInputs renderInputsFromScene(const Scene& scene, const std::string& sourceName);

/// Renders with the mode named in inputs.settings.mode (threads per settings).
RenderOutput render(const RenderInputs& inputs);

/// The surface mode: Whitted-style ray tracing (integrator.h).
RenderOutput renderSurface(const RenderInputs& inputs);

/// Surface density of each top-level object: `override` if set, else from the
/// volume's NRRD keys volsample_object<i>_threshold when present, else the
/// model's own (ObjectDensity::surfaceDensity: 0.5, or the paper model's
/// per-object value). Throws vs::Error when the volume's object count differs.
std::vector<double> objectThresholds(const Scene& scene, Model model, const FilterSpec& filter,
                                     const Volume* volume, std::optional<double> override);

/// Options that override a scene's render block and its model, dtype and
/// filter: the CLI's flags, Python's keywords. Unset ones keep the scene's.
struct RenderOverrides {
  std::optional<int> width, height, spp, maxDepth, bisectionLevels, threads;
  std::optional<double> step, threshold;
  std::optional<std::string> tracer, antialias, shading, normals, hits,
      reconstruction;  // as in the scene
  std::optional<bool> shadows, softShadows, skipEmpty;
  // The scene's model, dtype and filter: overridden in the Scene itself
  // (scene/overrides.h), as for every command.
};

/// Everything needed to render `scene` (which must outlive the result): its
/// blocks with the overrides applied, the work and image checked against the
/// limits, and the volume the mode traces: the one `given` returns (called
/// only when the mode traces a volume, after the scene's blocks are checked;
/// checked by useVolume, errors name `volumeName`) or, when `given` is
/// empty, one voxelized now into `storage`. Errors name `sceneName`.
RenderInputs prepareRender(const Scene& scene, const std::string& sceneName,
                           const RenderOverrides& overrides,
                           const std::function<const Volume&()>& given,
                           const std::string& volumeName, Volume& storage);

/// The half-space profile the "distance" reconstruction inverts: when the
/// volume's provenance (volsample_model) says the distance model made it, the
/// inputs' model is that model and no object is sampled data; else null (the
/// tracer then reconstructs the density by the cubic B-spline).
const DensityTable* distanceProfile(const RenderInputs& inputs, const Volume& volume,
                                    const Eq1Tables& tables);

/// Renders from a volume made earlier (`render --volume`, Python's volume=):
/// checks that it lies on the scene's grid, takes the model and filter it was
/// made with from its volsample_* keys, and each object's threshold from it
/// (or `threshold`). Errors name `volumeName` (and `sceneName` for the grid).
void useVolume(RenderInputs& inputs, const Volume& volume, const std::string& volumeName,
               const std::string& sceneName, std::optional<double> threshold);

/// Linear RGB in [0, 1] → 8-bit sRGB PNG pixels (row 0 at the top).
std::vector<std::uint8_t> toSrgb8(const std::vector<float>& linearRgb);

}  // namespace vs
