// volsample render: voxelize a scene (or read its volume) and ray trace it.
// docs/RENDER.md describes every option; the spec's part is
//   volsample render SCENE.json -o IMAGE.png [--volume IN.nrrd] [--width W]
//                    [--height H] [--aov-dir DIR]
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
#include "volsample/io/pfm.h"
#include "volsample/io/png.h"
#include "volsample/io/volume_formats.h"
#include "volsample/render/reconstruction.h"
#include "volsample/render/render.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_cli {

namespace {

struct RenderArgs {
  std::string scene, output, volume, aovDir;
  std::optional<int> width, height, maxDepth, bisection, spp, threads;
  std::optional<double> step, threshold;
  std::optional<std::string> tracer, antialias, shading, normals, hits, reconstruction, model,
      dtype, kernel;
  std::optional<double> radius, sigma;
  bool noShadows = false, hardShadows = false, noSkip = false, stats = false;
};

// CLI11's range checks let NaN through (every comparison is false): check here.
void checkOption(const std::optional<double>& v, const char* name, double lo, double hi) {
  if (v && !(*v >= lo && *v <= hi))
    throw vs::Error(fmt::format("{}: must be in [{:g}, {:g}] (got {})", name, lo, hi, *v));
}

int runRender(const RenderArgs& a) {
  checkOption(a.step, "--step", 0.01, 4.0);
  checkOption(a.threshold, "--threshold", 1e-6, 1.0 - 1e-6);
  checkOption(a.radius, "--radius", 1e-6, 64.0);
  checkOption(a.sigma, "--sigma", 1e-6, 1e6);
  vs::Scene scene = vs::loadScene(a.scene);
  // Command-line options override the scene file (spec): its voxelization ...
  vs::applyOverrides(scene, vs::parseOverrides(a.model, a.dtype, a.kernel, a.radius, a.sigma));
  // ... and its render block.
  vs::RenderOverrides o;
  o.width = a.width;
  o.height = a.height;
  o.tracer = a.tracer;
  o.antialias = a.antialias;
  o.shading = a.shading;
  o.normals = a.normals;
  o.hits = a.hits;
  o.reconstruction = a.reconstruction;
  o.step = a.step;
  o.threshold = a.threshold;
  o.bisectionLevels = a.bisection;
  o.maxDepth = a.maxDepth;
  o.spp = a.spp;
  o.threads = a.threads;
  if (a.noShadows) o.shadows = false;
  if (a.hardShadows) o.softShadows = false;
  if (a.noSkip) o.skipEmpty = false;
  // The volume: --volume, read when the mode traces one, or voxelized now.
  vs::Volume given, made;
  std::function<const vs::Volume&()> read;
  if (!a.volume.empty())
    read = [&]() -> const vs::Volume& { return given = vs::readVolume(a.volume); };
  const vs::RenderInputs in = vs::prepareRender(scene, a.scene, o, read, a.volume, made);

  const vs::RenderOutput out = vs::render(in);

  // Outputs: the AOVs first, then the PNG; a failure removes what was written.
  std::vector<std::string> written;
  try {
    if (!a.aovDir.empty()) {
      std::filesystem::create_directories(a.aovDir);
      const std::filesystem::path dir(a.aovDir);
      for (auto [name, data] :
           {std::pair{"position.pfm", &out.position}, std::pair{"normal.pfm", &out.normal},
            std::pair{"color.pfm", &out.color}}) {
        const std::string path = (dir / name).string();
        vs::writePfm({out.width, out.height, 3, *data}, path);
        written.push_back(path);
      }
    }
    vs::Image img;
    img.width = out.width, img.height = out.height, img.channels = 3;
    img.pixels = vs::toSrgb8(out.color);
    vs::writePng(img, a.output);
  } catch (...) {
    for (const std::string& p : written) std::remove(p.c_str());
    throw;
  }
  if (a.stats) {
    const auto& st = out.stats;
    const double rays = double(st.primaryRays + st.shadowRays + st.reflectionRays);
    std::fprintf(stderr,
                 "rendered %dx%d in %.3f s: %llu primary, %llu shadow, %llu reflection rays "
                 "(%.2f M rays/s), %llu samples\n",
                 out.width, out.height, st.seconds, (unsigned long long)st.primaryRays,
                 (unsigned long long)st.shadowRays, (unsigned long long)st.reflectionRays,
                 rays / st.seconds / 1e6, (unsigned long long)st.samples);
  }
  return 0;
}

}  // namespace

Subcommand addRenderCommand(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand(
      "render", "Ray trace a scene: voxelize it (or read --volume) and trace the volume (Fig. 4)");
  c->add_option("scene", a->scene, "Scene file (JSON, see docs/SCENE.md)")->required();
  c->add_option("-o,--output", a->output, "Output image (.png, 8-bit sRGB)")->required();
  c->add_option("--volume", a->volume,
                "Trace this volume (" + extensionList(VolumeFiles::Readable) +
                    ") instead of voxelizing the scene; its grid must "
                    "be the scene's. Thresholds come from its volsample_object<i>_threshold keys");
  c->add_option("--width", a->width, "Image width in pixels. Default: render.width, else 512")
      ->check(CLI::Range(1, 16384));
  c->add_option("--height", a->height, "Image height in pixels. Default: render.height, else 512")
      ->check(CLI::Range(1, 16384));
  c->add_option("--aov-dir", a->aovDir,
                "Also write position.pfm, normal.pfm and color.pfm here (created if missing)");
  c->add_option("--tracer", a->tracer,
                "discrete (through the volume, Fig. 4) or analytic (exact ray-primitive "
                "intersection, the conventional ray tracer). Default: render.tracer, else discrete")
      ->check(CLI::IsMember({"discrete", "analytic"}));
  c->add_option("--spp", a->spp,
                "Analytic tracer: samples per pixel (Hammersley, box filter). Default: 1")
      ->check(CLI::Range(1, 4096));
  c->add_option("--antialias", a->antialias,
                "off, closeness (the paper's closeness ratio) or coverage (inverted density "
                "profile over the pixel footprint). Default: render.antialias, else coverage")
      ->check(CLI::IsMember({"off", "closeness", "coverage"}));
  c->add_option("--shading", a->shading, "phong or flat (material colour times coverage)")
      ->check(CLI::IsMember({"phong", "flat"}));
  c->add_option("--normals", a->normals,
                "Normal estimator: central (the paper's six samples), catmull-rom or bspline "
                "(tricubic gradients). Default: bspline")
      ->check(CLI::IsMember({"central", "catmull-rom", "bspline"}));
  c->add_option("--hits", a->hits,
                "Hit reconstruction: trilinear (Fig. 4) or tricubic (the trilinear hit refined on "
                "the Catmull-Rom interpolant). Default: render.hits, else trilinear")
      ->check(CLI::IsMember({"trilinear", "tricubic"}));
  c->add_option("--reconstruction", a->reconstruction,
                "The field traced: trilinear (the paper's), cubic (interpolating B-spline of "
                "the density) or distance (the distance model's inverted profile, cubic; "
                "cubic for other volumes). Default: render.reconstruction, else distance")
      ->check(CLI::IsMember(vs::namesOf(vs::reconstructionInfos())));
  c->add_option("--step", a->step, "Ray step in voxels. Default: render.step, else 0.5")
      ->check(CLI::Range(0.01, 4.0));
  c->add_option("--threshold", a->threshold,
                "Surface density for every object. Default: 0.5, or each object's own (paper)")
      ->check(CLI::Range(1e-6, 1.0 - 1e-6));
  c->add_option("--bisection-levels", a->bisection, "Binary search levels. Default: 8")
      ->check(CLI::Range(0, 40));
  c->add_option("--max-depth", a->maxDepth, "Reflection depth. Default: 2")
      ->check(CLI::Range(0, 16));
  c->add_flag("--no-shadows", a->noShadows, "No shadow rays");
  c->add_flag("--hard-shadows", a->hardShadows, "Shadow rays hit or miss (no partial blockage)");
  c->add_flag("--no-skip", a->noSkip, "No empty-space skipping: plain stepping along every ray");
  c->add_option("--model", a->model, "Density model when voxelizing (see voxelize --help)")
      ->check(CLI::IsMember(modelNames()));
  c->add_option("--dtype", a->dtype, "Voxel type when voxelizing")
      ->check(CLI::IsMember(dtypeNames()));
  c->add_option("--filter", a->kernel, "Filter when voxelizing: " + kernelList())
      ->check(CLI::IsMember(kernelNames()));
  c->add_option("--radius", a->radius, "Filter radius in voxels when voxelizing. Default: 3");
  c->add_option("--sigma", a->sigma, "Gaussian sigma in voxels. Default: radius / 2");
  c->add_option("--threads", a->threads, "Worker threads; 0 = all cores. Default: 0")
      ->check(CLI::NonNegativeNumber);
  c->add_flag("--stats", a->stats, "Print time, ray counts and rays/s on stderr");
  return {c, [a] { return runRender(*a); }};
}

}  // namespace vs_cli
