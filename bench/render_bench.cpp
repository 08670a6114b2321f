// Renderer benchmarks (docs/BENCHMARKS.md, "Rendering"; bench/render_run.sh).
//
// The scenes are the paper's Figures 5 and 6 (examples/figure5-*.json,
// figure6-*.json) at 512x512 with shadows and one reflection bounce
// (max_depth 1), on their own 128^3 grid and on a 256^3 grid over the same
// world box (spacing 0.5). Voxelization happens before the timed loop; the
// timed part is one vs::render() call, tiled over all threads.
//
// Peers measured in the same run: the same render with empty-space skipping
// off (plain stepping along every ray: the DDA's speed-up), and the analytic
// tracer (exact ray-primitive intersection) at 1 sample per pixel.
//
// Counters: rays/s (primary + shadow + reflection, per second of wall time),
// samples/s (trilinear samples).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "render_timing.h"
#include "volsample/core/error.h"
#include "volsample/render/render.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

using namespace vs;

struct Prepared {
  Scene scene;
  Volume volume;
  RenderInputs in;
};

std::string exampleText(const std::string& name) {
  const auto path = std::filesystem::path(VOLSAMPLE_SOURCE_DIR) / "examples" / name;
  std::ifstream f(path);
  if (!f) throw Error("cannot read " + path.string());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The example scene, optionally on a finer grid over the same world box.
const Prepared& prepared(const std::string& name, int dims) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  const std::string key = name + "/" + std::to_string(dims);
  if (auto it = cache.find(key); it != cache.end()) return *it->second;
  auto p = std::make_unique<Prepared>();
  nlohmann::json j = nlohmann::json::parse(exampleText(name));
  const double spacing = 128.0 / dims;
  j["grid"]["dims"] = {dims, dims, dims};
  j["grid"]["spacing"] = spacing;
  j["render"]["max_depth"] = 1;
  p->scene = parseScene(j.dump(), name);
  VoxelizeOptions o;
  o.model = p->scene.model;
  o.filter = p->scene.filter;
  o.dtype = p->scene.dtype;
  p->volume = voxelize(p->scene.grid, p->scene.objects, o).volume;
  RenderInputs& in = p->in;
  in = renderInputsFromScene(p->scene, "scene");
  in.volume = &p->volume;
  in.model = p->scene.model;
  in.filter = p->scene.filter;
  in.thresholds = objectThresholds(p->scene, in.model, in.filter, &p->volume, std::nullopt);
  return *cache.emplace(key, std::move(p)).first->second;
}

enum Variant { kSkip, kPlain, kAnalytic, kCoverage };

void BM_Render(benchmark::State& state, const std::string& name, int dims, Variant v) {
  RenderInputs in = prepared(name, dims).in;
  if (v == kPlain) in.settings.skipEmpty = false;
  if (v == kAnalytic) in.settings.tracer = TracerKind::Analytic;
  if (v == kCoverage) in.settings.antialias = Antialias::Coverage;
  bench::timeRenders(state, in);
}

void registerAll() {
  for (const char* scene : {"figure5-sphere-disk-cone.json", "figure6-soft-shadows.json"}) {
    const std::string s = scene;
    const std::string shortName = s.substr(0, 7);
    for (int dims : {128, 256}) {
      for (auto [label, v] : {std::pair{"skip", kSkip}, std::pair{"plain", kPlain},
                              std::pair{"analytic", kAnalytic}, std::pair{"coverage", kCoverage}}) {
        if (v == kCoverage && dims != 256) continue;
        benchmark::RegisterBenchmark(
            ("render/" + shortName + "/" + std::to_string(dims) + "/" + label).c_str(),
            [s, dims, v = v](benchmark::State& st) { BM_Render(st, s, dims, v); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Iterations(v == kAnalytic ? 5 : 2);
      }
    }
  }
}

const int kRegistered = (registerAll(), 0);

}  // namespace
