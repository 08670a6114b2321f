#include "cell_writer.h"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <vector>

#include "brick_pass.h"
#include "cell_quadrature.h"
#include "cell_sphere.h"
#include "volsample/core/error.h"
#include "volsample/models/density_model.h"
#include "volsample/shapes/inlined.h"

namespace vs::voxelize_detail {

namespace {

// Triangles into index space in place (the array is the size of the mesh;
// a second one would be as many fresh pages), outward normals kept: the
// grid's affine is a rotation or reflection times a positive scale, and a
// reflection reverses the winding, so two vertices swap then.
TriangleList toIndexSpace(const Grid& g, TriangleList triangles) {
  const bool reflects = glm::determinant(g.directions) < 0.0;
  for (auto& t : triangles) {
    for (Vec3& p : t) p = g.indexFromWorld(p);
    if (reflects) std::swap(t[1], t[2]);
  }
  return triangles;
}

// Brick rows of `box` (bricks aligned to global indices, as brick_pass.h's),
// parallel, f(by, bz) per row.
template <class F>
void forBrickRows(const IndexBox& box, F&& f) {
  const std::int64_t by0 = floorDiv(box.lo[1], kBy), bz0 = floorDiv(box.lo[2], kBz);
  const std::int64_t nby = floorDiv(box.hi[1] - 1, kBy) - by0 + 1;
  const std::int64_t nbz = floorDiv(box.hi[2] - 1, kBz) - bz0 + 1;
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nby * nbz, 1), [&](const auto& r) {
    for (std::int64_t q = r.begin(); q != r.end(); ++q) f(by0 + q % nby, bz0 + q / nby);
  });
}

}  // namespace

CellWriter::CellWriter(const WriterContext& c) {
  const Grid& grid = *c.grid;
  const Object& object = c.object ? *c.object : c.density->object();
  if (containsSampledData(object))
    throw Error(
        "the cell filter does not apply to sampled data (a volume object, or a csg node over "
        "one): its density is a reconstruction, not a solid; use another filter for it");
  // One cell: the reach of a cell whose centre is within its half diagonal of
  // the bounds (reachOf rounds out to whole voxels).
  reach_ = reachOf(grid, c.region, object.shape->bounds(), glm::length(grid.spacing));
  const bool oriented = !grid.axisAligned();
  frameGrid_ = oriented ? grid.localFrame() : grid;
  frame_ = oriented ? inGridFrame(object, grid) : object;
  tolerance_ = object.isCsg() ? kCellCsgTolerance : kCellTolerance;
  TriangleList triangles;
  if (!object.isCsg() && object.shape->boundaryTriangles(triangles))
    poly_ = std::make_unique<PolyhedronCells>(toIndexSpace(grid, std::move(triangles)));
  // A ball (in the frame, where cells are boxes): its own cross-section path.
  if (!frame_.isCsg())
    visitInlined(*frame_.shape, [&](const auto& s) {
      if constexpr (isRound<std::decay_t<decltype(s)>>) {
        const RoundSolid solid = s.roundSolid();
        if (!solid.capsule) ball_ = Ball{solid.a, solid.radius};
      }
    });
}

CellWriter::~CellWriter() = default;

VoxelizeStats CellWriter::write(const SlabView& slab, const std::function<void(double)>& progress) {
  const IndexBox box = reach_.intersected(slab.box);
  if (box.empty()) return {};
  return withSampleType(slab.dtype, [&](auto t) {
    using T = decltype(t);
    return poly_ ? writePolyhedral<T>(slab, box, progress)
                 : writeQuadrature<T>(slab, box, progress);
  });
}

template <class T>
VoxelizeStats CellWriter::writePolyhedral(const SlabView& slab, const IndexBox& box,
                                          const std::function<void(double)>& progress) const {
  std::int64_t rows = 0;
  {
    const std::int64_t nby = floorDiv(box.hi[1] - 1, kBy) - floorDiv(box.lo[1], kBy) + 1;
    const std::int64_t nbz = floorDiv(box.hi[2] - 1, kBz) - floorDiv(box.lo[2], kBz) + 1;
    rows = nby * nbz;
  }
  ProgressCounter counter(progress, rows);
  std::atomic<std::uint64_t> band{0};
  T* const data = slab.as<T>();
  forBrickRows(box, [&](std::int64_t by, std::int64_t bz) {
    IndexBox block = box;
    block.lo[1] = std::max(box.lo[1], by * kBy);
    block.hi[1] = std::min(box.hi[1], (by + 1) * kBy);
    block.lo[2] = std::max(box.lo[2], bz * kBz);
    block.hi[2] = std::min(box.hi[2], (bz + 1) * kBz);
    thread_local std::vector<double> d;
    d.resize(std::size_t(block.voxelCount()));
    poly_->fill(block, d);  // a cell's value does not depend on the block
    const std::int64_t nx = block.size(0);
    std::size_t at = 0;
    std::uint64_t crossed = 0;
    for (std::int64_t k = block.lo[2]; k < block.hi[2]; ++k)
      for (std::int64_t j = block.lo[1]; j < block.hi[1]; ++j) {
        T* const out = data + slab.offset(block.lo[0], j, k);
        for (std::int64_t i = 0; i < nx; ++i, ++at) {
          const double v = d[at];
          crossed += v > 0.0 && v < 1.0;
          out[i] = std::max(out[i], quantizeAs<T>(static_cast<float>(v)));
        }
      }
    band += crossed;
    counter.step();
  });
  VoxelizeStats stats;
  stats.bandVoxels = band;
  return stats;
}

template <class T>
VoxelizeStats CellWriter::writeQuadrature(const SlabView& slab, const IndexBox& box,
                                          const std::function<void(double)>& progress) const {
  const Grid& g = frameGrid_;
  const Shape& shape = *frame_.shape;
  const Vec3 h = g.spacing;
  const double cellHalfDiagonal = 0.5 * glm::length(h);
  // A brick's cells lie within this of its centre.
  const double brickHalfDiagonal = 0.5 * glm::length(Vec3(kBx, kBy, kBz) * h);
  const double tol = tolerance_;
  const Shape* const shapes[1] = {&shape};

  const std::int64_t bx0 = floorDiv(box.lo[0], kBx), nbx = floorDiv(box.hi[0] - 1, kBx) - bx0 + 1;
  const std::int64_t nby = floorDiv(box.hi[1] - 1, kBy) - floorDiv(box.lo[1], kBy) + 1;
  const std::int64_t nbz = floorDiv(box.hi[2] - 1, kBz) - floorDiv(box.lo[2], kBz) + 1;
  ProgressCounter counter(progress, nby * nbz);
  std::atomic<std::uint64_t> band{0}, interior{0}, skipped{0};
  T* const data = slab.as<T>();
  forBrickRows(box, [&](std::int64_t by, std::int64_t bz) {
    std::uint64_t nBand = 0, nInterior = 0, nSkipped = 0;
    const std::int64_t j0 = std::max(box.lo[1], by * kBy), j1 = std::min(box.hi[1], (by + 1) * kBy);
    const std::int64_t k0 = std::max(box.lo[2], bz * kBz), k1 = std::min(box.hi[2], (bz + 1) * kBz);
    for (std::int64_t b = bx0; b < bx0 + nbx; ++b) {
      const std::int64_t i0 = std::max(box.lo[0], b * kBx), i1 = std::min(box.hi[0], (b + 1) * kBx);
      // The brick's centre, from its global indices only.
      const Vec3 centre =
          cellCentre(g, b * kBx, by * kBy, bz * kBz) + 0.5 * Vec3(kBx - 1, kBy - 1, kBz - 1) * h;
      const double sd = shape.signedDistance(centre);
      if (sd >= brickHalfDiagonal) {
        ++nSkipped;
        continue;
      }
      const bool full = sd <= -brickHalfDiagonal;
      for (std::int64_t k = k0; k < k1; ++k)
        for (std::int64_t j = j0; j < j1; ++j) {
          T* const out = data + slab.offset(slab.box.lo[0], j, k);
          for (std::int64_t i = i0; i < i1; ++i) {
            double f;
            if (full) {
              f = 1.0;
            } else {
              const Vec3 c = cellCentre(g, i, j, k);
              const double d = shape.signedDistance(c);
              if (d >= cellHalfDiagonal) continue;
              if (d <= -cellHalfDiagonal) {
                f = 1.0;
              } else {
                f = ball_ ? ballBoxFraction(ball_->centre, ball_->radius, c - 0.5 * h, c + 0.5 * h)
                          : cellFraction(shapes, c - 0.5 * h, c + 0.5 * h, tol);
                ++nBand;
              }
            }
            if (f == 1.0) ++nInterior;
            T& o = out[i - slab.box.lo[0]];
            o = std::max(o, quantizeAs<T>(static_cast<float>(f)));
          }
        }
    }
    band += nBand;
    interior += nInterior;
    skipped += nSkipped;
    counter.step();
  });
  VoxelizeStats stats;
  stats.bandVoxels = band;
  stats.interiorVoxels = interior;
  stats.skippedBricks = skipped;
  return stats;
}

}  // namespace vs::voxelize_detail
