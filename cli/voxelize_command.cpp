// volsample voxelize SCENE.json -o OUT.nrrd [options]
// volsample voxelize MESH (--res N | --spacing S) -o OUT.nrrd [options]
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>

#include "choices.h"
#include "commands.h"
#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/io/png.h"
#include "volsample/io/slice.h"
#include "volsample/io/volume_formats.h"
#include "volsample/scene/mesh_scene.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs_cli {

namespace {

// Progress on stderr, only when it is a terminal (so logs and CI stay clean).
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}
  ~Progress() { finish(); }
  void update(double fraction, const std::string& label) {
    if (!enabled_) return;
    std::lock_guard lock(mutex_);
    std::fprintf(stderr, "\r%s: %3d%%", label.c_str(), static_cast<int>(100 * fraction));
    std::fflush(stderr);
    dirty_ = true;
  }
  void finish() {
    if (enabled_ && dirty_) std::fprintf(stderr, "\r\033[K");
    dirty_ = false;
  }
  bool enabled() const { return enabled_; }

 private:
  bool enabled_;
  bool dirty_ = false;
  std::mutex mutex_;
};

// Passes everything on to the output's sink and adds up the time spent in it
// (conversion, compression, writing), so --stats can say where time goes.
class TimedSink : public vs::VoxelSink {
 public:
  explicit TimedSink(vs::VoxelSink& next) : next_(next) {}
  void begin(const vs::Grid& grid, const vs::IndexBox& region, vs::DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    timed([&] { next_.begin(grid, region, dtype, metadata); });
  }
  std::int64_t slabDepth() const override { return next_.slabDepth(); }
  vs::SlabView acquire(const vs::IndexBox& box) override {
    vs::SlabView v;
    timed([&] { v = next_.acquire(box); });
    return v;
  }
  void commit(const vs::SlabView& slab) override {
    timed([&] { next_.commit(slab); });
  }
  void finish() override {
    timed([&] { next_.finish(); });
  }
  double seconds() const { return seconds_; }

 private:
  template <class F>
  void timed(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  vs::VoxelSink& next_;
  double seconds_ = 0.0;
};

struct VoxelizeArgs {
  std::string input, output, preview;
  std::string like, labels, fractions;  // --like REF, --labels OUT, --fractions OUT
  std::optional<std::string> dtype, model, kernel;
  std::optional<double> radius, sigma;
  int threads = 0;
  std::string encoding = "gzip";
  std::string compression;  // empty: each format's default
  int chunks = 0;           // Zarr chunk edge; 0: the format's default
  bool quiet = false, stats = false;
  // The mesh shortcut (docs/MESHES.md): a mesh file instead of a scene.
  std::optional<int> res;
  std::optional<double> spacing, thickness;
  std::string solid = "auto";
  std::vector<std::int64_t> region;  // I0 J0 K0 I1 J1 K1
  std::optional<int> levels;         // --levels N: an OME-Zarr pyramid
};

// Non-fatal input problems of the objects (and their CSG children).
void printWarnings(const vs::Scene& scene) {
  for (const std::string& w : scene.warnings())
    std::fprintf(stderr, "volsample: warning: %s\n", w.c_str());
}

int runVoxelize(const VoxelizeArgs& a) {
  // --threads bounds the whole command (mesh analysis, the gzip writer), not only voxelize().
  std::optional<tbb::global_control> threadLimit;
  if (a.threads > 0)
    threadLimit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(a.threads));
  const bool mesh = vs::isMeshPath(a.input);
  // Command-line options override the scene file (spec).
  vs::SceneOverrides overrides = vs::parseOverrides(a.model, a.dtype, a.kernel, a.radius, a.sigma);
  overrides.threads = a.threads;
  // --like: the grid of a scan (or any volume file), from its header.
  if (!a.like.empty()) {
    try {
      overrides.like = vs::readVolumeGrid(a.like);
    } catch (const vs::Error& e) {
      throw vs::Error(fmt::format("--like {}", e.what()));
    }
  }
  if (!mesh && (a.res || a.spacing || a.thickness || a.solid != "auto"))
    throw vs::Error(
        fmt::format("{}: --res, --spacing, --solid and --thickness apply to mesh files "
                    "only (a scene file has its own grid)",
                    a.input));
  vs::Scene scene;
  if (mesh) {
    vs::MeshSceneOptions mo;
    mo.res = a.res;
    mo.spacing = a.spacing;
    vs::applyOverrides(mo.filter, overrides);  // the filter radius sets the grid's margin
    mo.solid = a.solid == "true"    ? vs::MeshSolid::Solid
               : a.solid == "false" ? vs::MeshSolid::Shell
                                    : vs::MeshSolid::Auto;
    mo.thickness = a.thickness;
    if (overrides.like) mo.grid = overrides.like->grid;
    scene = vs::meshScene(a.input, mo);
  } else {
    scene = vs::loadScene(a.input);
  }
  vs::applyOverrides(scene, overrides);
  if (!a.quiet) printWarnings(scene);
  vs::VoxelizeOptions opt = vs::voxelizeOptions(scene, overrides);
  if (!a.region.empty()) {
    vs::IndexBox r{{a.region[0], a.region[1], a.region[2]},
                   {a.region[3], a.region[4], a.region[5]}};
    vs::checkRegion(scene.grid, r, a.input + ": --region");
    opt.region = r;
  }
  vs::VolumeWriteOptions wopt;
  // A grid taken from a NIfTI scan keeps its codes, so viewers overlay the two.
  wopt.format = scene.outputOptions;
  wopt.format["encoding"] = a.encoding;
  if (!a.compression.empty()) wopt.format["compression"] = a.compression;
  if (a.chunks > 0) wopt.format["chunks"] = std::to_string(a.chunks);
  // Per-object outputs: their formats checked before any work, too.
  vs::VolumeWriteOptions labelOpt = wopt, fractionOpt = wopt;
  labelOpt.content = vs::VolumeContent::Labels;
  fractionOpt.content = vs::VolumeContent::Fractions;
  fractionOpt.frames = std::int64_t(std::max<std::size_t>(1, scene.objects.size()));
  if (!a.labels.empty()) vs::outputFormat(a.labels, labelOpt.content);
  if (!a.fractions.empty()) vs::outputFormat(a.fractions, fractionOpt.content);
  if (vs::endsWith(vs::lower(a.fractions), ".ome.zarr"))
    throw vs::Error(
        fmt::format("{}: an OME-Zarr pyramid holds one volume, not per-object "
                    "fractions (use .zarr)",
                    a.fractions));
  opt.labels = !a.labels.empty();
  opt.fractions = !a.fractions.empty();
  // The output's format by its extension, checked before any work; sparse
  // formats (.vdb) get a sink that never holds the dense grid. --levels: an
  // OME-Zarr pyramid, level 0 through the usual path, then each coarser level
  // voxelized on its own grid (io/ome_zarr.h).
  std::unique_ptr<vs::OmeZarrWriter> pyramid;
  std::unique_ptr<vs::VoxelSink> sink;
  if (a.levels) {
    std::string out = a.output;
    while (out.size() > 1 && out.back() == '/') out.pop_back();
    if (!vs::endsWith(vs::lower(out), ".ome.zarr"))
      throw vs::Error(
          fmt::format("{}: --levels writes an OME-Zarr pyramid: name the output "
                      "*.ome.zarr",
                      a.output));
    if (opt.region)
      throw vs::Error(fmt::format("{}: --levels and --region do not combine", a.output));
    vs::checkOmeZarrGrid(scene.grid, a.output);
    vs::checkFormatOptions(wopt.format);
    pyramid =
        std::make_unique<vs::OmeZarrWriter>(a.output, *a.levels, vs::zarrWriteOptions(wopt.format));
    sink = pyramid->levelSink(0);
  } else {
    sink = vs::outputSink(a.output, wopt);
  }
  // The preview is the middle z slice of the output, taken as it passes.
  TimedSink timed(*sink);
  std::optional<vs::SliceTap> tap;
  vs::VoxelSink* target = &timed;
  if (!a.preview.empty()) target = &tap.emplace(timed);

  Progress progress(!a.quiet);
  if (progress.enabled())
    opt.progress = [&](double f, const std::string& label) {
      progress.update(f, "voxelizing " + label);
    };
  const auto t0 = std::chrono::steady_clock::now();
  vs::VoxelizeSummary result;
  // Both outputs or neither: the preview is written as soon as its slice has
  // passed, and removed again if the volume cannot be completed.
  bool previewWritten = false;
  if (tap)
    tap->onSlice([&](const vs::Volume& slice) {
      vs::writePng(vs::sliceImage(slice, vs::SliceOptions{}), a.preview);
      previewWritten = true;
    });
  try {
    try {
      result = vs::voxelizeToSink(scene.grid, scene.objects, opt, *target);
    } catch (const vs::Error& e) {
      // Name the scene, as parsing does (file errors already name the output).
      const std::string what = e.what();
      if (what.rfind(a.output, 0) == 0 || (!a.preview.empty() && what.rfind(a.preview, 0) == 0))
        throw;
      throw vs::Error(fmt::format("{}: {}", a.input, what));
    }
  } catch (...) {
    if (previewWritten) std::remove(a.preview.c_str());
    throw;
  }
  if (opt.labels) vs::writeVolume(result.labels, a.labels, labelOpt);
  if (opt.fractions) vs::writeVolume(result.fractions, a.fractions, fractionOpt);
  if (pyramid) {
    vs::VoxelizeOptions coarse = opt;  // the same filter, in each level's voxels
    coarse.labels = coarse.fractions = false;
    for (int k = 1; k < *a.levels; ++k) {
      if (progress.enabled())
        coarse.progress = [&, k](double f, const std::string& label) {
          progress.update(f, fmt::format("level {}: voxelizing {}", k, label));
        };
      const std::unique_ptr<vs::VoxelSink> level = pyramid->levelSink(k);
      vs::voxelizeToSink(vs::omeZarrLevelGrid(scene.grid, k), scene.objects, coarse, *level);
    }
    pyramid->commit();
  }
  const auto t1 = std::chrono::steady_clock::now();
  progress.finish();
  if (a.stats) {
    // Voxelizing is the time outside the sink; the sink's share is the
    // output's conversion, compression and writing.
    const double total = std::chrono::duration<double>(t1 - t0).count();
    const double secs = std::max(1e-9, total - timed.seconds());
    const auto d = opt.region ? opt.region->dims() : scene.grid.dims;
    std::fprintf(stderr,
                 "voxelized %lld objects in %.3f s: %llu band voxels (%.1f M/s), %llu interior "
                 "voxels filled\n"
                 "wrote %s (%lld x %lld x %lld %s) in %.3f s\n",
                 static_cast<long long>(scene.objects.size()), secs,
                 static_cast<unsigned long long>(result.stats.bandVoxels),
                 result.stats.bandVoxels / secs / 1e6,
                 static_cast<unsigned long long>(result.stats.interiorVoxels), a.output.c_str(),
                 static_cast<long long>(d[0]), static_cast<long long>(d[1]),
                 static_cast<long long>(d[2]), std::string(vs::dtypeName(opt.dtype)).c_str(),
                 timed.seconds());
  }
  return 0;
}

}  // namespace

Subcommand addVoxelizeCommand(CLI::App& app) {
  auto a = std::make_shared<VoxelizeArgs>();
  auto* vox =
      app.add_subcommand("voxelize", fmt::format("Voxelize a scene or mesh file into a volume ({})",
                                                 formatNames(VolumeFiles::Writable)));
  vox->add_option("scene", a->input,
                  "Scene file (JSON, see docs/SCENE.md), or a mesh file (OBJ, STL, PLY, OFF, glTF, "
                  "...) with --res or --spacing (docs/MESHES.md)")
      ->required();
  vox->add_option("--res", a->res,
                  "Mesh input: voxels along the longest side of the mesh's bounds (the grid adds "
                  "the filter margin). No default: give --res or --spacing")
      ->check(CLI::PositiveNumber);
  vox->add_option("--spacing", a->spacing,
                  "Mesh input: the voxel size in the mesh's units (instead of --res). No default")
      ->check(CLI::PositiveNumber);
  vox->add_option("--solid", a->solid,
                  "Mesh input: true (a solid), false (a shell --thickness thick) or auto (closed "
                  "meshes, and open ones whose winding numbers still enclose a volume, are "
                  "solids). Default: auto")
      ->check(CLI::IsMember({"auto", "true", "false"}));
  vox->add_option("--thickness", a->thickness,
                  "Mesh input: shell thickness in the mesh's units. Default: one voxel");
  vox->add_option("-o,--output", a->output,
                  fmt::format("Output volume; the format follows the extension: {}",
                              formatChoices(VolumeFiles::Writable)))
      ->required();
  vox->add_option("--region", a->region,
                  "Only voxels I0 <= i < I1, J0 <= j < J1, K0 <= k < K1 of the grid: a volume of "
                  "dims (I1-I0, J1-J0, K1-K0) whose voxel (0,0,0) is the grid's (I0,J0,K0), "
                  "bit-identical to that block of the whole result")
      ->expected(6);
  vox->add_option("--dtype", a->dtype,
                  "Voxel type: uint8 (round(255 D)), uint16 (round(65535 D)) or float32 (D). "
                  "Default: the scene's dtype, else uint8")
      ->check(CLI::IsMember(dtypeNames()));
  vox->add_option("--model", a->model,
                  fmt::format("Density model: {}. Default: the scene's model, else distance",
                              modelChoices()))
      ->check(CLI::IsMember(modelNames()));
  vox->add_option(
         "--filter", a->kernel,
         fmt::format("Filter weight: {}. Default: the scene's, else bartlett", kernelChoices()))
      ->check(CLI::IsMember(kernelNames()));
  vox->add_option(
      "--radius", a->radius,
      "Filter support radius in voxels (smallest spacing). Default: the scene's, else 3");
  vox->add_option("--sigma", a->sigma, "Gaussian sigma in voxels. Default: radius / 2");
  vox->add_option("--threads", a->threads, "Worker threads; 0 = all cores. Default: 0")
      ->check(CLI::NonNegativeNumber);
  vox->add_option("--encoding", a->encoding, "NRRD encoding: gzip or raw. Default: gzip")
      ->check(CLI::IsMember({"gzip", "raw"}));
  addCompressionOption(*vox, a->compression);
  vox->add_option("--chunks", a->chunks,
                  "Zarr and OME-Zarr chunk edge in voxels (cubic chunks, cut to the grid). "
                  "Default: 128")
      ->check(CLI::Range(1, 4096));
  vox->add_option("--preview", a->preview,
                  "Also write the middle z slice of the output as a PNG here");
  vox->add_option("--like", a->like,
                  fmt::format("Voxelize onto the grid of this volume file (dims, origin, spacing "
                              "and axis directions from its header: {}); a NIfTI output keeps "
                              "its sform/qform codes. Replaces the scene's grid and "
                              "--res/--spacing",
                              extensionList(VolumeFiles::Readable)));
  vox->add_option("--labels", a->labels,
                  fmt::format("Also write a label volume here: 1 + the index of the object with "
                              "the largest density where it is at least 0.5, else 0 ({})",
                              extensionList(VolumeFiles::PerObject)));
  vox->add_option("--fractions", a->fractions,
                  fmt::format("Also write each object's densities as a 4D volume (x, y, z, "
                              "object) here ({})",
                              extensionList(VolumeFiles::PerObject)));
  vox->add_option("--levels", a->levels,
                  "Write an OME-Zarr 0.4 pyramid of N levels (-o OUT.ome.zarr): level k on the "
                  "grid of dims ceil(dims / 2^k), spacing 2^k h, each voxelized directly on its "
                  "grid with the filter in its own voxels")
      ->check(CLI::Range(1, 30));
  vox->add_flag("-q,--quiet", a->quiet, "No progress output on stderr");
  vox->add_flag("--stats", a->stats, "Print timing and voxel counts on stderr");
  return {vox, [a] { return runVoxelize(*a); }};
}

}  // namespace vs_cli
