// volsample accuracy: the intersection and normal accuracy study of Sec. 4
// (Figs. 9 and 10) on a volume sampled sphere; prints a Markdown table and
// optionally writes the colour-mapped error images.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "choices.h"
#include "commands.h"
#include "volsample/core/error.h"
#include "volsample/render/accuracy.h"
#include "volsample/render/render_settings.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_cli {

namespace {

struct AccuracyArgs {
  std::vector<std::string> dtypes{"uint8", "uint16", "float32"};
  std::vector<std::string> normals{"central", "catmull-rom", "bspline"};
  std::string model = "distance", kernel = "bartlett", imageDir;
  double filterRadius = 3.0, sphereRadius = 24.0, step = 0.5;
  int dims = 64, width = 256, bisection = 8;
  std::vector<std::string> hits{"trilinear"};
  bool antialias = false;
  std::string scene;
  int spp = 256;
};

// --model, --filter and --radius (they always have a value here).
vs::SceneOverrides overridesOf(const AccuracyArgs& a) {
  return vs::parseOverrides(a.model, std::nullopt, a.kernel, a.filterRadius);
}

// The antialiasing study: every single-ray mode against the analytic reference.
int runAntialiasStudy(const AccuracyArgs& a) {
  const bool builtIn = a.scene.empty() || a.scene == "sphere";
  vs::Scene scene =
      builtIn ? vs::parseScene(vs::antialiasStudyScene(a.scene == "sphere"), "antialias study")
              : vs::loadScene(a.scene);
  vs::applyOverrides(scene, overridesOf(a));
  vs::RenderInputs in = vs::renderInputsFromScene(scene, builtIn ? "antialias study" : a.scene);
  in.model = scene.model;
  in.filter = scene.filter;
  in.settings.normals = vs::parseGradientMethod(a.normals.front());
  std::printf(
      "| dtype | mode | edge pixels | RMSE | bias | max abs |\n|---|---|---|---|---|---|\n");
  for (const std::string& dt : a.dtypes) {
    vs::VoxelizeOptions vo;
    vo.model = in.model;
    vo.filter = in.filter;
    vo.dtype = vs::parseDType(dt);
    const vs::Volume volume = vs::voxelize(scene.grid, scene.objects, vo).volume;
    in.volume = &volume;
    in.thresholds = vs::objectThresholds(scene, in.model, in.filter, &volume, std::nullopt);
    for (const vs::EdgeStats& s : vs::antialiasStudy(in, a.spp))
      std::printf("| %s | %s | %llu | %.4f | %+.4f | %.3f |\n", dt.c_str(), s.mode.c_str(),
                  (unsigned long long)s.pixels, s.rmse, s.bias, s.maxAbs);
  }
  return 0;
}

int runAccuracy(const AccuracyArgs& a) {
  // CLI11's range checks let NaN through.
  for (auto [v, name] : {std::pair{a.step, "--step"}, std::pair{a.filterRadius, "--radius"},
                         std::pair{a.sphereRadius, "--sphere-radius"}})
    if (!std::isfinite(v)) throw vs::Error(fmt::format("{}: must be a finite number", name));
  if (a.antialias) return runAntialiasStudy(a);
  std::printf(
      "| dtype | hits | normals | rays hit | isect mean | isect rms | isect max core | isect max "
      "rim | "
      "surface max | "
      "normal mean ° | normal rms ° | normal max core ° | normal max rim ° | false hits | false "
      "misses |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& dt : a.dtypes)
    for (const std::string& hit : a.hits)
      for (const std::string& nm : a.normals) {
        vs::AccuracyOptions o;
        o.dims = a.dims;
        o.radius = a.sphereRadius;
        o.center = vs::Vec3(0.5 * a.dims) + vs::Vec3(-0.27, 0.41, -0.12);
        const vs::SceneOverrides overrides = overridesOf(a);
        o.model = *overrides.model;
        vs::applyOverrides(o.filter, overrides);
        o.dtype = vs::parseDType(dt);
        o.normals = vs::parseGradientMethod(nm);
        o.cubicHits = hit == "tricubic";
        o.step = a.step;
        o.bisectionLevels = a.bisection;
        o.width = a.width;
        const vs::AccuracyReport r = vs::sphereAccuracy(o);
        std::printf(
            "| %s | %s | %s | %llu | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f | %.3f | %.3f | %.3f "
            "| %llu | %llu "
            "|\n",
            dt.c_str(), hit.c_str(), nm.c_str(), (unsigned long long)r.intersection.count,
            r.intersection.mean, r.intersection.rms, r.coreIntersection.max, r.rimIntersection.max,
            r.surface.max, r.normal.mean, r.normal.rms, r.coreNormal.max, r.rimNormal.max,
            (unsigned long long)r.falseHits, (unsigned long long)r.falseMisses);
        if (!a.imageDir.empty()) {
          std::filesystem::create_directories(a.imageDir);
          const double ib[3] = {0.05, 0.1, 0.2}, nb[3] = {0.5, 1.0, 1.5};
          const std::filesystem::path dir(a.imageDir);
          vs::writePng(
              vs::errorImage(r, r.intersectionError, ib),
              (dir / fmt::format("accuracy-intersection-{}-{}-{}.png", dt, hit, nm)).string());
          vs::writePng(vs::errorImage(r, r.normalError, nb),
                       (dir / fmt::format("accuracy-normal-{}-{}-{}.png", dt, hit, nm)).string());
        }
      }
  return 0;
}

}  // namespace

Subcommand addAccuracyCommand(CLI::App& app) {
  auto a = std::make_shared<AccuracyArgs>();
  CLI::App* c = app.add_subcommand(
      "accuracy",
      "Intersection and normal errors of the discrete ray tracer on a sphere (Figs. 9, 10)");
  c->add_option("--dtype", a->dtypes, "Voxel types to study. Default: uint8 uint16 float32")
      ->check(CLI::IsMember(dtypeNames()));
  c->add_option("--normals", a->normals, "Normal estimators. Default: central catmull-rom bspline")
      ->check(CLI::IsMember({"central", "catmull-rom", "bspline"}));
  c->add_option("--hits", a->hits,
                "Hit reconstruction: trilinear (the paper's) and/or tricubic. Default: trilinear")
      ->check(CLI::IsMember({"trilinear", "tricubic"}));
  c->add_option("--model", a->model, "Density model. Default: distance")
      ->check(CLI::IsMember(modelNames()));
  c->add_option("--filter", a->kernel, "Filter: " + kernelList() + ". Default: bartlett")
      ->check(CLI::IsMember(kernelNames()));
  c->add_option("--radius", a->filterRadius, "Filter radius in voxels. Default: 3")
      ->check(CLI::Range(0.5, 64.0));
  c->add_option("--sphere-radius", a->sphereRadius, "Sphere radius in voxels. Default: 24")
      ->check(CLI::Range(2.0, 1000.0));
  c->add_option("--dims", a->dims, "Grid size (cubic). Default: 64")->check(CLI::Range(8, 1024));
  c->add_option("--width", a->width, "Image side in pixels. Default: 256")
      ->check(CLI::Range(8, 4096));
  c->add_option("--step", a->step, "Ray step in voxels. Default: 0.5")
      ->check(CLI::Range(0.01, 4.0));
  c->add_option("--bisection-levels", a->bisection, "Binary search levels. Default: 8")
      ->check(CLI::Range(0, 40));
  c->add_flag("--antialias", a->antialias,
              "Instead: the antialiasing study. Renders --scene (default: a built-in sphere, "
              "tilted box and disk) flat-shaded with every single-ray mode and prints edge RMSE "
              "and bias against the analytic tracer at --spp samples per pixel");
  c->add_option("--scene", a->scene,
                "Scene for --antialias (its camera and render size), or 'sphere' for the "
                "built-in sphere alone");
  c->add_option("--spp", a->spp, "Reference samples per pixel for --antialias. Default: 256")
      ->check(CLI::Range(4, 4096));
  c->add_option("--image-dir", a->imageDir,
                "Write accuracy-intersection-*.png and accuracy-normal-*.png here");
  return {c, [a] { return runAccuracy(*a); }};
}

}  // namespace vs_cli
