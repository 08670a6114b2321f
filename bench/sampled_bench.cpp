// Sampled data with voxelized geometry (docs/SAMPLED.md, docs/BENCHMARKS.md
// "Sampled data"): loading the 181x217x181 Colin 27 head, intermixing it with
// a subtracted sphere (Fig. 8) on its own grid and resampled onto another,
// and rendering the cut-away at 512x512 (direct volume rendering and the
// discrete ray tracer), plus Fig. 7's molecule in mirrors.
//
// Paths are relative to the repository root, the working directory that
// bench/sampled.sh runs from ($VOLSAMPLE_ROOT overrides it). The head lives
// outside the repository (../shared/data/volumes/ch2.nii.gz, or
// $VOLSAMPLE_HEAD); without it those benchmarks report an error and are
// skipped. Figure 7 simulates its molecule from examples/molecules/c60.xyz.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "render_timing.h"
#include "volsample/render/dvr.h"
#include "volsample/render/light.h"
#include "volsample/render/material.h"
#include "volsample/sampled/dataset.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

namespace fs = std::filesystem;

fs::path root() {
  const char* r = std::getenv("VOLSAMPLE_ROOT");
  return fs::absolute(r ? r : ".");
}

std::string headPath() {
  if (const char* p = std::getenv("VOLSAMPLE_HEAD")) return p;
  return (root() / "../shared/data/volumes/ch2.nii.gz").lexically_normal().string();
}

// The Figure 8 scene with the head's path made absolute.
std::string headScene(const std::string& grid, const std::string& interpolation,
                      const std::string& mode) {
  return R"({"grid": )" + grid + R"(, "objects": [{"type": "csg", "op": "difference",
    "children": [{"type": "volume", "name": "head", "file": ")" +
         headPath() + R"(", "window": [0, 160], "interpolation": ")" + interpolation + R"("},
                 {"type": "sphere", "center": [40, 25, 55], "radius": 55}]}],
    "camera": {"type": "pinhole", "eye": [330, 380, 110], "look_at": [0, -10, 20], "up": [0, 0, 1],
               "fov_deg": 33},
    "render": {"mode": ")" +
         mode + R"(", "width": 512, "height": 512, "step": 0.5}})";
}

bool haveHead(benchmark::State& state) {
  if (fs::exists(headPath())) return true;
  state.SkipWithError(("no head volume at " + headPath()).c_str());
  return false;
}

void BM_LoadHead(benchmark::State& state) {
  if (!haveHead(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(vs::loadDataset(headPath()).values.data());
  state.SetItemsProcessed(state.iterations() * 181 * 217 * 181);
}
BENCHMARK(BM_LoadHead)
    ->Name("sampled/load/ch2.nii.gz")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Scene parsing = loading + windowing + placing; voxelizing = evaluating the
// matte tree at every voxel of the head's box (the scan's voxels are never
// culled or filled).
void BM_Intermix(benchmark::State& state, const std::string& grid, const char* interpolation) {
  if (!haveHead(state)) return;
  const vs::Scene scene = vs::parseScene(headScene(grid, interpolation, "dvr"), "bench");
  vs::VoxelizeOptions opt;
  for (auto _ : state) {
    const vs::VoxelizeResult r = vs::voxelize(scene.grid, scene.objects, opt);
    benchmark::DoNotOptimize(r.volume.data());
    state.counters["band_voxels"] = double(r.stats.bandVoxels);
  }
  state.SetItemsProcessed(state.iterations() * scene.grid.voxelCount());
}
BENCHMARK_CAPTURE(BM_Intermix, own_grid, R"({"from": "head"})", "trilinear")
    ->Name("sampled/intermix/head-minus-sphere/own-grid")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Intermix, resampled_trilinear,
                  R"({"dims": [200, 240, 200], "origin": [-90.3, -125.7, -71.2], "spacing": 0.9})",
                  "trilinear")
    ->Name("sampled/intermix/head-minus-sphere/resampled-0.9mm-trilinear")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Intermix, resampled_cubic,
                  R"({"dims": [200, 240, 200], "origin": [-90.3, -125.7, -71.2], "spacing": 0.9})",
                  "cubic")
    ->Name("sampled/intermix/head-minus-sphere/resampled-0.9mm-cubic")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

vs::RenderInputs inputsFor(const vs::Scene& scene) {
  vs::RenderInputs in = vs::renderInputsFromScene(scene, "scene");
  in.model = scene.model;
  in.filter = scene.filter;
  in.thresholds.assign(scene.objects.size(), 0.5);
  vs::bench::applyBenchReconstruction(in.settings);
  return in;
}

void reportRays(benchmark::State& state, const vs::RenderOutput& out) {
  const auto& s = out.stats;
  const double rays = double(s.primaryRays + s.shadowRays + s.reflectionRays);
  state.counters["rays/s"] =
      benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["primary/s"] =
      benchmark::Counter(double(s.primaryRays), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/ray"] = double(s.samples) / double(s.primaryRays);
}

// Direct volume rendering of the cut-away head, 512x512: the prepared scene
// (voxelized once) rendered per iteration.
void BM_DvrHead(benchmark::State& state) {
  if (!haveHead(state)) return;
  const vs::Scene scene =
      vs::parseScene(headScene(R"({"from": "head"})", "trilinear", "dvr"), "bench");
  const vs::RenderInputs in = inputsFor(scene);
  const vs::DvrRenderer r(in);
  vs::RenderOutput out;
  for (auto _ : state) out = r.render();
  reportRays(state, out);
}
BENCHMARK(BM_DvrHead)
    ->Name("sampled/dvr/head-cutaway-512")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same picture by the discrete ray tracer (surface at 0.5), from the
// voxelized intermix: the "treated alike" path.
void BM_SurfaceHead(benchmark::State& state) {
  if (!haveHead(state)) return;
  const vs::Scene scene =
      vs::parseScene(headScene(R"({"from": "head"})", "trilinear", "surface"), "bench");
  vs::RenderInputs in = inputsFor(scene);
  const vs::Volume vol = vs::voxelize(scene.grid, scene.objects, {}).volume;
  in.volume = &vol;
  vs::RenderOutput out;
  for (auto _ : state) out = vs::render(in);
  reportRays(state, out);
}
BENCHMARK(BM_SurfaceHead)
    ->Name("sampled/surface/head-cutaway-512")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Figure 7: the molecule in three mirrors (reflection and shadow rays).
void BM_DvrMolecule(benchmark::State& state) {
  const fs::path scenePath = root() / "examples/figure7-molecule-mirrors.json";
  const vs::Scene scene = vs::loadScene(scenePath);
  const vs::RenderInputs in = inputsFor(scene);
  const vs::DvrRenderer r(in);
  vs::RenderOutput out;
  for (auto _ : state) out = r.render();
  reportRays(state, out);
}
BENCHMARK(BM_DvrMolecule)
    ->Name("sampled/dvr/figure7-molecule-mirrors-512")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
