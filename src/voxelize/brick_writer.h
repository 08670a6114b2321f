// The generic object writer (object_writer.h): the brick pass
// (brick_pass.h) over the object's reach, its bounds dilated by the filter
// support. Internal to src/voxelize; everything else gets it through
// makeObjectWriter().
#pragma once

#include <functional>

#include "brick_pass.h"
#include "volsample/voxelize/object_writer.h"

namespace vs::voxelize_detail {

// The generic writer: bricks classified by distance, rows through the model.
class BrickWriter final : public ObjectWriter {
 public:
  explicit BrickWriter(const WriterContext& c)
      : grid_(*c.grid),
        density_(*c.density),
        reach_(reachOf(grid_, c.region, density_.shape().bounds(), density_.supportRadius())) {}
  WriteMode mode() const override { return WriteMode::Tiled; }
  IndexBox reach() const override { return reach_; }
  VoxelizeStats write(const SlabView& slab, const std::function<void(double)>& progress) override {
    return writeBricksAnyType(grid_, reach_.intersected(slab.box), density_, slab, progress);
  }

 private:
  const Grid& grid_;
  const ObjectDensity& density_;
  IndexBox reach_;
};

}  // namespace vs::voxelize_detail
