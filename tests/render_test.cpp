// Rendering (issue 4): reflections, antialiasing against a supersampled
// analytic reference, thread independence, render settings, the accuracy study,
// AOV files and bad input through the real CLI.
#include "volsample/render/render.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/nrrd.h"
#include "volsample/io/pfm.h"
#include "volsample/io/png.h"
#include "volsample/render/accuracy.h"
#include "volsample/render/camera.h"
#include "volsample/render/coverage.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/sampler.h"
#include "volsample/render/skip_grid.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {
namespace {

// --- Whole renders -----------------------------------------------------------------------

struct Rendered {
  Scene scene;
  Volume volume;
  RenderInputs in;
};

std::unique_ptr<Rendered> prepare(const std::string& json, DType dtype = DType::UInt8) {
  auto r = std::make_unique<Rendered>();
  r->scene = parseScene(json, "scene.json");
  VoxelizeOptions o;
  o.dtype = dtype;
  o.model = r->scene.model;
  r->volume = voxelize(r->scene.grid, r->scene.objects, o).volume;
  RenderInputs& in = r->in;
  in = renderInputsFromScene(r->scene, "scene.json");
  in.volume = &r->volume;
  in.model = r->scene.model;
  in.thresholds = objectThresholds(r->scene, in.model, in.filter, &r->volume, std::nullopt);
  return r;
}

Vec3 pixelAt(const RenderOutput& o, double px, double py) {
  const std::size_t i = (std::size_t(py) * o.width + std::size_t(px)) * 3;
  return Vec3(o.color[i], o.color[i + 1], o.color[i + 2]);
}

// A red self-lit sphere above a perfect black mirror, seen at 45° (orthographic).
const char* kMirrorScene = R"({
  "grid": { "dims": [48, 48, 48] },
  "objects": [
    { "type": "sphere", "center": [24, 30, 18], "radius": 5,
      "material": { "color": [1, 0, 0], "ambient": 1, "diffuse": 0, "specular": 0 } },
    { "type": "box", "min": [2, 2, 4], "max": [46, 46, 8],
      "material": { "color": [0, 0, 0], "ambient": 0, "diffuse": 0, "specular": 0,
                    "reflectivity": 1 } } ],
  "camera": { "type": "orthographic", "eye": [24, -4.284, 36.284], "look_at": [24, 24, 8],
              "up": [0, 0, 1], "width": 40 },
  "lights": [],
  "render": { "width": 48, "height": 48, "background": [0, 0, 1], "antialias": "off" }
})";

TEST(Render, AMirrorReflectsAKnownConfiguration) {
  for (TracerKind tk : {TracerKind::Discrete, TracerKind::Analytic}) {
    auto r = prepare(kMirrorScene);
    r->in.settings.tracer = tk;
    const RenderOutput out = render(r->in);
    const Camera& cam = r->in.camera;
    // The sphere directly, and its mirror image at z' = 2 * 8 - 18 = -2.
    const auto direct = cam.project(Vec3(24, 30, 18), 48, 48);
    const auto image = cam.project(Vec3(24, 30, -2), 48, 48);
    const auto bare = cam.project(Vec3(10, 24, 8), 48, 48);  // reflects the background
    const Vec3 d = pixelAt(out, direct->x, direct->y), m = pixelAt(out, image->x, image->y),
               b = pixelAt(out, bare->x, bare->y);
    EXPECT_GT(d.x, 0.9);
    EXPECT_GT(m.x, 0.9) << "the reflection";
    EXPECT_LT(m.z, 0.1);
    EXPECT_GT(b.z, 0.9) << "the mirror shows the background";
    EXPECT_LT(b.x, 0.1);
    // Without reflectivity the mirror is black where the reflection was.
    r->in.materials[1].reflectivity = 0.0;
    const RenderOutput dull = render(r->in);
    EXPECT_LT(pixelAt(dull, image->x, image->y).x, 0.05);
  }
}

// Flat-shaded white sphere and tilted box on black: silhouettes only.
const char* kEdgeScene = R"({
  "grid": { "dims": [40, 40, 40] },
  "objects": [
    { "type": "sphere", "center": [14.3, 20.2, 20.1], "radius": 8.4, "material": {"color": [1, 1, 1]} },
    { "type": "box", "center": [28.1, 20.3, 19.7], "size": [9, 14, 11], "rotate": [20, 30, 17],
      "material": {"color": [1, 1, 1]} } ],
  "camera": { "type": "orthographic", "eye": [20, -20, 20], "look_at": [20, 20, 20], "width": 36 },
  "render": { "width": 48, "height": 48, "shading": "flat" }
})";

// RMSE and mean error over the pixels near an edge of the reference.
std::pair<double, double> edgeError(const RenderOutput& a, const RenderOutput& ref) {
  double se = 0.0, sum = 0.0;
  int n = 0;
  for (int y = 1; y + 1 < ref.height; ++y)
    for (int x = 1; x + 1 < ref.width; ++x) {
      double lo = 1, hi = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const double v = ref.color[((y + dy) * ref.width + x + dx) * 3];
          lo = std::min(lo, v), hi = std::max(hi, v);
        }
      if (hi - lo < 0.05) continue;  // not near an edge
      const double e = a.color[(y * a.width + x) * 3] - ref.color[(y * ref.width + x) * 3];
      se += e * e, sum += e, ++n;
    }
  return {std::sqrt(se / n), sum / n};
}

TEST(Render, AntialiasModesAgainstASupersampledAnalyticReference) {
  auto r = prepare(kEdgeScene, DType::UInt8);
  r->in.settings.tracer = TracerKind::Analytic;
  r->in.settings.spp = 64;
  const RenderOutput ref = render(r->in);
  r->in.settings.spp = 1;
  const auto jagged = edgeError(render(r->in), ref);
  r->in.settings.tracer = TracerKind::Discrete;
  std::map<Antialias, std::pair<double, double>> err;
  for (Antialias a : {Antialias::Off, Antialias::Closeness, Antialias::Coverage}) {
    r->in.settings.antialias = a;
    const RenderOutput out = render(r->in);
    err[a] = edgeError(out, ref);
    int partial = 0;
    for (std::size_t i = 0; i < out.color.size(); i += 3)
      partial += out.color[i] > 0.02 && out.color[i] < 0.98;
    if (a == Antialias::Off)
      EXPECT_EQ(partial, 0) << "hit or miss";
    else
      EXPECT_GT(partial, 40) << antialiasName(a);
  }
  // Stated in docs/RENDER.md: coverage is the best single-ray estimate and has
  // no bias; the paper's closeness ratio is smooth but bloats silhouettes.
  EXPECT_LT(err[Antialias::Coverage].first, 0.7 * err[Antialias::Off].first);
  EXPECT_LT(err[Antialias::Coverage].first, err[Antialias::Closeness].first);
  EXPECT_LT(std::abs(err[Antialias::Coverage].second), 0.06) << "coverage is nearly unbiased";
  EXPECT_GT(err[Antialias::Closeness].second, 0.1) << "closeness bloats silhouettes";
  EXPECT_NEAR(err[Antialias::Off].first, jagged.first, 0.1) << "off is as jagged as 1 spp";
}

// A box whose top face looks at the camera: its silhouette is a sharp edge
// whose near face faces the camera (as the cone's base rim in Figure 5).
const char* kFaceOnBoxScene = R"({
  "grid": { "dims": [48, 48, 48] },
  "objects": [
    { "type": "box", "center": [24.3, 23.8, 22.6], "size": [26, 20, 14], "rotate": [8, -6, 23],
      "material": {"color": [1, 1, 1]} } ],
  "camera": { "type": "orthographic", "eye": [24, 24, 70], "look_at": [24, 24, 24], "up": [0, 1, 0],
              "width": 40 },
  "render": { "width": 64, "height": 64, "shading": "flat" }
})";

TEST(Render, CoverageAntialiasesSharpSilhouettesWithTheCreaseModel) {
  // The crease model draws the box's edges sharp; coverage then takes each
  // silhouette pixel's share from the edge itself: outside from the field's
  // peak beside the edge (the samples' parabola misses its kink), inside from
  // the ray's distance to the edge (the hit's normal faces the camera, and the
  // chord's depth says nothing of the pixel). Edge RMSE: 0.150 with
  // antialiasing off; coverage 0.066 before, 0.038 now.
  auto r = prepare(kFaceOnBoxScene, DType::UInt8);
  r->in.settings.tracer = TracerKind::Analytic;
  r->in.settings.spp = 64;
  const RenderOutput ref = render(r->in);
  r->in.settings.tracer = TracerKind::Discrete;
  r->in.settings.reconstruction = Reconstruction::Creases;
  r->in.settings.antialias = Antialias::Off;
  const auto off = edgeError(render(r->in), ref);
  r->in.settings.antialias = Antialias::Coverage;
  const auto coverage = edgeError(render(r->in), ref);
  EXPECT_LT(coverage.first, 0.35 * off.first);
  EXPECT_LT(std::abs(coverage.second), 0.05) << "nearly unbiased";
}

TEST(Render, BitIdenticalForAnyThreadCount) {
  auto r = prepare(kMirrorScene);
  r->in.settings.antialias = Antialias::Coverage;
  r->in.settings.threads = 1;
  const RenderOutput a = render(r->in);
  r->in.settings.threads = 2;
  const RenderOutput b = render(r->in);
  ASSERT_EQ(a.color.size(), b.color.size());
  EXPECT_EQ(std::memcmp(a.color.data(), b.color.data(), a.color.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(a.position.data(), b.position.data(), a.position.size() * sizeof(float)),
            0);
}

TEST(Render, CreasesBitIdenticalForAnyThreadCount) {
  // The crease model's cells and fits are filled lazily by whichever thread
  // reaches them first (crease_model.h): the image must not depend on it.
  auto r = prepare(R"({
  "grid": { "dims": [40, 40, 40] },
  "objects": [
    { "type": "box", "center": [14.3, 20.2, 19.6], "size": [12, 14, 11], "rotate": [20, 30, 17] },
    { "type": "cylinder", "base": [28.1, 12.4, 14.2], "top": [27.2, 27.9, 24.3], "radius": 6 } ],
  "camera": { "type": "orthographic", "eye": [20, -20, 34], "look_at": [20, 20, 20], "width": 36 },
  "render": { "width": 96, "height": 96, "reconstruction": "creases", "antialias": "coverage" }
})");
  r->in.settings.threads = 1;
  const RenderOutput a = render(r->in);
  for (int threads : {2, 4}) {
    r->in.settings.threads = threads;
    const RenderOutput b = render(r->in);
    ASSERT_EQ(a.color.size(), b.color.size());
    EXPECT_EQ(std::memcmp(a.color.data(), b.color.data(), a.color.size() * sizeof(float)), 0)
        << threads << " threads";
  }
  EXPECT_GT(a.stats.primaryRays, 0u);
}

TEST(RenderSettings, BadKeysNameThePath) {
  auto fails = [](const std::string& json, const std::string& needle) {
    try {
      parseRenderSettings(nlohmann::json::parse(json));
      ADD_FAILURE() << json;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails(R"({"step": 0})", "render.step: must be in [0.01, 4] voxels");
  fails(R"({"width": 0})", "render.width: must be an integer in [1, 16384]");
  fails(R"({"height": 1e9})", "render.height: must be an integer in [1, 16384]");
  fails(R"({"width": 12.5})", "render.width: must be an integer");
  fails(R"({"antialias": "fxaa"})", "render.antialias: unknown antialias 'fxaa'");
  fails(R"({"mode": "xray"})", "render.mode: unknown mode 'xray'");
  fails(R"({"bisection": 3})", "render.bisection: unknown key");
  fails(R"({"background": [1, 2, 0]})", "render.background[1]: must be in [0, 1]");
  fails(R"({"threshold": 1.5})", "render.threshold: must be in (0, 1)");
  fails(R"({"soft_shadows": 1})", "render.soft_shadows: must be true or false");
  const RenderSettings s = parseRenderSettings(nlohmann::json::parse(
      R"({"width": 64, "height": 32, "antialias": "coverage", "shading": "flat", "normals": "bspline",
          "max_depth": 0, "soft_shadows": false, "threshold": 0.4})"));
  EXPECT_EQ(s.width, 64);
  EXPECT_EQ(s.height, 32);
  EXPECT_EQ(s.antialias, Antialias::Coverage);
  EXPECT_EQ(s.shading, Shading::Flat);
  EXPECT_EQ(s.normals, GradientMethod::BSpline);
  EXPECT_EQ(s.maxDepth, 0);
  EXPECT_FALSE(s.softShadows);
  EXPECT_EQ(*s.threshold, 0.4);
}

TEST(Accuracy, SphereStudyMeetsThePapersBoundsWithUint8) {
  AccuracyOptions o;
  o.dims = 40;
  o.radius = 14;
  o.center = Vec3(19.73, 20.41, 19.88);
  o.width = 64;
  o.normals = GradientMethod::BSpline;
  const AccuracyReport r = sphereAccuracy(o);
  EXPECT_GT(r.intersection.count, 2000u);
  EXPECT_LT(r.coreIntersection.max, 0.1);
  EXPECT_LT(r.surface.max, 0.05);
  EXPECT_LT(r.normal.max, 1.0);
  EXPECT_LT(r.falseHits + r.falseMisses, 20u);
}

// --- Files ---------------------------------------------------------------------------------

using test::listing;
using test::readFile;
using test::TempDir;
using test::writeFile;

TEST(Pfm, RoundTripsAndStoresRowsBottomToTop) {
  TempDir d;
  PfmImage img{3, 2, 3, {}};
  for (int i = 0; i < 18; ++i) img.pixels.push_back(float(i));
  writePfm(img, (d / "a.pfm").string());
  const std::string bytes = readFile(d / "a.pfm");
  const std::string header = "PF\n3 2\n-1.0\n";
  ASSERT_EQ(bytes.size(), header.size() + 18 * 4);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  float first;
  std::memcpy(&first, bytes.data() + header.size(), 4);
  EXPECT_EQ(first, 9.0f) << "the first stored row is the image's bottom row";
  const PfmImage back = readPfm((d / "a.pfm").string());
  EXPECT_EQ(back.pixels, img.pixels);
}

#ifdef VOLSAMPLE_CLI
int runCli(const TempDir& d, const std::string& args, std::string* err) {
  const test::CliRun r = test::runCli(d, args);
  *err = r.err;
  return r.rc;
}

TEST(CliRender, WritesThePngAndAovsInTheSpecLayout) {
  TempDir d;
  writeFile(d / "scene.json", kEdgeScene);
  std::string err;
  ASSERT_EQ(runCli(d, "render scene.json -o out.png --width 40 --height 30 --aov-dir aov", &err), 0)
      << err;
  const Image png = readPng((d / "out.png").string());
  EXPECT_EQ(png.width, 40);
  EXPECT_EQ(png.height, 30);
  for (const char* name : {"position.pfm", "normal.pfm", "color.pfm"}) {
    const std::string bytes = readFile(d / "aov" / name);
    const std::string header = "PF\n40 30\n-1.0\n";
    ASSERT_EQ(bytes.substr(0, header.size()), header) << name;
    EXPECT_EQ(bytes.size(), header.size() + 40 * 30 * 12) << name;
  }
  const PfmImage pos = readPfm((d / "aov/position.pfm").string());
  const PfmImage nrm = readPfm((d / "aov/normal.pfm").string());
  const PfmImage col = readPfm((d / "aov/color.pfm").string());
  // The library's render of the same scene gives the same AOVs, row 0 at the top.
  auto r = prepare(kEdgeScene);
  r->in.settings.width = 40, r->in.settings.height = 30;
  const RenderOutput out = render(r->in);
  int hits = 0, misses = 0;
  for (std::size_t i = 0; i < out.position.size(); ++i) {
    if (std::isnan(out.position[i])) {
      EXPECT_TRUE(std::isnan(pos.pixels[i]));
      EXPECT_TRUE(std::isnan(nrm.pixels[i]));
      ++misses;
    } else {
      EXPECT_EQ(pos.pixels[i], out.position[i]);
      ++hits;
    }
    EXPECT_EQ(col.pixels[i], out.color[i]);
  }
  EXPECT_GT(hits, 300);
  EXPECT_GT(misses, 30);
  // Unit normals where the ray hit; the PNG is the sRGB encoding of color.pfm.
  for (std::size_t p = 0; p < nrm.pixels.size(); p += 3)
    if (!std::isnan(nrm.pixels[p])) {
      EXPECT_NEAR(std::hypot(nrm.pixels[p], nrm.pixels[p + 1], nrm.pixels[p + 2]), 1.0, 1e-5);
    }
  EXPECT_EQ(toSrgb8(col.pixels), png.pixels);
}

TEST(CliRender, AVolumeFromVoxelizeRendersLikeTheSceneItself) {
  // The paper model: per-object thresholds come from the NRRD keys.
  TempDir d;
  writeFile(d / "scene.json", kEdgeScene);
  std::string err;
  ASSERT_EQ(runCli(d, "voxelize scene.json -o v.nrrd --model paper -q", &err), 0) << err;
  ASSERT_EQ(runCli(d, "render scene.json -o a.png --volume v.nrrd --width 32 --height 32", &err), 0)
      << err;
  ASSERT_EQ(runCli(d, "render scene.json -o b.png --model paper --width 32 --height 32", &err), 0)
      << err;
  EXPECT_EQ(readFile(d / "a.png"), readFile(d / "b.png"));
  // The distance model's image differs (other thresholds and densities).
  ASSERT_EQ(runCli(d, "render scene.json -o c.png --width 32 --height 32", &err), 0) << err;
  EXPECT_NE(readFile(d / "a.png"), readFile(d / "c.png"));
}

TEST(CliRender, BadInputFailsWithOneLineAndNoFiles) {
  struct Case {
    std::string scene, args;
    std::vector<std::string> needles;
  };
  const std::string base = R"({ "grid": { "dims": [16, 16, 16] },
    "objects": [ { "type": "sphere", "center": [8, 8, 8], "radius": 4 } ],
    "camera": { "type": "pinhole", "eye": [8, -20, 8], "look_at": [8, 8, 8], "fov_deg": 30 })";
  const std::vector<Case> cases = {
      {base + R"(, "camera": 1 })", "", {"scene.json: camera: must be an object"}},
      {base + R"(, "render": { "width": )", "", {"scene.json: invalid JSON"}},
      {R"({ "grid": { "dims": [16, 16, 16] }, "objects": [] })",
       "",
       {"scene.json: camera: missing"}},
      {base.substr(0, base.rfind("\"fov_deg\": 30")) + R"("fov_deg": 190 } })",
       "",
       {"scene.json: camera.fov_deg: must be in (0, 180) (got 190)"}},
      {base + R"(, "render": { "stepp": 1 } })", "", {"scene.json: render.stepp: unknown key"}},
      {base + R"(, "render": { "width": 100000 } })", "", {"scene.json: render.width"}},
      {base + R"(, "render": { "mode": "xray" } })",
       "",
       {"scene.json: render.mode: unknown mode 'xray'"}},
      {base + R"(, "lights": [ { "type": "spot" } ] })", "", {"scene.json: lights[0].type"}},
      {base + R"(, "lights": [ { "type": "point", "position": [0, 0, 1e999] } ] })",
       "",
       {"scene.json"}},
      {base + R"(, "lights": [ { "type": "directional", "direction": [0, 0, 0] } ] })",
       "",
       {"scene.json: lights[0].direction: must not be the zero vector"}},
      {base + " }", "--width 0", {"--width"}},
      {base + " }", "--width 100000", {"--width"}},
      {base + " }", "--step nan", {"--step: must be in [0.01, 4] (got nan)"}},
      {base + " }", "--threshold nan", {"--threshold"}},
      {base + " }", "--volume wrong.nrrd", {"wrong.nrrd", "grid", "scene.json"}},
      {base + " }", "--volume missing.nrrd", {"missing.nrrd"}},
      {base + " }", "--volume other.nrrd", {"other.nrrd: the volume has 2 objects"}},
      // Sampled data has no exact surface for the analytic tracer.
      {R"({ "grid": { "dims": [16, 16, 16] },
         "objects": [ { "type": "volume", "file": "wrong.nrrd", "name": "scan" } ],
         "camera": { "type": "pinhole", "eye": [8, -20, 8], "look_at": [8, 8, 8] } })",
       "--tracer analytic",
       {"objects[0] ('scan')", "analytic tracer cannot trace sampled data"}},
  };
  for (const Case& c : cases) {
    TempDir d;
    writeFile(d / "scene.json", c.scene);
    {
      // A valid volume with another grid, for the --volume case.
      Volume v(Grid{{8, 8, 8}, Vec3(0.0), Vec3(1.0)}, DType::UInt8);
      writeNrrd(v, (d / "wrong.nrrd").string());
      // The scene's grid, but made from two objects.
      Volume w(Grid{{16, 16, 16}, Vec3(0.0), Vec3(1.0)}, DType::UInt8);
      w.metadata()["volsample_objects"] = "2";
      writeNrrd(w, (d / "other.nrrd").string());
    }
    const auto before = listing(d.work());
    std::string err;
    const int rc = runCli(d, "render scene.json -o out.png --aov-dir aov " + c.args, &err);
    EXPECT_NE(rc, 0) << c.scene;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    for (const std::string& n : c.needles)
      EXPECT_NE(err.find(n), std::string::npos) << "'" << n << "' missing from: " << err;
    EXPECT_EQ(listing(d.work()), before) << "a failed run left files behind: " << err;
  }
}
#endif

}  // namespace
}  // namespace vs
