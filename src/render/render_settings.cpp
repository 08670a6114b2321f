#include "volsample/render/render_settings.h"

#include <set>

#include "volsample/core/json_at.h"
#include "volsample/render/render.h"

namespace vs {

std::string_view antialiasName(Antialias a) {
  switch (a) {
    case Antialias::Off:
      return "off";
    case Antialias::Closeness:
      return "closeness";
    case Antialias::Coverage:
      return "coverage";
  }
  return "?";
}

Antialias parseAntialias(std::string_view name) {
  if (name == "off") return Antialias::Off;
  if (name == "closeness") return Antialias::Closeness;
  if (name == "coverage") return Antialias::Coverage;
  throw Error(fmt::format("unknown antialias '{}' (expected off, closeness or coverage)", name));
}

std::string_view gradientMethodName(GradientMethod m) {
  switch (m) {
    case GradientMethod::Central:
      return "central";
    case GradientMethod::CatmullRom:
      return "catmull-rom";
    case GradientMethod::BSpline:
      return "bspline";
  }
  return "?";
}

GradientMethod parseGradientMethod(std::string_view name) {
  if (name == "central") return GradientMethod::Central;
  if (name == "catmull-rom") return GradientMethod::CatmullRom;
  if (name == "bspline") return GradientMethod::BSpline;
  throw Error(fmt::format(
      "unknown normal estimator '{}' (expected central, catmull-rom or bspline)", name));
}

namespace {

template <class F>
auto located(const JsonAt& n, F&& parse) {
  try {
    return parse();
  } catch (const Error& e) {
    n.fail(e.what());
  }
}

}  // namespace

void checkRenderWork(const RenderSettings& s, const std::string& where) {
  const double perPixel = s.tracer == TracerKind::Analytic ? double(s.spp) : 1.0;
  const double rays = double(s.width) * double(s.height) * perPixel;
  if (rays > kMaxPrimaryRays)
    throw Error(
        fmt::format("{}: {} x {} pixels x {} samples is {:.3g} primary rays, over the "
                    "limit of {:.3g}",
                    where, s.width, s.height, perPixel, rays, kMaxPrimaryRays));
}

RenderSettings parseRenderSettings(const nlohmann::json& j, const std::string& path) {
  RenderSettings s;
  if (j.is_null()) return s;
  const JsonAt n(j, path);
  if (!j.is_object()) n.fail(fmt::format("must be an object, got {}", j.type_name()));
  // The mode first: it decides which extra keys are allowed.
  if (n.has("mode")) {
    const JsonAt m = n.at("mode");
    s.mode = m.string();
    if (!findRenderMode(s.mode)) {
      std::string list;
      for (const RenderMode& mode : renderModes()) list += (list.empty() ? "" : ", ") + mode.name;
      m.fail(fmt::format("unknown mode '{}' (expected {})", s.mode, list));
    }
  }
  std::set<std::string> allowed = {"mode",
                                   "width",
                                   "height",
                                   "background",
                                   "threshold",
                                   "step",
                                   "bisection_levels",
                                   "max_depth",
                                   "shadows",
                                   "soft_shadows",
                                   "antialias",
                                   "shading",
                                   "normals",
                                   "tracer",
                                   "spp",
                                   "skip_empty",
                                   "brick_size",
                                   "ambient_light",
                                   "hits",
                                   "reconstruction"};
  const RenderMode* mode = findRenderMode(s.mode);
  for (const std::string& k : mode->keys) allowed.insert(k);
  n.requireObject(allowed);
  for (const std::string& k : mode->keys)
    if (n.has(k)) s.modeKeys[k] = j.at(k);

  if (n.has("width")) s.width = int(n.at("width").integer(1, 16384));
  if (n.has("height")) s.height = int(n.at("height").integer(1, 16384));
  if (n.has("background")) s.background = n.at("background").color();
  if (n.has("threshold")) {
    const JsonAt t = n.at("threshold");
    const double v = t.number();
    if (!(v > 0.0 && v < 1.0)) t.fail(fmt::format("must be in (0, 1) (got {:g})", v));
    s.threshold = v;
  }
  if (n.has("step")) {
    const JsonAt t = n.at("step");
    const double v = t.number();
    if (!(v >= 0.01 && v <= 4.0)) t.fail(fmt::format("must be in [0.01, 4] voxels (got {:g})", v));
    s.step = v;
  }
  if (n.has("bisection_levels")) s.bisectionLevels = int(n.at("bisection_levels").integer(0, 40));
  if (n.has("max_depth")) s.maxDepth = int(n.at("max_depth").integer(0, 16));
  if (n.has("shadows")) s.shadows = n.at("shadows").boolean();
  if (n.has("soft_shadows")) s.softShadows = n.at("soft_shadows").boolean();
  if (n.has("antialias")) {
    const JsonAt a = n.at("antialias");
    s.antialias = located(a, [&] { return parseAntialias(a.string()); });
  }
  if (n.has("shading")) {
    const JsonAt a = n.at("shading");
    const std::string v = a.string();
    if (v == "phong")
      s.shading = Shading::Phong;
    else if (v == "flat")
      s.shading = Shading::Flat;
    else
      a.fail(fmt::format("unknown shading '{}' (expected phong or flat)", v));
  }
  if (n.has("normals")) {
    const JsonAt a = n.at("normals");
    s.normals = located(a, [&] { return parseGradientMethod(a.string()); });
  }
  if (n.has("hits")) {
    const JsonAt a = n.at("hits");
    const std::string v = a.string();
    if (v == "trilinear" || v == "tricubic")
      s.cubicHits = v == "tricubic";
    else
      a.fail(fmt::format("unknown hit reconstruction '{}' (expected trilinear or tricubic)", v));
  }
  if (n.has("reconstruction")) {
    const JsonAt a = n.at("reconstruction");
    s.reconstruction = located(a, [&] { return parseReconstruction(a.string()); });
  }
  if (n.has("tracer")) {
    const JsonAt a = n.at("tracer");
    const std::string v = a.string();
    if (v == "discrete")
      s.tracer = TracerKind::Discrete;
    else if (v == "analytic")
      s.tracer = TracerKind::Analytic;
    else
      a.fail(fmt::format("unknown tracer '{}' (expected discrete or analytic)", v));
  }
  if (n.has("spp")) s.spp = int(n.at("spp").integer(1, 4096));
  if (n.has("skip_empty")) s.skipEmpty = n.at("skip_empty").boolean();
  if (n.has("brick_size")) s.brickSize = int(n.at("brick_size").integer(2, 64));
  if (n.has("ambient_light")) s.ambientLight = n.at("ambient_light").color();
  checkRenderWork(s, path);
  return s;
}

}  // namespace vs
