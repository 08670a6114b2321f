#include "volsample/voxelize/voxelizer.h"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

#include "volsample/core/error.h"
#include "volsample/voxelize/object_index.h"
#include "volsample/shapes/csg.h"

namespace vs {

namespace {

constexpr int kBx = 8, kBy = 4, kBz = 4;  // brick size in voxels

// Band runs are evaluated in chunks of this many voxels (a multiple of the
// brick width, so chunks start on brick boundaries as runAt() requires).
constexpr int kChunk = 32 * kBx;

std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// A maximal run of bricks of one class along a brick row.
struct BrickRun {
  std::int64_t i0, i1;  // voxel range [i0, i1), clipped to the pass's range
  signed char cls;      // -1 outside, 0 band, 1 inside
};

// What the workers share for one write: read-only while they run. Bricks are
// aligned to the grid (brick b covers global voxels [b * size, (b + 1) *
// size)), so which voxels share a brick, and the arithmetic that places them,
// does not depend on the region or the slab.
template <class T>
struct BrickPass {
  const SlabView* slab;
  const ObjectDensity* density;
  const Grid* grid;
  IndexBox r;                  // voxels written: reach ∩ slab
  std::int64_t bx0, by0, bz0;  // first brick (global brick index)
  std::int64_t nbx, nby;       // bricks along x and y
  double cull;
  // World x of the voxels of the bricks bx0 .. bx0 + nbx and of their centres,
  // the same for every row. Voxels are placed brick by brick (brick start +
  // i * spacing), the arithmetic of the density models' row(), so results do
  // not depend on how long the runs handed to runAt() are.
  const double* voxelX = nullptr;
  const double* brickX = nullptr;
  // The exact model's many-object pass (writeTiled): per voxel of `countBox`,
  // how many objects gave it a fractional density; null otherwise.
  std::uint8_t* counts = nullptr;
  IndexBox countBox{};

  // The bricks over `box` (voxelX and brickX left for the caller), and how
  // many brick rows it has (nby * nbz).
  static BrickPass over(const SlabView& slab, const ObjectDensity& density, const Grid& g,
                        const IndexBox& box, std::int64_t& rows) {
    BrickPass p{&slab, &density, &g, box, 0, 0, 0, 0, 0, 0.0};
    p.bx0 = floorDiv(box.lo[0], kBx);
    p.by0 = floorDiv(box.lo[1], kBy);
    p.bz0 = floorDiv(box.lo[2], kBz);
    p.nbx = floorDiv(box.hi[0] - 1, kBx) - p.bx0 + 1;
    p.nby = floorDiv(box.hi[1] - 1, kBy) - p.by0 + 1;
    rows = p.nby * (floorDiv(box.hi[2] - 1, kBz) - p.bz0 + 1);
    // A brick whose centre is farther than this from the surface has constant
    // density: the filter support plus the brick's half diagonal.
    p.cull = density.supportRadius() + 0.5 * glm::length(Vec3(kBx, kBy, kBz) * g.spacing);
    return p;
  }
};

// World x of the voxels of bricks b0 .. b0 + nb (global brick indices) and of
// the brick centres (see BrickPass).
void brickPositions(const Grid& g, std::int64_t b0, std::int64_t nb, std::vector<double>& voxelX,
                    std::vector<double>& brickX) {
  voxelX.resize(static_cast<std::size_t>(nb * kBx));
  brickX.resize(static_cast<std::size_t>(nb));
  for (std::int64_t b = 0; b < nb; ++b) {
    const std::int64_t i0 = (b0 + b) * kBx;
    const double x0 = g.worldFromIndex(i0, 0, 0).x;
    for (int i = 0; i < kBx; ++i) voxelX[b * kBx + i] = x0 + g.spacing.x * double(i);
    brickX[b] = g.worldFromIndex(Vec3(i0 + 0.5 * (kBx - 1), 0, 0)).x;
  }
}

// Voxels gathered from many short rows, evaluated in one run
// (ObjectDensity::pointsAt) and stored by maximum at their slab offsets.
struct PointBatch {
  // Rows at least this long are evaluated where they are (the batch's copies
  // cost more than the loop exits they save).
  static constexpr std::int64_t kLongRow = 10;
  static constexpr int kSize = 256;
  double x[kSize], y[kSize], z[kSize];
  std::int64_t at[kSize];
  float value[kSize];
  int n = 0;
};

// Per-task scratch space and counters.
struct Worker {
  PointBatch points;
  std::vector<double> dist;
  std::vector<signed char> cls;
  std::vector<BrickRun> runs;
  float buf[kChunk];
  std::uint64_t band = 0, interior = 0, skipped = 0;
};

// The workers' counts of one pass, summed as each worker ends.
struct PassTotals {
  std::atomic<std::uint64_t> band{0}, interior{0}, skipped{0};

  void add(const Worker& w) {
    band += w.band;
    interior += w.interior;
    skipped += w.skipped;
  }
  VoxelizeStats stats() const {
    VoxelizeStats out;
    out.bandVoxels = band;
    out.interiorVoxels = interior;
    out.skippedBricks = skipped;
    return out;
  }
};

std::size_t countOffset(const IndexBox& b, std::int64_t i, std::int64_t j, std::int64_t k) {
  return static_cast<std::size_t>((i - b.lo[0]) +
                                  b.size(0) * ((j - b.lo[1]) + b.size(1) * (k - b.lo[2])));
}

// out[i] = max(out[i], the stored value of density in[i]), i < n: how every
// writer adds an object to what the slab holds.
template <class T>
void maxInto(T* out, const float* in, int n) {
  for (int i = 0; i < n; ++i) out[i] = std::max(out[i], quantizeAs<T>(in[i]));
}

// Classification and writing for one brick row. The pass's values are copied
// into locals first: a store through T* (a character type for uint8) may
// alias anything, so values read through references would be reloaded after
// every store.
template <class T>
void writeBrickRow(const BrickPass<T>& pass, std::int64_t row, Worker& w) {
  const Grid& g = *pass.grid;
  const SlabView& slab = *pass.slab;
  const ObjectDensity& density = *pass.density;
  const std::int64_t nbx = pass.nbx, lo0 = pass.r.lo[0], hi0 = pass.r.hi[0];
  const std::int64_t x0 = pass.bx0 * kBx;  // first voxel of the first brick
  const std::int64_t by = pass.by0 + row % pass.nby, bz = pass.bz0 + row / pass.nby;
  const std::int64_t j0 = std::max(pass.r.lo[1], by * kBy),
                     j1 = std::min((by + 1) * kBy, pass.r.hi[1]);
  const std::int64_t k0 = std::max(pass.r.lo[2], bz * kBz),
                     k1 = std::min((bz + 1) * kBz, pass.r.hi[2]);
  const double cull = pass.cull, dx = g.spacing.x;
  const double* voxelX = pass.voxelX;

  // Classify the bricks by the distance at their centres (-1 outside,
  // 1 inside, 0 band) and merge them into runs, so that each voxel row below
  // is a handful of fills and runAt() calls.
  const Vec3 centre = g.worldFromIndex(
      Vec3(double(x0), double(by * kBy) + 0.5 * (kBy - 1), double(bz * kBz) + 0.5 * (kBz - 1)));
  density.distancesAt(pass.brickX, centre.y, centre.z, static_cast<int>(nbx), w.dist.data());
  signed char* const cls = w.cls.data();
  for (std::int64_t b = 0; b < nbx; ++b) {
    const double d = w.dist[b];
    cls[b] = static_cast<signed char>((d <= -cull) - (d >= cull));
  }
  std::vector<BrickRun>& runs = w.runs;
  runs.clear();
  for (std::int64_t b = 0; b < nbx;) {
    std::int64_t end = b + 1;
    while (end < nbx && cls[end] == cls[b]) ++end;
    runs.push_back({std::max(lo0, x0 + b * kBx), std::min(x0 + end * kBx, hi0), cls[b]});
    if (cls[b] == -1) w.skipped += static_cast<std::uint64_t>(end - b);
    b = end;
  }

  // Fill the inside runs, evaluate the band runs.
  const bool hasBand =
      std::any_of(runs.begin(), runs.end(), [](const BrickRun& r) { return r.cls == 0; });
  T* const data = slab.as<T>();
  const std::int64_t sx = slab.box.lo[0];
  std::uint64_t band = 0, interior = 0;
  for (std::int64_t k = k0; k < k1; ++k) {
    for (std::int64_t j = j0; j < j1; ++j) {
      // line[i - sx] is global voxel (i, j, k).
      T* const line = data + slab.offset(sx, j, k);
      const double y = g.origin.y + g.spacing.y * double(j);  // worldFromIndex(., j, k)
      const double z = g.origin.z + g.spacing.z * double(k);
      // Small spheres and capsules: only the part of the row within the
      // support is evaluated (the rest is 0), a voxel of slack on each side.
      std::int64_t reach0 = lo0, reach1 = hi0;
      if (double rx0, rx1; hasBand && density.rowReach(y, z, rx0, rx1)) {
        if (!(rx0 <= rx1)) {
          reach1 = reach0;
        } else {
          const double f0 = std::floor((rx0 - g.origin.x) / dx) - 1.0;
          const double f1 = std::ceil((rx1 - g.origin.x) / dx) + 2.0;
          reach0 = static_cast<std::int64_t>(std::clamp(f0, double(lo0), double(hi0)));
          reach1 = static_cast<std::int64_t>(std::clamp(f1, double(lo0), double(hi0)));
        }
      }
      for (const BrickRun& run : runs) {
        if (run.cls == 1) {
          // Deep inside: fill the whole run at memory speed.
          std::fill(line + (run.i0 - sx), line + (run.i1 - sx), fullDensityAs<T>());
          interior += static_cast<std::uint64_t>(run.i1 - run.i0);
        } else if (run.cls == 0) {
          // Band: evaluate the model along the run, a chunk at a time; chunks
          // start on a brick boundary (a run clipped by the region or the row's
          // reach may start inside a brick: its first voxels are evaluated,
          // not written).
          const std::int64_t r0 = std::max(run.i0, reach0), r1 = std::min(run.i1, reach1);
          if (r0 >= r1) continue;
          const std::int64_t start = x0 + floorDiv(r0 - x0, kBx) * kBx;
          for (std::int64_t c0 = start; c0 < r1; c0 += kChunk) {
            const int n = static_cast<int>(std::min<std::int64_t>(kChunk, r1 - c0));
            density.runAt(voxelX + (c0 - x0), y, z, dx, kBx, n, w.buf);
            const std::int64_t first = std::max(c0, r0);
            T* const out = line + (first - sx);
            const float* const in = w.buf + (first - c0);
            const int m = static_cast<int>(c0 + n - first);
            maxInto(out, in, m);
            if (pass.counts) {
              // Exact model: count the objects whose filter ball sees part of them.
              std::uint8_t* const c = pass.counts + countOffset(pass.countBox, first, j, k);
              for (int i = 0; i < m; ++i)
                if (in[i] > 0.0f && in[i] < 1.0f && c[i] < 255) ++c[i];
            }
          }
          band += static_cast<std::uint64_t>(r1 - r0);
        }
      }
    }
  }
  w.band += band;
  w.interior += interior;
}

// Calls progress(done / total) at most ~100 times, from any thread.
class ProgressCounter {
 public:
  ProgressCounter(const std::function<void(double)>& progress, std::int64_t total)
      : progress_(progress), total_(std::max<std::int64_t>(1, total)) {}
  void step() {
    if (!progress_) return;
    const std::int64_t d = ++done_;
    const int pct = static_cast<int>(100 * d / total_);
    int prev = reported_.load();
    while (pct > prev && !reported_.compare_exchange_weak(prev, pct)) {
    }
    if (pct > prev) progress_(double(d) / double(total_));
  }

 private:
  const std::function<void(double)>& progress_;
  std::int64_t total_;
  std::atomic<std::int64_t> done_{0};
  std::atomic<int> reported_{0};
};

template <class T>
VoxelizeStats writeBricks(const Grid& g, const IndexBox& r, const ObjectDensity& density,
                          const SlabView& slab, const std::function<void(double)>& progress) {
  if (r.empty()) return {};
  std::int64_t rows = 0;
  BrickPass<T> pass = BrickPass<T>::over(slab, density, g, r, rows);
  std::vector<double> voxelX, brickX;
  brickPositions(g, pass.bx0, pass.nbx, voxelX, brickX);
  pass.voxelX = voxelX.data();
  pass.brickX = brickX.data();

  PassTotals totals;
  ProgressCounter counter(progress, rows);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 1), [&](const auto& range) {
    Worker w;
    w.dist.resize(static_cast<std::size_t>(pass.nbx));
    w.cls.resize(static_cast<std::size_t>(pass.nbx));
    w.runs.reserve(static_cast<std::size_t>(pass.nbx));
    for (std::int64_t row = range.begin(); row != range.end(); ++row) {
      writeBrickRow(pass, row, w);
      counter.step();
    }
    totals.add(w);
  });
  return totals.stats();
}

VoxelizeStats writeBricksAnyType(const Grid& g, const IndexBox& r, const ObjectDensity& density,
                                 const SlabView& slab,
                                 const std::function<void(double)>& progress) {
  return withSampleType(
      slab.dtype, [&](auto t) { return writeBricks<decltype(t)>(g, r, density, slab, progress); });
}

// Many objects in one pass over the region (object_index.h): its tiles in
// parallel, and in each tile the objects that reach it, in object order, by
// the one task that owns the tile. Each object is classified and evaluated
// brick by brick exactly as its own pass (writeBricks) would, so the result
// equals writing the objects one at a time (max is order-free), whatever the
// thread count; the per-object set-up is a few pointers per tile.
struct TiledObjects {
  std::vector<const ObjectDensity*> densities;
  std::vector<IndexBox> reach;
  std::vector<char> unionable;  // exact model: may join a set union (not sampled data)
  ObjectBins bins;
  // Exact model: Eq. 1 of the set union of objects, by their indices (sorted)
  // at world point p.
  std::function<double(const std::vector<std::uint32_t>&, const Vec3&)> unionDensity;
};

// The voxels of [lo, hi) whose grid position o + i d lies in [x0, x1]. The
// kernels place voxels brick by brick (voxelX), a few ulps from o + i d; the
// spans' pads are 1e-7 of the coordinates' magnitude, so a voxel that
// rounding could misplace lies beyond the exact support (density 0) or well
// inside the exact fill (density 1), and either answer gives its value.
// (std::ceil and std::floor are library calls on baseline x86-64, which has
// no rounding instruction: the values are clamped first, then truncated and
// corrected.)
inline void voxelsWithin(double x0, double x1, double ox, double invDx, std::int64_t lo,
                         std::int64_t hi, std::int64_t& i0, std::int64_t& i1) {
  if (!(x0 <= x1)) {  // none, NaN included (its conversion would be undefined)
    i0 = i1 = lo;
    return;
  }
  const double e0 = std::clamp((x0 - ox) * invDx, double(lo) - 1.0, double(hi) + 1.0);
  const double e1 = std::clamp((x1 - ox) * invDx, double(lo) - 1.0, double(hi) + 1.0);
  std::int64_t c = static_cast<std::int64_t>(e0);  // toward zero
  c += double(c) < e0;                             // ceil(e0)
  std::int64_t f = static_cast<std::int64_t>(e1);
  f -= double(f) > e1;  // floor(e1)
  i0 = std::clamp(c, lo, hi);
  i1 = std::clamp(f + 1, i0, hi);
}

// One object of the many-object pass whose rows have analytic spans (spheres
// and capsules with inlined kernels, ObjectDensity::rowSpans): each voxel row
// of `r` that meets the support evaluates the voxels within it and fills
// those deep inside, with no brick classification, which costs more than a
// small object's voxels. The values are runAt()'s, so the bytes equal the
// brick writer's.
template <class T>
void writeRowSpans(const SlabView& slab, const ObjectDensity& density, const RowSpans& spans,
                   const Grid& g, const IndexBox& r, const double* voxelX, std::int64_t base,
                   Worker& w) {
  T* const data = slab.as<T>();
  const std::int64_t sx = slab.box.lo[0], lo0 = r.lo[0], hi0 = r.hi[0];
  const double ox = g.origin.x, dx = g.spacing.x, invDx = 1.0 / dx;
  const double oy = g.origin.y, dy = g.spacing.y, invDy = 1.0 / dy;
  std::uint64_t band = 0, interior = 0;
  // A row of a few voxels costs more in loop entries and exits than in
  // voxels, so short rows are gathered into batches and evaluated together.
  PointBatch& pb = w.points;
  const auto flush = [&] {
    density.pointsAt(pb.x, pb.y, pb.z, pb.n, pb.value);
    for (int q = 0; q < pb.n; ++q)
      data[pb.at[q]] = std::max(data[pb.at[q]], quantizeAs<T>(pb.value[q]));
    pb.n = 0;
  };
  const auto evaluate = [&](std::int64_t lineOffset, double y, double z, std::int64_t i0,
                            std::int64_t i1) {
    band += static_cast<std::uint64_t>(std::max<std::int64_t>(0, i1 - i0));
    if (i1 - i0 >= PointBatch::kLongRow) {
      // Long enough to be its own run.
      T* const line = data + lineOffset;
      for (std::int64_t c0 = i0; c0 < i1; c0 += kChunk) {
        const int n = static_cast<int>(std::min<std::int64_t>(kChunk, i1 - c0));
        density.runAt(voxelX + (c0 - base), y, z, dx, kBx, n, w.buf);
        T* const out = line + (c0 - sx);
        maxInto(out, w.buf, n);
      }
      return;
    }
    while (i0 < i1) {
      if (pb.n == PointBatch::kSize) flush();
      const int m = static_cast<int>(std::min<std::int64_t>(PointBatch::kSize - pb.n, i1 - i0));
      std::copy_n(voxelX + (i0 - base), m, pb.x + pb.n);
      std::fill_n(pb.y + pb.n, m, y);
      std::fill_n(pb.z + pb.n, m, z);
      for (int q = 0; q < m; ++q) pb.at[pb.n + q] = lineOffset + (i0 - sx) + q;
      pb.n += m;
      i0 += m;
    }
  };
  for (std::int64_t k = r.lo[2]; k < r.hi[2]; ++k) {
    const double z = g.origin.z + g.spacing.z * double(k);  // as writeBrickRow places it
    const RowSpans::Plane plane(spans, z);
    double y0, y1;
    if (!plane.rows(y0, y1)) continue;
    // The plane's rows that can meet it (each is then tested exactly).
    std::int64_t j0, j1;
    voxelsWithin(y0, y1, oy, invDy, r.lo[1], r.hi[1], j0, j1);
    for (std::int64_t j = j0; j < j1; ++j) {
      const double y = oy + dy * double(j);
      double x0, x1, f0, f1;
      if (!plane.row(y, x0, x1, f0, f1)) continue;
      std::int64_t i0, i1, fi0, fi1;
      voxelsWithin(x0, x1, ox, invDx, lo0, hi0, i0, i1);
      if (i0 >= i1) continue;
      const std::int64_t line = slab.offset(sx, j, k);
      if (f0 <= f1) {
        voxelsWithin(f0, f1, ox, invDx, i0, i1, fi0, fi1);
      } else {
        fi0 = fi1 = i1;
      }
      evaluate(line, y, z, i0, fi0);
      std::fill(data + line + (fi0 - sx), data + line + (fi1 - sx), fullDensityAs<T>());
      interior += static_cast<std::uint64_t>(fi1 - fi0);
      evaluate(line, y, z, fi1, i1);
    }
  }
  if (pb.n > 0) flush();
  w.band += band;
  w.interior += interior;
}

// Tiles: 8 x 4 x 4 bricks, so a tile is a few thousand voxels of work.
constexpr std::array<std::int64_t, 3> kTile{8 * kBx, 4 * kBy, 4 * kBz};

template <class T>
VoxelizeStats writeTiled(const Grid& g, const IndexBox& region, const TiledObjects& objs,
                         const SlabView& slab, const std::function<void(double)>& progress) {
  const auto [t0, t1] = objs.bins.tilesInZ(slab.box.lo[2], slab.box.hi[2]);
  if (t0 >= t1) return {};
  // Voxel and brick-centre x of the whole region's bricks, shared by all passes.
  const std::int64_t gbx0 = floorDiv(region.lo[0], kBx);
  const std::int64_t gnbx = floorDiv(region.hi[0] - 1, kBx) - gbx0 + 1;
  std::vector<double> voxelX, brickX;
  brickPositions(g, gbx0, gnbx, voxelX, brickX);
  const bool exactUnion = static_cast<bool>(objs.unionDensity);

  PassTotals totals;
  ProgressCounter counter(progress, t1 - t0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(t0, t1, 1), [&](const auto& range) {
    Worker w;
    const std::size_t maxBricks = static_cast<std::size_t>(kTile[0] / kBx + 1);
    w.dist.resize(maxBricks);
    w.cls.resize(maxBricks);
    w.runs.reserve(maxBricks);
    std::vector<std::uint8_t> counts;
    std::vector<std::uint32_t> ids;
    for (std::int64_t t = range.begin(); t != range.end(); ++t) {
      const IndexBox tile = objs.bins.tileBox(t).intersected(slab.box);
      if (tile.empty() || objs.bins.begin(t) == objs.bins.end(t)) {
        counter.step();
        continue;
      }
      if (exactUnion) counts.assign(static_cast<std::size_t>(tile.voxelCount()), 0);
      // 1. Every object reaching the tile, as its own pass would write it.
      for (const std::uint32_t* it = objs.bins.begin(t); it != objs.bins.end(t); ++it) {
        const IndexBox r = objs.reach[*it].intersected(tile);
        if (r.empty()) continue;
        const ObjectDensity& density = *objs.densities[*it];
        if (const RowSpans* spans = density.rowSpans()) {
          writeRowSpans<T>(slab, density, *spans, g, r, voxelX.data(), gbx0 * kBx, w);
          continue;
        }
        std::int64_t rows = 0;
        BrickPass<T> pass = BrickPass<T>::over(slab, density, g, r, rows);
        pass.voxelX = voxelX.data() + (pass.bx0 - gbx0) * kBx;
        pass.brickX = brickX.data() + (pass.bx0 - gbx0);
        if (exactUnion && objs.unionable[*it]) {
          pass.counts = counts.data();
          pass.countBox = tile;
        }
        for (std::int64_t row = 0; row < rows; ++row) writeBrickRow(pass, row, w);
      }
      // 2. Exact model: where the filter ball of a voxel sees two or more
      // objects, Eq. 1 of their set union (not the maximum of their
      // densities), as a csg union node would integrate it.
      if (exactUnion) {
        T* const data = slab.as<T>();
        for (std::int64_t k = tile.lo[2]; k < tile.hi[2]; ++k)
          for (std::int64_t j = tile.lo[1]; j < tile.hi[1]; ++j)
            for (std::int64_t i = tile.lo[0]; i < tile.hi[0]; ++i) {
              if (counts[countOffset(tile, i, j, k)] < 2) continue;
              T& out = data[slab.offset(i, j, k)];
              if (out == fullDensityAs<T>()) continue;
              const Vec3 p(voxelX[static_cast<std::size_t>(i - gbx0 * kBx)],
                           g.origin.y + g.spacing.y * double(j),
                           g.origin.z + g.spacing.z * double(k));
              ids.clear();
              for (const std::uint32_t* it = objs.bins.begin(t); it != objs.bins.end(t); ++it) {
                const IndexBox& r = objs.reach[*it];
                if (!objs.unionable[*it] || i < r.lo[0] || i >= r.hi[0] || j < r.lo[1] ||
                    j >= r.hi[1] || k < r.lo[2] || k >= r.hi[2])
                  continue;
                const ObjectDensity& d = *objs.densities[*it];
                if (d.shape().signedDistance(p) < d.supportRadius()) ids.push_back(*it);
              }
              if (ids.size() < 2) continue;
              const double d = objs.unionDensity(ids, p);
              out = std::max(out, quantizeAs<T>(static_cast<float>(d)));
            }
      }
      counter.step();
    }
    totals.add(w);
  });
  return totals.stats();
}

VoxelizeStats writeTiledAnyType(const Grid& g, const IndexBox& region, const TiledObjects& objs,
                                const SlabView& slab, const std::function<void(double)>& progress) {
  return withSampleType(
      slab.dtype, [&](auto t) { return writeTiled<decltype(t)>(g, region, objs, slab, progress); });
}

// The generic writer: bricks classified by distance, rows through the model.
class BrickWriter final : public ObjectWriter {
 public:
  explicit BrickWriter(const WriterContext& c)
      : grid_(*c.grid),
        density_(*c.density),
        reach_(reachOf(grid_, c.region, density_.shape().bounds(), density_.supportRadius())) {}
  IndexBox reach() const override { return reach_; }
  VoxelizeStats write(const SlabView& slab, const std::function<void(double)>& progress) override {
    return writeBricksAnyType(grid_, reach_.intersected(slab.box), density_, slab, progress);
  }

 private:
  const Grid& grid_;
  const ObjectDensity& density_;
  IndexBox reach_;
};

// Labels and fractions (VoxelizeOptions): each object is written into a
// float scratch slab, then merged into the output (by maximum, quantized as
// the writers quantize, so its bytes do not change), its fractions and the
// labels. Merging costs about what writing the object costs.
struct ObjectScratch {
  IndexBox region;          // the outputs' voxels
  std::vector<float> best;  // labels: the largest density so far, per region voxel
  IndexBox box;             // the current slab
  std::vector<float> data;

  void begin(const IndexBox& slab) {
    box = slab;
    data.resize(std::size_t(slab.voxelCount()));
  }
  // Zero over `reached` (the writer's voxels of the slab) and hand it out.
  SlabView clear(const IndexBox& reached) {
    const SlabView view{box, DType::Float32, reinterpret_cast<std::uint8_t*>(data.data())};
    forRows(reached, [&](std::int64_t j, std::int64_t k) {
      float* row = data.data() + view.offset(reached.lo[0], j, k);
      std::fill(row, row + reached.size(0), 0.0f);
    });
    return view;
  }
  template <class F>
  static void forRows(const IndexBox& b, F&& f) {
    const std::int64_t ny = b.size(1), rows = ny * b.size(2);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 16), [&](const auto& r) {
      for (std::int64_t q = r.begin(); q != r.end(); ++q) f(b.lo[1] + q % ny, b.lo[2] + q / ny);
    });
  }
  void merge(const IndexBox& reached, std::size_t object, const SlabView& out,
             VoxelizeSummary& summary, bool intoOutput) {
    withSampleType(out.dtype, [&](auto t) {
      mergeAs<decltype(t)>(reached, object, out, summary, intoOutput);
    });
  }
  template <class T>
  void mergeAs(const IndexBox& reached, std::size_t object, const SlabView& out,
               VoxelizeSummary& summary, bool intoOutput) {
    const SlabView view{box, DType::Float32, reinterpret_cast<std::uint8_t*>(data.data())};
    const Grid& lg = summary.labels.grid();
    const std::int64_t nz = region.size(2);
    forRows(reached, [&](std::int64_t j, std::int64_t k) {
      const std::int64_t n = reached.size(0), i0 = reached.lo[0];
      const float* d = data.data() + view.offset(i0, j, k);
      T* o = out.as<T>() + out.offset(i0, j, k);
      if (intoOutput)
        for (std::int64_t i = 0; i < n; ++i) o[i] = std::max(o[i], quantizeAs<T>(d[i]));
      // Region-relative indices of the row's first voxel.
      const std::int64_t ri = i0 - region.lo[0], rj = j - region.lo[1], rk = k - region.lo[2];
      if (summary.fractions.byteSize() > 0) {
        const Grid& fg = summary.fractions.grid();
        T* f = summary.fractions.as<T>() + fg.linear(ri, rj, rk + std::int64_t(object) * nz);
        for (std::int64_t i = 0; i < n; ++i) f[i] = quantizeAs<T>(d[i]);
      }
      if (!best.empty()) {
        float* b = best.data() + lg.linear(ri, rj, rk);
        const auto label = [&](auto* l) {
          for (std::int64_t i = 0; i < n; ++i)
            if (d[i] >= 0.5f && d[i] > b[i]) {  // ties keep the lower index
              b[i] = d[i];
              l[i] = static_cast<std::remove_reference_t<decltype(*l)>>(object + 1);
            }
        };
        if (summary.labels.dtype() == DType::UInt8)
          label(summary.labels.as<std::uint8_t>() + lg.linear(ri, rj, rk));
        else
          label(summary.labels.as<std::uint16_t>() + lg.linear(ri, rj, rk));
      }
    });
  }
};

}  // namespace

IndexBox reachOf(const Grid& g, const IndexBox& region, const Aabb& bounds, double support) {
  const Aabb b = bounds.dilated(support);
  Aabb index;  // the box in voxel indices
  if (g.axisAligned()) {
    for (int a = 0; a < 3; ++a) {
      index.lo[a] = (b.lo[a] - g.origin[a]) / g.spacing[a];
      index.hi[a] = (b.hi[a] - g.origin[a]) / g.spacing[a];
    }
  } else if (!b.empty()) {
    // An oriented grid: the index box around the world box's eight corners.
    for (int c = 0; c < 8; ++c)
      index.expand(g.indexFromWorld(
          Vec3(c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z)));
  }
  IndexBox r;
  for (int a = 0; a < 3; ++a) {
    const double lo = index.lo[a], hi = index.hi[a];
    if (!(lo < 1e18 && hi > -1e18) || !(lo <= hi)) return {};  // empty or non-finite bounds
    // Clamped before the conversion, so far-away bounds do not overflow.
    r.lo[a] = static_cast<std::int64_t>(std::floor(std::max(lo, -1.0)));
    r.hi[a] = static_cast<std::int64_t>(std::ceil(std::min(hi, 1e18))) + 1;
  }
  return r.intersected(region);
}

std::unique_ptr<ObjectWriter> makeObjectWriter(const WriterContext& context) {
  if (auto fast = context.density->shape().fastWriter(context)) return fast;
  return std::make_unique<BrickWriter>(context);
}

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

  // 1. Each object's density model and writer, once. On an oriented grid a
  // shape's fast writer (a mesh's narrow band) works in the grid's own frame
  // itself; every other object is moved rigidly into that frame, where the
  // grid is axis-aligned and the generic writer runs as it does on any
  // axis-aligned grid (a rigid motion keeps every distance, so the densities
  // are the same). An axis-aligned grid takes none of this.
  const bool oriented = !grid.axisAligned();
  const Grid local = grid.localFrame();
  VoxelizeSummary summary;
  std::vector<std::unique_ptr<ObjectDensity>> densities;
  std::vector<std::unique_ptr<Object>> moved;
  std::vector<std::unique_ptr<ObjectWriter>> writers;
  std::vector<const ObjectDensity*> writerDensity;  // per object: the density its writer uses
  std::vector<const Object*> frameObject;           // per object: as its writer sees it
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const Object& obj = objects[o];
    try {
      densities.push_back(std::make_unique<ObjectDensity>(obj, options.model, tables, u));
      frameObject.push_back(&obj);
      WriterContext context{&grid, region, options.model, densities.back().get(), tables.get()};
      // A CSG node's combined shape is only a bound: its children's fast
      // paths do not apply to it, so it takes the generic writer.
      if (!oriented) {
        writers.push_back(obj.isCsg() ? std::make_unique<BrickWriter>(context)
                                    : makeObjectWriter(context));
      } else {
        std::unique_ptr<ObjectWriter> w = obj.isCsg() ? nullptr : obj.shape->fastWriter(context);
        if (!w) {
          moved.push_back(std::make_unique<Object>(inGridFrame(obj, grid)));
          densities.push_back(std::make_unique<ObjectDensity>(*densities.back(), *moved.back()));
          frameObject.back() = moved.back().get();
          context.grid = &local;
          context.density = densities.back().get();
          w = std::make_unique<BrickWriter>(context);
        }
        writers.push_back(std::move(w));
      }
      writerDensity.push_back(densities.back().get());
    } catch (const Error& e) {
      throw Error(fmt::format("objects[{}] ({}): {}", o, obj.type, e.what()));
    }
    summary.objects.push_back({obj.name, obj.type, densities.back()->surfaceDensity()});
  }

  // Provenance and per-object thresholds for the header (the renderer reads
  // them), known before any voxel: a streaming sink writes its header first.
  auto& md = summary.metadata;
  md["volsample_model"] = std::string(modelName(options.model));
  md["volsample_filter"] = std::string(kernelName(filter.kernel()));
  md["volsample_filter_radius"] = fmt::format("{:g}", filter.radius());
  if (filter.kernel() == Kernel::Gaussian)
    md["volsample_filter_sigma"] = fmt::format("{:g}", filter.sigma());
  md["volsample_objects"] = fmt::format("{}", objects.size());
  // Per-object keys for scenes of up to kMaxObjectKeys objects; a header does
  // not list 10^6 atoms (the renderer then takes the thresholds from the scene).
  constexpr std::size_t kMaxObjectKeys = 1024;
  for (std::size_t o = 0; o < summary.objects.size() && objects.size() <= kMaxObjectKeys; ++o) {
    const ObjectInfo& info = summary.objects[o];
    md[fmt::format("volsample_object{}_type", o)] = info.type;
    if (!info.name.empty()) md[fmt::format("volsample_object{}_name", o)] = info.name;
    md[fmt::format("volsample_object{}_threshold", o)] = fmt::format("{:.9g}", info.surfaceDensity);
  }
  if (options.region) {
    md["volsample_region"] = fmt::format("{} {} {} {} {} {}", region.lo[0], region.lo[1],
                                         region.lo[2], region.hi[0], region.hi[1], region.hi[2]);
  }

  // Per-object outputs, and the scratch slab they are merged from.
  const bool perObject = options.labels || options.fractions;
  ObjectScratch scratch;
  if (perObject) {
    const Grid out = grid.subGrid(region);
    if (options.labels) {
      if (objects.size() > 65535)
        throw Error(fmt::format("--labels: {} objects do not fit uint16 labels (at most 65535)",
                                objects.size()));
      summary.labels = Volume(out, objects.size() < 256 ? DType::UInt8 : DType::UInt16);
      scratch.best.assign(std::size_t(out.voxelCount()), 0.0f);
    }
    if (options.fractions) {
      Grid stack = out;
      stack.dims[2] *= std::int64_t(std::max<std::size_t>(1, objects.size()));
      summary.fractions = Volume(stack, options.dtype);
      summary.fractions.metadata() = md;
    }
    summary.labels.metadata() = md;
    scratch.region = region;
  }

  // Objects on the generic writer under exact, where the union is not the maximum.
  std::size_t generic = 0;
  for (const auto& w : writers) generic += dynamic_cast<BrickWriter*>(w.get()) != nullptr;
  const bool exactUnion = options.model == Model::Exact && generic > 1;

  // The objects on the generic writer go through the object index, all in one
  // pass per slab (writeTiled); those with their own writer (meshes) follow,
  // one by one. The exact model integrates Eq. 1 of the set union where the
  // filter sees several of the indexed objects. On an oriented grid the indexed
  // objects were moved into its frame, where the grid is `local`.
  // Labels and fractions need each object's own densities: then every object
  // goes through its own writer into a scratch slab, merged into the output by
  // maximum, which is what the indexed pass gives for distance, paper and point.
  // Under exact the set union differs from the maximum, so there the indexed
  // pass still writes the output and the scratch feeds the labels and fractions.
  TiledObjects tiled;
  std::vector<std::size_t> tiledObject;       // tiled index -> object index
  std::vector<char> indexed(writers.size());  // per object: written by the indexed pass
  for (std::size_t o = 0; o < writers.size(); ++o) {
    if (dynamic_cast<BrickWriter*>(writers[o].get()) && (!perObject || exactUnion)) {
      tiled.densities.push_back(writerDensity[o]);
      tiled.reach.push_back(writers[o]->reach());
      tiled.unionable.push_back(!containsSampledData(objects[o]));
      tiledObject.push_back(o);
      indexed[o] = 1;
    }
  }
  // (Only with objects to index: a mesh alone on a huge sparse grid needs no tiles.)
  if (!tiled.densities.empty()) tiled.bins = ObjectBins(region, kTile, tiled.reach);
  if (options.model == Model::Exact && tiled.densities.size() > 1) {
    // A csg union node over the objects, integrated as a set (MODELS.md §4.2).
    tiled.unionDensity = [&](const std::vector<std::uint32_t>& ids, const Vec3& p) {
      Object set;
      set.type = "csg";
      set.node = CsgNode{CsgOp::Union, false, {}};
      std::vector<ShapePtr> shapes;
      for (std::uint32_t id : ids) shapes.push_back(frameObject[tiledObject[id]]->shape);
      set.shape = std::make_shared<CsgShape>(CsgOp::Union, std::move(shapes));
      return ObjectDensity(set, Model::Exact, tables, u).at(p);
    };
  }

  // 2. The region in z-slabs; every object that reaches a slab writes into it.
  sink.begin(grid, region, options.dtype, md);
  const std::int64_t depth = sink.slabDepth() > 0 ? sink.slabDepth() : region.size(2);
  const std::int64_t slabs = (region.size(2) + depth - 1) / depth;
  for (std::int64_t s = 0; s < slabs; ++s) {
    IndexBox box = region;
    box.lo[2] = region.lo[2] + s * depth;
    box.hi[2] = std::min(region.hi[2], box.lo[2] + depth);
    const SlabView slab = sink.acquire(box);
    if (perObject) scratch.begin(box);
    if (!tiled.densities.empty()) {
      std::function<void(double)> progress;
      if (options.progress && slabs == 1) {
        // One label for the indexed pass; a lone object keeps its own.
        const Object& first = objects[tiledObject.front()];
        const std::string label =
            tiled.densities.size() == 1
                ? fmt::format("object {}/{} ({})", tiledObject.front() + 1, objects.size(),
                              first.name.empty() ? first.type : first.name)
                : fmt::format("{} objects", tiled.densities.size());
        progress = [&options, label](double f) { options.progress(f, label); };
      }
      summary.stats += writeTiledAnyType(oriented ? local : grid, region, tiled, slab, progress);
    }
    // In object order, so that a label's tie keeps the lower index.
    for (std::size_t o = 0; o < writers.size(); ++o) {
      if (indexed[o] && !perObject) continue;
      if (writers[o]->reach().intersected(box).empty()) continue;
      std::function<void(double)> progress;
      if (options.progress) {
        if (slabs == 1) {
          const Object& obj = objects[o];
          const std::string label = fmt::format("object {}/{} ({})", o + 1, objects.size(),
                                                obj.name.empty() ? obj.type : obj.name);
          progress = [&options, label](double f) { options.progress(f, label); };
        }
      }
      if (perObject) {
        // Into the object's own scratch slab, then into the outputs (the main
        // one only where the indexed pass has not written it already).
        const IndexBox reached = writers[o]->reach().intersected(box);
        const VoxelizeStats stats = writers[o]->write(scratch.clear(reached), progress);
        if (!indexed[o]) summary.stats += stats;
        scratch.merge(reached, o, slab, summary, /*intoOutput=*/!indexed[o]);
      } else {
        summary.stats += writers[o]->write(slab, progress);
      }
    }
    sink.commit(slab);
    if (options.progress && slabs > 1) options.progress(double(s + 1) / double(slabs), "slabs");
  }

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
