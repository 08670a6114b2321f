#include "object_scratch.h"

#include <fmt/format.h>

#include "volsample/core/error.h"

namespace vs::voxelize_detail {

ObjectScratch makeObjectScratch(const Grid& grid, const IndexBox& region, std::size_t objectCount,
                                const VoxelizeOptions& options,
                                const std::map<std::string, std::string>& metadata,
                                VoxelizeSummary& summary) {
  ObjectScratch scratch;
  const Grid out = grid.subGrid(region);
  if (options.labels) {
    if (objectCount > 65535)
      throw Error(fmt::format("--labels: {} objects do not fit uint16 labels (at most 65535)",
                              objectCount));
    summary.labels = Volume(out, objectCount < 256 ? DType::UInt8 : DType::UInt16);
    scratch.best = ZeroedBuffer(std::size_t(out.voxelCount()) * sizeof(float));  // 0.0f
  }
  if (options.fractions) {
    Grid stack = out;
    stack.dims[2] *= std::int64_t(std::max<std::size_t>(1, objectCount));
    summary.fractions = Volume(stack, options.dtype);
    summary.fractions.metadata() = metadata;
  }
  summary.labels.metadata() = metadata;
  scratch.region = region;
  return scratch;
}

}  // namespace vs::voxelize_detail
