// What part of the grid each object can change, without voxelizing: the
// reach of the voxelizer's writer for each top-level object (object_writer.h).
//
// Contract. objectReaches(grid, objects, options) returns, for objects[o],
// the box of voxels of options.region (the whole grid when unset) that the
// voxelizer may change for that object under options.model and
// options.filter: exactly the box voxelizeToSink's writer for it reports, so
// every voxel outside it gets 0 from that object. Hence a block voxelized
// with only the objects whose reach meets the block is bit-identical to that
// block of the whole result (objects combine by maximum): tiled and
// distributed runs (docs/DISTRIBUTED.md) cull each tile's geometry with it.
// An empty box means the object touches no voxel of the region. Bad objects
// or options throw vs::Error, naming the object as the voxelizer does.
//
// Cost: each object's density model and writer are prepared as for a
// voxelization (a mesh bins its triangles), but no voxel is written.
#pragma once

#include <vector>

#include "volsample/core/grid.h"
#include "volsample/models/object.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

std::vector<IndexBox> objectReaches(const Grid& grid, const std::vector<Object>& objects,
                                    const VoxelizeOptions& options);

}  // namespace vs
