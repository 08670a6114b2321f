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
#include "volsample/core/strings.h"
#include "volsample/render/accuracy.h"
#include "volsample/render/reconstruction.h"
#include "volsample/render/render_settings.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_cli {

namespace {

struct AccuracyArgs {
  std::vector<std::string> dtypes{"uint8", "float32"};
  std::vector<std::string> normals{"bspline"};
  std::vector<std::string> reconstructions = vs::namesOf(vs::reconstructionInfos());
  bool reconstructionsGiven = false;  // --reconstruction on the command line
  std::string study = "all";
  double cubeSide = 40.0, cylinderRadius = 20.0, cylinderHeight = 30.0;
  std::string model = "distance", kernel{vs::kernelName(vs::FilterSpec{}.kernel)}, imageDir;
  double filterRadius = 3.0, sphereRadius = 40.0, step = 0.5;
  int dims = 96, width = 256, bisection = 8;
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
      "| dtype | mode | reconstruction | edge pixels | RMSE | bias | max abs |\n"
      "|---|---|---|---|---|---|---|\n");
  // --reconstruction given: the discrete modes with each; else the scene's.
  std::vector<std::optional<vs::Reconstruction>> recs;
  if (a.reconstructionsGiven)
    for (const std::string& r : a.reconstructions) recs.push_back(vs::parseReconstruction(r));
  else
    recs.push_back(std::nullopt);
  for (const std::string& dt : a.dtypes) {
    vs::VoxelizeOptions vo;
    vo.model = in.model;
    vo.filter = in.filter;
    vo.dtype = vs::parseDType(dt);
    const vs::Volume volume = vs::voxelize(scene.grid, scene.objects, vo).volume;
    in.volume = &volume;
    in.thresholds = vs::objectThresholds(scene, in.model, in.filter, &volume, std::nullopt);
    const vs::Reconstruction sceneRec = in.settings.reconstruction;
    for (std::size_t q = 0; q < recs.size(); ++q) {
      in.settings.reconstruction = recs[q].value_or(sceneRec);
      const std::string recName(vs::reconstructionName(in.settings.reconstruction));
      for (const vs::EdgeStats& s : vs::antialiasStudy(in, a.spp)) {
        const bool analytic = s.mode.rfind("analytic", 0) == 0;
        if (analytic && q > 0) continue;  // the same for every reconstruction
        std::printf("| %s | %s | %s | %llu | %.4f | %+.4f | %.3f |\n", dt.c_str(), s.mode.c_str(),
                    analytic ? "" : recName.c_str(), (unsigned long long)s.pixels, s.rmse, s.bias,
                    s.maxAbs);
      }
    }
  }
  return 0;
}

// The study's options for one row.
vs::AccuracyOptions studyOptions(const AccuracyArgs& a, const std::string& dt,
                                 const std::string& rec, const std::string& hit,
                                 const std::string& nm) {
  vs::AccuracyOptions o;
  o.dims = a.dims;
  o.radius = a.sphereRadius;
  o.cubeSide = a.cubeSide;
  o.cylinderRadius = a.cylinderRadius;
  o.cylinderHeight = a.cylinderHeight;
  o.center = vs::Vec3(0.5 * a.dims) + vs::Vec3(-0.27, 0.41, -0.12);
  const vs::SceneOverrides overrides = overridesOf(a);
  o.model = *overrides.model;
  vs::applyOverrides(o.filter, overrides);
  o.dtype = vs::parseDType(dt);
  o.reconstruction = vs::parseReconstruction(rec);
  // "own": a reconstruction with its own hits and normals (forEachRow); the
  // trilinear options' defaults then, which it ignores.
  o.normals = vs::parseGradientMethod(nm == "own" ? "central" : nm);
  o.cubicHits = hit == "tricubic";
  o.step = a.step;
  o.bisectionLevels = a.bisection;
  o.width = a.width;
  return o;
}

// Each row: dtype x reconstruction x (for trilinear) hits x normals; the
// cubic and distance reconstructions have their own hits and normals.
template <class F>
void forEachRow(const AccuracyArgs& a, F&& row) {
  for (const std::string& dt : a.dtypes)
    for (const std::string& rec : a.reconstructions) {
      if (rec != "trilinear") {
        row(dt, rec, std::string("own"), std::string("own"));
        continue;
      }
      for (const std::string& hit : a.hits)
        for (const std::string& nm : a.normals) row(dt, rec, hit, nm);
    }
}

void writeImages(const AccuracyArgs& a, const vs::AccuracyReport& r, const std::string& study,
                 const std::string& tag, bool normals) {
  if (a.imageDir.empty()) return;
  std::filesystem::create_directories(a.imageDir);
  // Surface errors in the bins (0.005, 0.01, 0.1 voxel); normals 0.05, 0.3, 1 degree.
  const double sb[3] = {0.005, 0.01, 0.1}, nb[3] = {0.05, 0.3, 1.0};
  const std::filesystem::path dir(a.imageDir);
  vs::writePng(vs::errorImage(r, r.surfaceError, sb),
               (dir / fmt::format("{}-surface-{}.png", study, tag)).string());
  if (normals)
    vs::writePng(vs::errorImage(r, r.normalError, nb),
                 (dir / fmt::format("{}-normal-{}.png", study, tag)).string());
}

int runAccuracy(const AccuracyArgs& a) {
  // CLI11's range checks let NaN through.
  for (auto [v, name] :
       {std::pair{a.step, "--step"}, std::pair{a.filterRadius, "--radius"},
        std::pair{a.sphereRadius, "--sphere-radius"}, std::pair{a.cubeSide, "--cube-side"},
        std::pair{a.cylinderRadius, "--cylinder-radius"},
        std::pair{a.cylinderHeight, "--cylinder-height"}})
    if (!std::isfinite(v)) throw vs::Error(fmt::format("{}: must be a finite number", name));
  if (a.antialias) return runAntialiasStudy(a);
  const bool all = a.study == "all";
  const bool sphere = all || a.study == "sphere" || a.study == "both";
  const bool cube = all || a.study == "cube" || a.study == "both";
  const bool cylinder = all || a.study == "cylinder";
  const bool notch = all || a.study == "notch";
  auto tagOf = [](const std::string& dt, const std::string& rec, const std::string& hit,
                  const std::string& nm) {
    return rec == "trilinear" ? fmt::format("{}-{}-{}-{}", dt, rec, hit, nm)
                              : fmt::format("{}-{}", dt, rec);
  };
  if (sphere) {
    std::printf(
        "Sphere, radius %g voxels, %dx%d rays: surface error | |hit - c| - r | (voxels), normal "
        "error at the hit's own point (degrees)\n\n",
        a.sphereRadius, a.width, a.width);
    std::printf(
        "| dtype | reconstruction | hits | normals | rays hit | surface mean | surface p99 | "
        "surface max | isect max rim | normal mean ° | normal p99 ° | normal max ° | false hits | "
        "false misses |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    forEachRow(a, [&](const std::string& dt, const std::string& rec, const std::string& hit,
                      const std::string& nm) {
      const vs::AccuracyReport r = vs::sphereAccuracy(studyOptions(a, dt, rec, hit, nm));
      std::printf(
          "| %s | %s | %s | %s | %llu | %.5f | %.5f | %.5f | %.4f | %.3f | %.3f | %.3f | %llu | "
          "%llu |\n",
          dt.c_str(), rec.c_str(), hit.c_str(), nm.c_str(), (unsigned long long)r.surface.count,
          r.surface.mean, r.surface.p99, r.surface.max, r.rimIntersection.max, r.normal.mean,
          r.normal.p99, r.normal.max, (unsigned long long)r.falseHits,
          (unsigned long long)r.falseMisses);
      writeImages(a, r, "sphere", tagOf(dt, rec, hit, nm), true);
    });
  }
  // The solids with sharp edges: the same table for each.
  auto solidTable = [&](const char* study, const std::string& title,
                        vs::AccuracyReport (*run)(const vs::AccuracyOptions&)) {
    std::printf(
        "\n%s, %dx%d rays: distance of each hit from the true solid, of the hits within 2 voxels "
        "of an edge, of the false hits; depth of the false misses in the solid (voxels); normals "
        "on the faces (degrees)\n\n",
        title.c_str(), a.width, a.width);
    std::printf(
        "| dtype | reconstruction | hits | normals | rays hit | hit mean | hit p99 | hit max | "
        "edge p99 | edge max | face normal max ° | false hits | their max | false misses | their "
        "max depth |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    forEachRow(a, [&](const std::string& dt, const std::string& rec, const std::string& hit,
                      const std::string& nm) {
      const vs::AccuracyReport r = run(studyOptions(a, dt, rec, hit, nm));
      std::printf(
          "| %s | %s | %s | %s | %llu | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f | %llu | %.4f | "
          "%llu | %.4f |\n",
          dt.c_str(), rec.c_str(), hit.c_str(), nm.c_str(), (unsigned long long)r.surface.count,
          r.surface.mean, r.surface.p99, r.surface.max, r.edgeSurface.p99, r.edgeSurface.max,
          r.normal.max, (unsigned long long)r.falseHits, r.falseHitDistance.max,
          (unsigned long long)r.falseMisses, r.falseMissDepth.max);
      writeImages(a, r, study, tagOf(dt, rec, hit, nm), true);
    });
  };
  if (cube)
    solidTable("cube",
               fmt::format("Cube, side {:g} voxels, rotated about an oblique axis", a.cubeSide),
               &vs::cubeAccuracy);
  if (cylinder)
    solidTable("cylinder",
               fmt::format("Cylinder, radius {:g} and height {:g} voxels, oblique axis (its rims "
                           "are curved creases)",
                           a.cylinderRadius, a.cylinderHeight),
               &vs::cylinderAccuracy);
  if (notch)
    solidTable("notch",
               fmt::format("Cube, side {:g} voxels, as above, minus the octant facing the camera "
                           "(a CSG difference: three concave edges and a concave corner)",
                           a.cubeSide),
               &vs::notchAccuracy);
  return 0;
}

}  // namespace

Subcommand addAccuracyCommand(CLI::App& app) {
  auto a = std::make_shared<AccuracyArgs>();
  CLI::App* c = app.add_subcommand(
      "accuracy",
      "Hit and normal errors of the discrete ray tracer on a sphere (Figs. 9, 10), a rotated "
      "cube and a tilted cylinder, per voxel type and reconstruction");
  c->add_option("--dtype", a->dtypes, "Voxel types to study. Default: uint8 float32")
      ->check(CLI::IsMember(dtypeNames()));
  c->add_option("--study", a->study,
                "sphere, cube, cylinder, notch (the cube minus an octant), both (sphere and cube) "
                "or all. Default: all")
      ->check(CLI::IsMember({"sphere", "cube", "cylinder", "notch", "both", "all"}));
  c->add_option("--reconstruction", a->reconstructions,
                "Reconstructions (render --reconstruction). Default: every one (with "
                "--antialias: the scene's)")
      ->check(CLI::IsMember(vs::namesOf(vs::reconstructionInfos())))
      ->each([a](const std::string&) { a->reconstructionsGiven = true; });
  c->add_option("--normals", a->normals,
                "Normal estimators of the trilinear reconstruction (the others use their own "
                "gradient). Default: bspline")
      ->check(CLI::IsMember({"central", "catmull-rom", "bspline"}));
  c->add_option("--hits", a->hits,
                "Hits of the trilinear reconstruction: trilinear (the paper's) and/or tricubic. "
                "Default: trilinear")
      ->check(CLI::IsMember({"trilinear", "tricubic"}));
  c->add_option("--model", a->model, "Density model. Default: distance")
      ->check(CLI::IsMember(modelNames()));
  c->add_option("--filter", a->kernel, "Filter: " + kernelList() + ". Default: bartlett")
      ->check(CLI::IsMember(kernelNames()));
  c->add_option("--radius", a->filterRadius, "Filter radius in voxels. Default: 3")
      ->check(CLI::Range(0.5, 64.0));
  c->add_option("--sphere-radius", a->sphereRadius, "Sphere radius in voxels. Default: 40")
      ->check(CLI::Range(2.0, 1000.0));
  c->add_option("--cube-side", a->cubeSide, "Cube side in voxels. Default: 40")
      ->check(CLI::Range(2.0, 1000.0));
  c->add_option("--cylinder-radius", a->cylinderRadius, "Cylinder radius in voxels. Default: 20")
      ->check(CLI::Range(1.0, 1000.0));
  c->add_option("--cylinder-height", a->cylinderHeight, "Cylinder height in voxels. Default: 30")
      ->check(CLI::Range(1.0, 1000.0));
  c->add_option("--dims", a->dims, "Grid size (cubic). Default: 96")->check(CLI::Range(8, 1024));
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
                "Write the error images here: sphere-surface-*.png, sphere-normal-*.png, "
                "cube-surface-*.png, cube-normal-*.png, cylinder-*.png, notch-*.png (green below "
                "0.005 voxel / 0.05°, yellow below 0.01 / 0.3°, red below 0.1 / 1°, magenta "
                "above; blue a false hit, white a false miss)");
  return {c, [a] { return runAccuracy(*a); }};
}

}  // namespace vs_cli
