// The voxelizer's brick pass (voxelizer.h, step 3): the grid cut into 8x4x4
// bricks, each classified by one distance bound at its centre (outside, deep
// inside, band), runs of one class along x filled or evaluated through the
// density model. Internal to src/voxelize: the row kernel (writeBrickRow) is
// inline here so that both the brick pass (brick_pass.cpp) and the tiled pass
// (tiled_pass.cpp) compile it into their own loops.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/models/density_model.h"
#include "volsample/voxelize/object_writer.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs::voxelize_detail {

constexpr int kBx = 8, kBy = 4, kBz = 4;  // brick size in voxels

// Band runs are evaluated in chunks of this many voxels (a multiple of the
// brick width, so chunks start on brick boundaries as runAt() requires).
constexpr int kChunk = 32 * kBx;

inline std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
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
inline void brickPositions(const Grid& g, std::int64_t b0, std::int64_t nb,
                           std::vector<double>& voxelX, std::vector<double>& brickX) {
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

inline std::size_t countOffset(const IndexBox& b, std::int64_t i, std::int64_t j, std::int64_t k) {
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

/// Writes `density` into `slab` over `r` (reach ∩ slab), any sample type.
VoxelizeStats writeBricksAnyType(const Grid& g, const IndexBox& r, const ObjectDensity& density,
                                 const SlabView& slab, const std::function<void(double)>& progress);

}  // namespace vs::voxelize_detail
