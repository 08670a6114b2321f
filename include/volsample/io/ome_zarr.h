// OME-Zarr 0.4 multiscale groups (docs/FORMATS.md "OME-Zarr"), over the Zarr
// arrays of io/zarr.h.
//
// A group: `.zgroup`, and `.zattrs` with `multiscales` (version "0.4", axes
// z, y, x of type "space", datasets "0" ... "N-1", each with the
// coordinateTransformations `scale` and `translation` in z, y, x order) and
// `volsample` (level 0's metadata). Each level is an array stored (z, y, x),
// order C, so its chunk bytes are x fastest as volsample stores voxels; its
// own `.zattrs` hold its `volsample` metadata.
//
// Level k lies on omeZarrLevelGrid(grid, k): dims ceil(dims / 2^k), spacing
// 2^k h, first voxel centre origin + (2^k - 1) h / 2, so each coarse voxel
// covers 2^k fine ones. The levels are voxelized on those grids by the front
// ends (each level: voxelizeToSink into levelSink(k)); this file only writes
// and reads. Oriented grids, which NGFF 0.4 cannot express, are refused.
// The group is written under a temporary name and renamed when complete.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/io/zarr.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// The grid of level `level` (0: `grid` itself) of an axis-aligned grid.
Grid omeZarrLevelGrid(const Grid& grid, int level);

/// Throws vs::Error naming `path` when `grid` is oriented.
void checkOmeZarrGrid(const Grid& grid, const std::string& path);

class OmeZarrWriter {
 public:
  /// `levels` >= 1. Creates the temporary group beside `path`.
  OmeZarrWriter(const std::string& path, int levels, ZarrWriteOptions options);
  ~OmeZarrWriter();
  OmeZarrWriter(const OmeZarrWriter&) = delete;
  OmeZarrWriter& operator=(const OmeZarrWriter&) = delete;

  /// The sink of level k (0 <= k < levels): its begin() must get an
  /// axis-aligned grid (refused otherwise), the whole grid as the region.
  std::unique_ptr<VoxelSink> levelSink(int level);
  /// After every level's sink finished: the group's metadata, then the rename.
  void commit();

  struct State;  // (public for the level sinks of ome_zarr.cpp)

 private:
  std::unique_ptr<State> state_;
};

/// A one-level group (what `-o x.ome.zarr` without --levels writes).
std::unique_ptr<VoxelSink> omeZarrSink(const std::string& path, const ZarrWriteOptions& options);
void writeOmeZarr(const Volume& volume, const std::string& path, const ZarrWriteOptions& options);

/// The levels of a pyramid made elsewhere (Python's voxelize(levels=N)):
/// levels[k] must lie on omeZarrLevelGrid(levels[0]->grid(), k).
void writeOmeZarrLevels(const std::vector<const Volume*>& levels, const std::string& path,
                        const ZarrWriteOptions& options);

/// Level `level` of a group (its grid from the multiscales transforms).
Volume readOmeZarr(const std::string& path, int level = 0);
Grid readOmeZarrGrid(const std::string& path, int level = 0);
/// How many levels the group's first multiscale lists.
int omeZarrLevels(const std::string& path);

}  // namespace vs
