#include "volsample/voxelize/voxelizer.h"

#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <memory>
#include <thread>

#include "brick_pass.h"
#include "brick_writer.h"
#include "cell_precedence.h"
#include "object_scratch.h"
#include "tiled_pass.h"
#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/shapes/csg.h"
#include "volsample/voxelize/pass_plan.h"
#include "volsample/voxelize/provenance.h"

namespace vs {

using voxelize_detail::BrickWriter;
using voxelize_detail::CellPrecedence;
using voxelize_detail::CellWriter;
using voxelize_detail::kTile;
using voxelize_detail::makeObjectScratch;
using voxelize_detail::ObjectScratch;
using voxelize_detail::TiledObjects;
using voxelize_detail::writeBricksAnyType;
using voxelize_detail::writeTiledAnyType;

void checkRegion(const Grid& grid, const IndexBox& region, const std::string& what) {
  const bool ok = grid.box().contains(region) && !region.empty();
  if (!ok)
    throw Error(
        fmt::format("{} [{}, {}, {}] to [{}, {}, {}] must be a non-empty block within the grid's "
                    "[0, 0, 0] to [{}, {}, {}] (I0 < I1 <= nx, ...)",
                    what, region.lo[0], region.lo[1], region.lo[2], region.hi[0], region.hi[1],
                    region.hi[2], grid.dims[0], grid.dims[1], grid.dims[2]));
}

VoxelizeStats voxelizeInto(Volume& volume, const ObjectDensity& density,
                           const std::function<void(double)>& progress) {
  const Grid& g = volume.grid();
  const SlabView all{g.box(), volume.dtype(), volume.data()};
  if (!g.axisAligned()) {
    // In the grid's own frame (see voxelizeToSink).
    const Grid local = g.localFrame();
    const Object moved = inGridFrame(density.object(), g);
    const ObjectDensity movedDensity(density, moved);
    const IndexBox r =
        reachOf(local, g.box(), movedDensity.shape().bounds(), movedDensity.supportRadius());
    return writeBricksAnyType(local, r, movedDensity, all, progress);
  }
  const IndexBox r = reachOf(g, g.box(), density.shape().bounds(), density.supportRadius());
  return writeBricksAnyType(g, r, density, all, progress);
}

namespace {

// Step 1's result, per object: its density model and its writer, and the
// object as that writer sees it (moved into an oriented grid's frame or not).
struct PreparedObjects {
  std::vector<std::unique_ptr<ObjectDensity>> densities;
  std::vector<std::unique_ptr<Object>> moved;
  std::vector<std::unique_ptr<ObjectWriter>> writers;
  std::vector<const ObjectDensity*> writerDensity;  // per object: the density its writer uses
  std::vector<const Object*> frameObject;           // per object: as its writer sees it
};

// 1. Each object's density model and writer, once. On an oriented grid a
// shape's fast writer (a mesh's narrow band) works in the grid's own frame
// itself; every other object is moved rigidly into that frame (`local`),
// where the grid is axis-aligned and the generic writer runs as it does on
// any axis-aligned grid (a rigid motion keeps every distance, so the
// densities are the same). An axis-aligned grid takes none of this.
PreparedObjects prepareObjects(const Grid& grid, const Grid& local, const IndexBox& region,
                               const std::vector<Object>& objects, const VoxelizeOptions& options,
                               const std::shared_ptr<Eq1Tables>& tables, double u,
                               std::vector<ObjectInfo>& infos) {
  const bool oriented = !grid.axisAligned();
  // The cell filter (not under point): the cell writer for every object, on
  // any grid, in the grid's own frame where it needs one.
  const bool cell = options.filter.kernel == Kernel::Cell && options.model != Model::Point;
  PreparedObjects p;
  // (Reserved: a scene of 10^5 objects would otherwise grow each vector
  // through ~17 reallocations, each touching fresh pages.)
  p.densities.reserve(objects.size());
  p.writers.reserve(objects.size());
  p.writerDensity.reserve(objects.size());
  p.frameObject.reserve(objects.size());
  infos.reserve(infos.size() + objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const Object& obj = objects[o];
    try {
      // (The cell writer asks no density model: none is built, so no table
      // either, and a plate of thickness 0 is simply empty.)
      p.densities.push_back(cell ? nullptr
                                 : std::make_unique<ObjectDensity>(obj, options.model, tables, u));
      p.frameObject.push_back(&obj);
      WriterContext context{&grid, region, options.model, p.densities.back().get(), tables.get()};
      context.cell = cell;
      context.object = &obj;
      if (!oriented || cell) {
        p.writers.push_back(makeObjectWriter(context));
      } else {
        std::unique_ptr<ObjectWriter> w = shapeWriter(context);
        if (!w) {
          p.moved.push_back(std::make_unique<Object>(inGridFrame(obj, grid)));
          p.densities.push_back(
              std::make_unique<ObjectDensity>(*p.densities.back(), *p.moved.back()));
          p.frameObject.back() = p.moved.back().get();
          context.grid = &local;
          context.density = p.densities.back().get();
          w = std::make_unique<BrickWriter>(context);
        }
        p.writers.push_back(std::move(w));
      }
      p.writerDensity.push_back(p.densities.back().get());
    } catch (const Error& e) {
      throw Error(fmt::format("objects[{}] ({}): {}", o, obj.type, e.what()));
    }
    // Under cell the surface is the 0.5 level of the fraction.
    infos.push_back({obj.name, obj.type, cell ? 0.5 : p.densities.back()->surfaceDensity()});
  }
  return p;
}

// Provenance and per-object thresholds for the header (the renderer reads
// them), known before any voxel: a streaming sink writes its header first.
std::map<std::string, std::string> provenanceOf(const VoxelizeOptions& options,
                                                const Filter& filter,
                                                const std::vector<ObjectInfo>& infos,
                                                const IndexBox& region) {
  Provenance p;
  p.model = options.model;
  p.kernel = filter.kernel();
  if (filter.info().radial) p.radius = filter.radius();  // not the cell's
  if (filter.info().takesSigma) p.sigma = filter.sigma();
  p.objectCount = infos.size();
  // Per-object keys for scenes of up to kMaxObjectKeys objects; a header does
  // not list 10^6 atoms (the renderer then takes the thresholds from the scene).
  if (infos.size() <= kMaxObjectKeys)
    for (const ObjectInfo& info : infos)
      p.objects.push_back({info.type, info.name, info.surfaceDensity});
  if (options.region) p.region = region;
  return toMetadata(p);
}

// The tiled pass's objects (plan.tiled, in the object index) and, under the
// exact model, the set union it integrates where the filter sees several of
// them. On an oriented grid they were moved into its frame (step 1).
TiledObjects tiledPassOf(const PassPlan& plan, const PreparedObjects& prepared,
                         const std::vector<Object>& objects, const IndexBox& region, Model model,
                         const std::shared_ptr<Eq1Tables>& tables, double u) {
  TiledObjects tiled;
  tiled.densities.reserve(plan.tiled.size());
  tiled.reach.reserve(plan.tiled.size());
  tiled.unionable.reserve(plan.tiled.size());
  for (const std::size_t o : plan.tiled) {
    tiled.densities.push_back(prepared.writerDensity[o]);
    tiled.reach.push_back(prepared.writers[o]->reach());
    tiled.unionable.push_back(!containsSampledData(objects[o]));
  }
  // (Only with objects to index: a mesh alone on a huge sparse grid needs no tiles.)
  if (!tiled.densities.empty()) tiled.bins = ObjectBins(region, kTile, tiled.reach);
  if (model == Model::Exact && tiled.densities.size() > 1) {
    // A csg union node over the objects, integrated as a set (MODELS.md §4.2).
    tiled.unionDensity = [&plan, &prepared, tables, u](const std::vector<std::uint32_t>& ids,
                                                       const Vec3& p) {
      Object set;
      set.type = "csg";
      set.node = CsgNode{CsgOp::Union, false, {}};
      std::vector<ShapePtr> shapes;
      for (std::uint32_t id : ids) shapes.push_back(prepared.frameObject[plan.tiled[id]]->shape);
      set.shape = std::make_shared<CsgShape>(CsgOp::Union, std::move(shapes));
      return ObjectDensity(set, Model::Exact, tables, u).at(p);
    };
  }
  return tiled;
}

// "object 3/10 (name)": a progress label.
std::string objectLabel(const std::vector<Object>& objects, std::size_t o) {
  const Object& obj = objects[o];
  return fmt::format("object {}/{} ({})", o + 1, objects.size(),
                     obj.name.empty() ? obj.type : obj.name);
}

// 3. The region in z-slabs as deep as the sink asks; every object that
// reaches a slab writes into it: the tiled pass first (on `tiledGrid`, the
// grid or its own frame), then the objects on their own writers in object
// order. With per-object outputs each object's own writer fills the scratch
// slab, which is merged into the labels, the fractions and (where the tiled
// pass has not written it) the main output.
void writeSlabs(VoxelSink& sink, const Grid& tiledGrid, const IndexBox& region,
                const std::vector<Object>& objects, const VoxelizeOptions& options,
                const PreparedObjects& prepared, const PassPlan& plan, const TiledObjects& tiled,
                bool perObject, ObjectScratch& scratch, CellPrecedence* precedence,
                VoxelizeSummary& summary) {
  const std::vector<std::unique_ptr<ObjectWriter>>& writers = prepared.writers;
  const std::int64_t depth = sink.slabDepth() > 0 ? sink.slabDepth() : region.size(2);
  const std::int64_t slabs = (region.size(2) + depth - 1) / depth;
  for (std::int64_t s = 0; s < slabs; ++s) {
    IndexBox box = region;
    box.lo[2] = region.lo[2] + s * depth;
    box.hi[2] = std::min(region.hi[2], box.lo[2] + depth);
    const SlabView slab = sink.acquire(box);
    if (perObject) scratch.begin(box);
    if (precedence) precedence->begin(box);
    if (!tiled.densities.empty()) {
      std::function<void(double)> progress;
      if (options.progress && slabs == 1) {
        // One label for the tiled pass; a lone object keeps its own.
        const std::string label = tiled.densities.size() == 1
                                      ? objectLabel(objects, plan.tiled.front())
                                      : fmt::format("{} objects", tiled.densities.size());
        progress = [&options, label](double f) { options.progress(f, label); };
      }
      summary.stats += writeTiledAnyType(tiledGrid, region, tiled, slab, progress);
    }
    // In object order, so that a label's tie keeps the lower index.
    for (std::size_t o = 0; o < writers.size(); ++o) {
      if (plan.inTiledPass[o] && !perObject) continue;
      if (writers[o]->reach().intersected(box).empty()) continue;
      std::function<void(double)> progress;
      if (options.progress) {
        if (slabs == 1) {
          const std::string label = objectLabel(objects, o);
          progress = [&options, label](double f) { options.progress(f, label); };
        }
      }
      if (perObject) {
        // Into the object's own scratch slab, then into the outputs (the main
        // one only where the tiled pass has not written it already).
        const IndexBox reached = writers[o]->reach().intersected(box);
        const SlabView own = scratch.clear(reached);
        const VoxelizeStats stats = writers[o]->write(own, progress);
        if (!plan.inTiledPass[o]) summary.stats += stats;
        if (precedence) precedence->exclusive(reached, o, own, scratch.exclusive.data());
        scratch.merge(reached, o, slab, summary, /*intoOutput=*/!plan.inTiledPass[o]);
      } else {
        summary.stats += writers[o]->write(slab, progress);
      }
    }
    if (precedence)
      finishCellLabels(scratch, summary,
                       [&](std::size_t at) { return precedence->background(at); });
    sink.commit(slab);
    if (options.progress && slabs > 1) options.progress(double(s + 1) / double(slabs), "slabs");
  }
}

}  // namespace

VoxelizeSummary voxelizeToSink(const Grid& grid, const std::vector<Object>& objects,
                               const VoxelizeOptions& options, VoxelSink& sink) {
  if (options.threads < 0)
    throw Error(fmt::format("--threads must be >= 0 (got {})", options.threads));
  const IndexBox region = options.region ? *options.region : grid.box();
  checkRegion(grid, region, options.region ? "--region" : "the grid");
  const Filter filter(options.filter);
  auto tables = Eq1Tables::forFilter(filter);
  const double u = grid.voxelUnit();

  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));

  // 1. Prepare: each object's density model and writer, in the grid's frame
  // where the writer needs it; then the header's provenance and the
  // per-object outputs.
  const Grid local = grid.localFrame();
  VoxelizeSummary summary;
  const PreparedObjects prepared =
      prepareObjects(grid, local, region, objects, options, tables, u, summary.objects);
  summary.metadata = provenanceOf(options, filter, summary.objects, region);
  const bool perObject = options.labels || options.fractions;
  ObjectScratch scratch;
  if (perObject)
    scratch = makeObjectScratch(grid, region, objects.size(), options, summary.metadata, summary);
  // Under the cell filter the per-object outputs follow the precedence rule
  // (cell_precedence.h): every writer is a cell writer then.
  std::unique_ptr<CellPrecedence> precedence;
  if (perObject && options.filter.kernel == Kernel::Cell && options.model != Model::Point) {
    std::vector<const CellWriter*> cells;
    // (prepareObjects made each of them with WriterContext::cell set.)
    cells.reserve(prepared.writers.size());
    for (const auto& w : prepared.writers) cells.push_back(static_cast<const CellWriter*>(w.get()));
    precedence = std::make_unique<CellPrecedence>(std::move(cells));
    scratch.cell = true;
  }

  // 2. Plan the passes: the objects whose writer declares WriteMode::Tiled
  // go through the object index, all in one pass per slab; those with their
  // own writer (meshes) follow, one by one (pass_plan.h).
  const PassPlan plan = planPasses(prepared.writers, options.model, perObject);
  const TiledObjects tiled = tiledPassOf(plan, prepared, objects, region, options.model, tables, u);

  // 3. Run the slab loop.
  sink.begin(grid, region, options.dtype, summary.metadata);
  writeSlabs(sink, grid.axisAligned() ? grid : local, region, objects, options, prepared, plan,
             tiled, perObject, scratch, precedence.get(), summary);
  sink.finish();
  return summary;
}

VoxelizeResult voxelize(const Grid& grid, const std::vector<Object>& objects,
                        const VoxelizeOptions& options) {
  DenseSink sink;
  VoxelizeSummary s = voxelizeToSink(grid, objects, options, sink);
  return {sink.release(), std::move(s.objects), s.stats, std::move(s.labels),
          std::move(s.fractions)};
}

}  // namespace vs
