#include "volsample/voxelize/voxel_sink.h"

#include <cstring>

#include "volsample/core/error.h"

namespace vs {

void DenseSink::begin(const Grid& grid, const IndexBox& region, DType dtype,
                      const std::map<std::string, std::string>& metadata) {
  region_ = region;
  volume_ = Volume(grid.subGrid(region), dtype);  // zero-filled
  volume_.metadata() = metadata;
}

SlabView DenseSink::acquire(const IndexBox& box) {
  // One slab, the whole region (slabDepth() == 0): the volume itself.
  if (!(box == region_)) throw Error("DenseSink: a slab must be the whole region");
  return {box, volume_.dtype(), volume_.data()};
}

void SliceTap::begin(const Grid& grid, const IndexBox& region, DType dtype,
                     const std::map<std::string, std::string>& metadata) {
  grid_ = grid;
  region_ = region;
  next_.begin(grid, region, dtype, metadata);
}

void SliceTap::commit(const SlabView& slab) {
  // The slice the `slice` command shows by default: the middle one.
  const std::int64_t k = region_.lo[2] + region_.size(2) / 2;
  if (callback_ && k >= slab.box.lo[2] && k < slab.box.hi[2]) {
    IndexBox one = region_;
    one.lo[2] = k;
    one.hi[2] = k + 1;
    Volume slice(grid_.subGrid(one), slab.dtype);
    std::memcpy(slice.data(),
                slab.data + slab.offset(slab.box.lo[0], slab.box.lo[1], k) * dtypeSize(slab.dtype),
                slice.byteSize());
    callback_(slice);
  }
  next_.commit(slab);
}

}  // namespace vs
