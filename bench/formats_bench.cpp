// Writing one volume in each output format (docs/FORMATS.md): the same 256^3
// uint8 sphere (radius 100 voxels, volume sampled, distance model) as NRRD
// gzip, NIfTI-1 gzip (.nii.gz) and OpenVDB, dense (writeVdb) and through the
// sparse sink fed a slab at a time (VdbFileSink, what `voxelize -o x.vdb`
// does, without the voxelization). The target: .nii.gz and .vdb cost no more
// than the NRRD writer. Files go to $TMPDIR; the "MB/s" counter is dense
// voxel bytes per second, "file_MiB" the size written.
//
//   build/volsample_bench --benchmark_filter=BM_Write
#include <benchmark/benchmark.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "volsample/io/vdb.h"
#include "volsample/io/volume_formats.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace {

namespace fs = std::filesystem;

const vs::Volume& sphere() {
  static const vs::Volume v = [] {
    const vs::Scene scene = vs::parseScene(R"({
      "grid": { "dims": [256, 256, 256], "origin": [0, 0, 0], "spacing": [1, 1, 1] },
      "objects": [ { "type": "sphere", "center": [127.5, 127.5, 127.5], "radius": 100 } ]
    })",
                                           "formats_bench");
    vs::VoxelizeResult r = vs::voxelize(scene.grid, scene.objects, vs::VoxelizeOptions{});
    r.volume.metadata()["volsample_model"] = "distance";
    return std::move(r.volume);
  }();
  return v;
}

std::string outPath(const std::string& name) {
  return (fs::temp_directory_path() / ("volsample_formats_bench_" + name)).string();
}

void report(benchmark::State& state, const std::string& path) {
  const vs::Volume& v = sphere();
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(v.byteSize()));
  state.counters["file_MiB"] = double(fs::file_size(path)) / (1024.0 * 1024.0);
  fs::remove(path);
}

void BM_WriteNrrdGzip(benchmark::State& state) {
  const vs::Volume& v = sphere();
  const std::string path = outPath("sphere.nrrd");
  for (auto _ : state) vs::writeVolume(v, path);
  report(state, path);
}

void BM_WriteNiftiGzip(benchmark::State& state) {
  const vs::Volume& v = sphere();
  const std::string path = outPath("sphere.nii.gz");
  for (auto _ : state) vs::writeVolume(v, path);
  report(state, path);
}

void BM_WriteVdb(benchmark::State& state) {
  const vs::Volume& v = sphere();
  const std::string path = outPath("sphere.vdb");
  for (auto _ : state) vs::writeVolume(v, path);
  report(state, path);
}

// The sink's path: 8-deep slabs copied into its buffer, converted, written.
void BM_WriteVdbSink(benchmark::State& state) {
  const vs::Volume& v = sphere();
  const vs::Grid& g = v.grid();
  const std::string path = outPath("sphere_sink.vdb");
  const std::size_t plane = std::size_t(g.dims[0] * g.dims[1]);
  for (auto _ : state) {
    vs::VdbFileSink sink(path);
    sink.begin(g, g.box(), v.dtype(), v.metadata());
    for (std::int64_t z = 0; z < g.dims[2]; z += sink.slabDepth()) {
      vs::IndexBox box = g.box();
      box.lo[2] = z;
      box.hi[2] = std::min(g.dims[2], z + sink.slabDepth());
      const vs::SlabView slab = sink.acquire(box);
      std::memcpy(slab.data, v.data() + std::size_t(z) * plane,
                  std::size_t(box.voxelCount()) * vs::dtypeSize(v.dtype()));
      sink.commit(slab);
    }
    sink.finish();
  }
  report(state, path);
}

BENCHMARK(BM_WriteNrrdGzip)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteNiftiGzip)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteVdb)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteVdbSink)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
