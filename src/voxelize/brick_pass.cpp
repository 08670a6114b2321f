#include "brick_pass.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

namespace vs::voxelize_detail {

namespace {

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

}  // namespace

VoxelizeStats writeBricksAnyType(const Grid& g, const IndexBox& r, const ObjectDensity& density,
                                 const SlabView& slab,
                                 const std::function<void(double)>& progress) {
  return withSampleType(
      slab.dtype, [&](auto t) { return writeBricks<decltype(t)>(g, r, density, slab, progress); });
}

}  // namespace vs::voxelize_detail
