// volsample: the command-line tool on top of the library.
//   volsample voxelize SCENE.json -o OUT.nrrd [options]
//   volsample voxelize MESH (--res N | --spacing S) -o OUT.nrrd [options]
//   volsample info FILE
//   volsample slice VOLUME -o SLICE.png [--axis z] [--index K]
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>

#include "commands.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/io/info.h"
#include "volsample/io/png.h"
#include "volsample/io/slice.h"
#include "volsample/io/volume_formats.h"
#include "volsample/mesh/mesh_scene.h"
#include "volsample/scene/scene.h"
#include "volsample/voxelize/voxelizer.h"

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
  bool quiet = false, stats = false;
  // The mesh shortcut (docs/MESHES.md): a mesh file instead of a scene.
  std::optional<int> res;
  std::optional<double> spacing, thickness;
  std::string solid = "auto";
  std::vector<std::int64_t> region;  // I0 J0 K0 I1 J1 K1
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
  // --like: the grid of a scan (or any volume file), from its header.
  std::optional<vs::ReferenceGrid> like;
  if (!a.like.empty()) {
    try {
      like = vs::readVolumeGrid(a.like);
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
    if (a.kernel) mo.filter.kernel = vs::parseKernel(*a.kernel);
    if (a.radius) mo.filter.radius = *a.radius;
    if (a.sigma) mo.filter.sigma = *a.sigma;
    mo.solid = a.solid == "true"    ? vs::MeshSolid::Solid
               : a.solid == "false" ? vs::MeshSolid::Shell
                                    : vs::MeshSolid::Auto;
    mo.thickness = a.thickness;
    if (like) mo.grid = like->grid;
    scene = vs::meshScene(a.input, mo);
  } else {
    scene = vs::loadScene(a.input);
  }
  if (like) {
    scene.grid = like->grid;
    scene.outputOptions = like->writeOptions;
  }
  if (!a.quiet) printWarnings(scene);
  vs::VoxelizeOptions opt;
  // Command-line options override the scene file (spec).
  opt.model = a.model ? vs::parseModel(*a.model) : scene.model;
  opt.dtype = a.dtype ? vs::parseDType(*a.dtype) : scene.dtype;
  opt.filter = scene.filter;
  if (a.kernel) opt.filter.kernel = vs::parseKernel(*a.kernel);
  if (a.radius) opt.filter.radius = *a.radius;
  if (a.sigma) opt.filter.sigma = *a.sigma;
  opt.threads = a.threads;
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
  // Per-object outputs: their formats checked before any work, too.
  vs::VolumeWriteOptions labelOpt = wopt, fractionOpt = wopt;
  labelOpt.content = vs::VolumeContent::Labels;
  fractionOpt.content = vs::VolumeContent::Fractions;
  fractionOpt.frames = std::int64_t(std::max<std::size_t>(1, scene.objects.size()));
  if (!a.labels.empty()) vs::outputFormat(a.labels, labelOpt.content);
  if (!a.fractions.empty()) vs::outputFormat(a.fractions, fractionOpt.content);
  opt.labels = !a.labels.empty();
  opt.fractions = !a.fractions.empty();
  // The output's format by its extension, checked before any work; sparse
  // formats (.vdb) get a sink that never holds the dense grid.
  std::unique_ptr<vs::VoxelSink> sink = vs::outputSink(a.output, wopt);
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

int runTables(const std::string& kernel, double radius, double sigma) {
  const vs::Filter filter({vs::parseKernel(kernel), radius, sigma});
  const vs::Eq1Tables t(filter);
  std::printf("filter %s, radius %g voxels%s\n", kernel.c_str(), radius,
              filter.kernel() == vs::Kernel::Gaussian
                  ? fmt::format(", sigma {:g}", filter.sigma()).c_str()
                  : "");
  std::printf("%-44s %8s %12s %12s %12s\n", "table", "samples", "quadrature", "interp",
              "max error");
  auto row = [](const vs::DensityTable& d) {
    std::printf("%-44s %8d %12.2e %12.2e %12.2e\n", d.name().c_str(), d.size(), d.quadratureError(),
                d.interpolationError(), d.maxError());
  };
  row(t.halfSpace());
  row(t.planeMarginal());
  row(t.radialMass());
  for (double a : {1.0, 2.0, 4.0, 8.0, 16.0, 64.0}) row(*t.sphere(a));
  for (double a : {1.0, 2.0, 4.0, 16.0}) row(*t.tube(a));
  for (double th : {0.5, 1.0, 2.0}) row(*t.slab(th));
  const vs::DensityTable2D& q = t.quadrant();
  std::printf("%-44s %5dx%-4d %12.2e %12.2e %12.2e\n", q.name().c_str(), q.size(), q.size(),
              q.quadratureError(), q.interpolationError(), q.maxError());
  using vs::EntityKind;
  for (const vs::EntityClass& c :
       {vs::EntityClass{EntityKind::SolidEdge, vs::kPi / 2},
        vs::EntityClass{EntityKind::SolidVertex, 0.0},
        vs::EntityClass{EntityKind::SolidVertex, 0.35}, vs::EntityClass{EntityKind::PlateEdge, 1.0},
        vs::EntityClass{EntityKind::PlateVertex, 1.0, vs::kPi / 2},
        vs::EntityClass{EntityKind::PlateVertex, 1.0, 1.5 * vs::kPi}})
    row(*t.entity(c));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"volsample: alias-free (volume sampled) voxelization of geometric models"};
  // One line per usage error, in the same form as every other error.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return fmt::format("volsample: error: {}\n", e.what());
  });
  app.require_subcommand(1);
  app.set_version_flag("--version", "volsample 0.1.0");

  VoxelizeArgs va;
  auto* vox = app.add_subcommand(
      "voxelize", "Voxelize a scene or mesh file into a volume (NRRD, NIfTI or OpenVDB)");
  vox->add_option("scene", va.input,
                  "Scene file (JSON, see docs/SCENE.md), or a mesh file (OBJ, STL, PLY, OFF, glTF, "
                  "...) with --res or --spacing (docs/MESHES.md)")
      ->required();
  vox->add_option("--res", va.res,
                  "Mesh input: voxels along the longest side of the mesh's bounds (the grid adds "
                  "the filter margin). No default: give --res or --spacing")
      ->check(CLI::PositiveNumber);
  vox->add_option("--spacing", va.spacing,
                  "Mesh input: the voxel size in the mesh's units (instead of --res). No default")
      ->check(CLI::PositiveNumber);
  vox->add_option("--solid", va.solid,
                  "Mesh input: true (a solid), false (a shell --thickness thick) or auto (closed "
                  "meshes, and open ones whose winding numbers still enclose a volume, are "
                  "solids). Default: auto")
      ->check(CLI::IsMember({"auto", "true", "false"}));
  vox->add_option("--thickness", va.thickness,
                  "Mesh input: shell thickness in the mesh's units. Default: one voxel");
  vox->add_option("-o,--output", va.output,
                  "Output volume; the format follows the extension: .nrrd, .nii, .nii.gz (NIfTI-1) "
                  "or .vdb (OpenVDB, written sparse: the dense grid is never allocated)")
      ->required();
  vox->add_option("--region", va.region,
                  "Only voxels I0 <= i < I1, J0 <= j < J1, K0 <= k < K1 of the grid: a volume of "
                  "dims (I1-I0, J1-J0, K1-K0) whose voxel (0,0,0) is the grid's (I0,J0,K0), "
                  "bit-identical to that block of the whole result")
      ->expected(6);
  vox->add_option("--dtype", va.dtype,
                  "Voxel type: uint8 (round(255 D)), uint16 (round(65535 D)) or float32 (D). "
                  "Default: the scene's dtype, else uint8")
      ->check(CLI::IsMember({"uint8", "uint16", "float32"}));
  vox->add_option("--model", va.model,
                  "Density model: distance (surface at 0.5 everywhere), paper (per-entity tables, "
                  "the 1993 scheme), exact (Eq. 1 itself) or point (0/1 baseline). Default: the "
                  "scene's model, else distance")
      ->check(CLI::IsMember({"paper", "distance", "exact", "point"}));
  vox->add_option("--filter", va.kernel,
                  "Filter weight: bartlett (1 - r/R), box or gaussian. Default: the scene's, else "
                  "bartlett")
      ->check(CLI::IsMember({"bartlett", "box", "gaussian"}));
  vox->add_option(
      "--radius", va.radius,
      "Filter support radius in voxels (smallest spacing). Default: the scene's, else 3");
  vox->add_option("--sigma", va.sigma, "Gaussian sigma in voxels. Default: radius / 2");
  vox->add_option("--threads", va.threads, "Worker threads; 0 = all cores. Default: 0")
      ->check(CLI::NonNegativeNumber);
  vox->add_option("--encoding", va.encoding, "NRRD encoding: gzip or raw. Default: gzip")
      ->check(CLI::IsMember({"gzip", "raw"}));
  vox->add_option("--preview", va.preview,
                  "Also write the middle z slice of the output as a PNG here");
  vox->add_option("--like", va.like,
                  "Voxelize onto the grid of this volume file (dims, origin, spacing and axis "
                  "directions of a NIfTI, NRRD or OpenVDB file, from its header); a NIfTI output "
                  "keeps its sform/qform codes. Replaces the scene's grid and --res/--spacing");
  vox->add_option("--labels", va.labels,
                  "Also write a label volume here: 1 + the index of the object with the largest "
                  "density where it is at least 0.5, else 0 (.nrrd, .nii, .nii.gz)");
  vox->add_option("--fractions", va.fractions,
                  "Also write each object's densities as a 4D volume (x, y, z, object) here "
                  "(.nrrd, .nii, .nii.gz)");
  vox->add_flag("-q,--quiet", va.quiet, "No progress output on stderr");
  vox->add_flag("--stats", va.stats, "Print timing and voxel counts on stderr");

  std::string infoPath;
  auto* info =
      app.add_subcommand("info", "Describe a volume: dims, spacing, origin, dtype, values");
  info->add_option("file", infoPath, "Volume file (.nrrd, .nii, .nii.gz, .vdb)")->required();

  std::vector<std::string> slicePaths;
  std::string sliceOut, axisName = "z";
  vs::SliceOptions so;
  std::vector<double> window;
  auto* slice = app.add_subcommand(
      "slice", "Write one slice of a volume as a PNG (several volumes: side by side)");
  slice->add_option("volumes", slicePaths, "Volume file(s) (.nrrd, .nii, .nii.gz, .vdb)")
      ->required();
  slice->add_option("-o,--output", sliceOut, "Output image (.png)")->required();
  slice->add_option("--axis", axisName, "Slice axis: x, y or z. Default: z")
      ->check(CLI::IsMember({"x", "y", "z"}));
  slice->add_option("--index", so.index, "Slice index along the axis. Default: the middle");
  slice->add_option("--scale", so.scale, "Nearest-neighbour magnification. Default: 1")
      ->check(CLI::PositiveNumber);
  slice
      ->add_option("--window", window,
                   "Value range mapped to black..white (two numbers). Default: [0, 1] for "
                   "densities, else the data's range")
      ->expected(2);
  slice->add_flag("--colormap", so.colormap, "Colour-map the values (viridis) instead of grey");

  std::string tablesKernel = "bartlett";
  double tablesRadius = 3.0, tablesSigma = 0.0;
  auto* tables = app.add_subcommand(
      "tables", "Print the Eq. 1 lookup tables' sizes and numerical errors for a filter");
  tables->add_option("--filter", tablesKernel, "bartlett, box or gaussian. Default: bartlett")
      ->check(CLI::IsMember({"bartlett", "box", "gaussian"}));
  tables->add_option("--radius", tablesRadius, "Filter radius in voxels. Default: 3");
  tables->add_option("--sigma", tablesSigma, "Gaussian sigma in voxels. Default: radius / 2");

  const vs_cli::Subcommand molecule = vs_cli::addMoleculeCommand(app);
  const vs_cli::Subcommand render = vs_cli::addRenderCommand(app);
  const vs_cli::Subcommand accuracy = vs_cli::addAccuracyCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (*vox) return runVoxelize(va);
    if (*info) {
      const vs::Volume v = vs::readVolume(infoPath);
      std::fputs(vs::describeVolume(v).c_str(), stdout);
      return 0;
    }
    if (*slice) {
      so.axis = axisName == "x" ? 0 : axisName == "y" ? 1 : 2;
      if (window.size() == 2) {
        so.windowLow = window[0];
        so.windowHigh = window[1];
      }
      std::vector<vs::Image> images;
      for (const std::string& path : slicePaths)
        images.push_back(vs::sliceImage(vs::readVolume(path), so));
      vs::writePng(images.size() == 1 ? images.front() : vs::sideBySide(images, 4 * so.scale),
                   sliceOut);
      return 0;
    }
    if (*tables) return runTables(tablesKernel, tablesRadius, tablesSigma);
    if (*molecule.app) return molecule.run();
    if (*render.app) return render.run();
    if (*accuracy.app) return accuracy.run();
  } catch (const vs::Error& e) {
    std::fprintf(stderr, "volsample: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "volsample: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "volsample: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
