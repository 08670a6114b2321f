// The scene's "render" block and the render command's options, parsed into one
// struct (docs/INTERFACE.md "Rendering keys"; every key is listed in docs/SCENE.md).
//
// Keys common to every mode are parsed here. `mode` picks the renderer
// (render.h: renderModes()); keys that only one mode knows are listed in that
// mode's entry and kept as raw JSON in RenderSettings::modeKeys, so adding a
// mode adds its keys without touching this parser. Unknown keys are errors.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "volsample/core/math.h"
#include "volsample/render/reconstruction.h"
#include "volsample/render/sampler.h"

namespace vs {

enum class Antialias {
  Off,        // hit or miss
  Closeness,  // the paper's closeness ratio of near misses (Sec. 3)
  Coverage,   // pixel coverage from the inverted density profile (docs/RENDER.md)
};
enum class Shading { Phong, Flat };
enum class TracerKind { Discrete, Analytic };

struct RenderSettings {
  std::string mode = "surface";  // "surface": the discrete/analytic ray tracer
  int width = 512, height = 512;
  Vec3 background{0.0};
  std::optional<double> threshold;  // unset: 0.5, or each object's own (paper model)
  double step = 0.5;                // voxels, along the ray (Fig. 4's ray_stepping_incr)
  int bisectionLevels = 8;          // Fig. 4's Binary_Search levels
  int maxDepth = 2;                 // reflection bounces
  bool shadows = true;
  bool softShadows = true;
  Antialias antialias = Antialias::Coverage;  // the best measured (docs/RENDER.md)
  Shading shading = Shading::Phong;
  GradientMethod normals = GradientMethod::BSpline;
  bool cubicHits = false;  // "hits": "tricubic" (else "trilinear", the paper's)
  // The field traced (reconstruction.h): the most accurate within 1.5x the
  // paper's render time (docs/RENDER.md "Reconstructions"; "creases" is
  // sharper at edges for 1.7x); "trilinear" is the paper's.
  Reconstruction reconstruction = Reconstruction::Distance;
  TracerKind tracer = TracerKind::Discrete;
  int spp = 1;             // analytic tracer: samples per pixel (a square: 1, 4, 9, ...)
  bool skipEmpty = true;   // empty-space skipping (skip_grid.h); off = plain stepping
  int brickSize = 4;       // skip grid brick, voxels (4: fewest samples for the DDA steps it adds)
  Vec3 ambientLight{1.0};  // ambient term = material.ambient * colour * ambientLight
  int threads = 0;         // 0 = all cores
  nlohmann::json modeKeys = nlohmann::json::object();  // keys owned by the mode
};

/// Parses the "render" object (null = defaults) for the modes known to
/// renderModes(). Errors name the key path: "render.step: must be positive".
RenderSettings parseRenderSettings(const nlohmann::json& j, const std::string& path = "render");

/// The most primary rays one render may ask for (width x height x samples per
/// pixel): about 4.3e9, an hour or more of tracing on a workstation.
constexpr double kMaxPrimaryRays = 4294967296.0;

/// Throws vs::Error (naming `where`) when the settings ask for more than
/// kMaxPrimaryRays primary rays, before any work starts.
void checkRenderWork(const RenderSettings& s, const std::string& where = "render");

std::string_view antialiasName(Antialias a);
Antialias parseAntialias(std::string_view name);  // throws vs::Error
GradientMethod parseGradientMethod(std::string_view name);
std::string_view gradientMethodName(GradientMethod m);

}  // namespace vs
