#include "volsample/voxelize/object_writer.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "brick_writer.h"
#include "cell_writer.h"
#include "volsample/models/density_model.h"
#include "volsample/shapes/shape.h"

namespace vs {

// Shape declares the hook (shapes/shape.h) and the voxelizer, which owns
// ObjectWriter, defines its default here: no writer of its own, so shapes/
// includes nothing of voxelize/ (docs/ARCHITECTURE.md, "Layering").
std::unique_ptr<ObjectWriter> Shape::fastWriter(const WriterContext&) const { return nullptr; }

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

std::unique_ptr<ObjectWriter> shapeWriter(const WriterContext& context) {
  if (context.density->object().isCsg()) return nullptr;
  return context.density->shape().fastWriter(context);
}

std::unique_ptr<ObjectWriter> makeObjectWriter(const WriterContext& context) {
  if (context.cell) return std::make_unique<voxelize_detail::CellWriter>(context);
  if (auto fast = shapeWriter(context)) return fast;
  return std::make_unique<voxelize_detail::BrickWriter>(context);
}

}  // namespace vs
