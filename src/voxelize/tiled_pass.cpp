#include "tiled_pass.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

namespace vs::voxelize_detail {

namespace {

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

  // Fewer tiles than a few per thread (a small grid, one object in the
  // exact model's Eq. 1 integration) would leave threads idle: their objects'
  // rows are split too. Many tiles keep one task per tile (no nested tasks
  // per object).
  const bool splitTiles = t1 - t0 < 4 * tbb::this_task_arena::max_concurrency();
  const std::size_t maxBricks = static_cast<std::size_t>(kTile[0] / kBx + 1);
  const auto sizeWorker = [&](Worker& w) {
    w.dist.resize(maxBricks);
    w.cls.resize(maxBricks);
    w.runs.reserve(maxBricks);
  };

  PassTotals totals;
  ProgressCounter counter(progress, t1 - t0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(t0, t1, 1), [&](const auto& range) {
    Worker w;
    sizeWorker(w);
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
        if (!splitTiles) {
          for (std::int64_t row = 0; row < rows; ++row) writeBrickRow(pass, row, w);
          continue;
        }
        // Few tiles: the object's brick rows in parallel too (they write
        // disjoint voxels and counts, so the bytes do not change).
        tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 1), [&](const auto& rr) {
          Worker rw;
          sizeWorker(rw);
          for (std::int64_t row = rr.begin(); row != rr.end(); ++row) writeBrickRow(pass, row, rw);
          totals.add(rw);
        });
      }
      // 2. Exact model: where the filter ball of a voxel sees two or more
      // objects, Eq. 1 of their set union (not the maximum of their
      // densities), as a csg union node would integrate it.
      if (exactUnion) {
        T* const data = slab.as<T>();
        // One plane of the tile; planes write disjoint voxels, so few tiles
        // run theirs in parallel.
        const auto unionPlane = [&](std::int64_t k, std::vector<std::uint32_t>& planeIds) {
          for (std::int64_t j = tile.lo[1]; j < tile.hi[1]; ++j)
            for (std::int64_t i = tile.lo[0]; i < tile.hi[0]; ++i) {
              if (counts[countOffset(tile, i, j, k)] < 2) continue;
              T& out = data[slab.offset(i, j, k)];
              if (out == fullDensityAs<T>()) continue;
              const Vec3 p(voxelX[static_cast<std::size_t>(i - gbx0 * kBx)],
                           g.origin.y + g.spacing.y * double(j),
                           g.origin.z + g.spacing.z * double(k));
              planeIds.clear();
              for (const std::uint32_t* it = objs.bins.begin(t); it != objs.bins.end(t); ++it) {
                const IndexBox& r = objs.reach[*it];
                if (!objs.unionable[*it] || i < r.lo[0] || i >= r.hi[0] || j < r.lo[1] ||
                    j >= r.hi[1] || k < r.lo[2] || k >= r.hi[2])
                  continue;
                const ObjectDensity& d = *objs.densities[*it];
                if (d.shape().signedDistance(p) < d.supportRadius()) planeIds.push_back(*it);
              }
              if (planeIds.size() < 2) continue;
              const double d = objs.unionDensity(planeIds, p);
              out = std::max(out, quantizeAs<T>(static_cast<float>(d)));
            }
        };
        if (!splitTiles) {
          for (std::int64_t k = tile.lo[2]; k < tile.hi[2]; ++k) unionPlane(k, ids);
        } else {
          tbb::parallel_for(tbb::blocked_range<std::int64_t>(tile.lo[2], tile.hi[2], 1),
                            [&](const auto& kr) {
                              std::vector<std::uint32_t> own;
                              for (std::int64_t k = kr.begin(); k != kr.end(); ++k)
                                unionPlane(k, own);
                            });
        }
      }
      counter.step();
    }
    totals.add(w);
  });
  return totals.stats();
}

}  // namespace

VoxelizeStats writeTiledAnyType(const Grid& g, const IndexBox& region, const TiledObjects& objs,
                                const SlabView& slab, const std::function<void(double)>& progress) {
  return withSampleType(
      slab.dtype, [&](auto t) { return writeTiled<decltype(t)>(g, region, objs, slab, progress); });
}

}  // namespace vs::voxelize_detail
