// OpenVDB volumes (.vdb), docs/INTERFACE.md "Files". The only interface to
// OpenVDB: its headers stay inside src/io/vdb_module/ (they compile slowly),
// which is built as libvolsample_vdb.so and loaded the first time a .vdb is
// read or written, so nothing else pays for loading OpenVDB. The module is
// looked for next to the program (or Python module) holding libvolsample, then
// in the install's library folder beside its bin/, then by the dynamic
// loader's search; $VOLSAMPLE_VDB_MODULE names it directly. Without it every
// function here throws vs::Error "OpenVDB support not found: <path>: ...".
//
// What a .vdb volsample writes holds:
//   - one openvdb::FloatGrid named "density", grid class fog volume,
//     background 0, creator "volsample", holding the density D (stored value
//     / 255 for uint8, / 65535 for uint16, the value for float32);
//   - sparse: only voxels with a non-zero value (D > 0) are active; blocks of
//     8^3 voxels that are all D = 1 are active tiles, and pruning merges
//     constant blocks further, so deep interiors cost no leaves;
//   - index coordinate (i, j, k) = voxel (i, j, k) of the written volume (of
//     the region, for a VdbFileSink), centred at world = affine · [i, j, k, 1]
//     through the grid's own transform (a ScaleTranslate map on an
//     axis-aligned grid, so grid.transform.indexToWorld((i, j, k)) is
//     origin + spacing * (i, j, k));
//   - grid metadata (strings): every Volume::metadata() key/value (the model,
//     the filter, per-object thresholds: volsample_*), plus volsample_dtype
//     ("uint8" | "uint16" | "float32") and volsample_dims ("nx ny nz"), from
//     which readVdb restores the exact dense volume (re-quantizing D to the
//     dtype gives back every stored value).
// Keys OpenVDB reserves for itself ("name", "class", "file_*", ...) cannot be
// written and are not read back as metadata.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// How a .vdb file's leaf buffers are compressed (the "compression" option):
/// each stores only its active values (OpenVDB's active-mask compression),
/// then nothing more (Fast), or Blosc LZ4 as OpenVDB does by default
/// (Default, which is also "best": OpenVDB's zlib option made bunny00 at
/// --res 1024 1.7x larger than Blosc, as large as no codec; docs/FORMATS.md).
enum class VdbCompression { Fast, Default };

/// Dense to sparse, as above, atomically (a temporary name in the same
/// folder, then a rename; nothing is left behind on error). Throws vs::Error
/// naming the file.
void writeVdb(const Volume& volume, const std::string& path,
              VdbCompression compression = VdbCompression::Default);

/// Reads the FloatGrid named "density" (else the file's first FloatGrid) into
/// a dense Volume. Dims and dtype come from volsample_dims / volsample_dtype
/// when present (voxel (0, 0, 0) = index (0, 0, 0)); otherwise the volume is
/// the active voxels' bounding box as float32, its origin moved to the box's
/// first voxel. Values outside the dims are dropped. The transform must be
/// linear and axis-aligned with positive voxel sizes (what Grid can hold).
/// Throws vs::Error naming the file for a missing, truncated or corrupt file,
/// one with no FloatGrid, an empty grid without dims, or a volume too large for
/// memory (checkAllocation: the message says how much it would need).
Volume readVdb(const std::string& path);
/// The grid readVdb's volume would have, from the grids' metadata and
/// transform alone (`--like`): volsample_dims, else the file's recorded
/// active bounding box. Throws vs::Error naming the file.
Grid readVdbGrid(const std::string& path);

/// The sparse output path: the voxelizer writes 8-deep z-slabs (one leaf
/// layer) into one reused zero-filled buffer; commit() turns each 8^3 block
/// of the slab, in parallel (oneTBB), into nothing (all zero), an active
/// leaf-level tile of value 1 (all full) or a leaf (active where D > 0), and
/// inserts them into the tree from the calling thread. finish() prunes, sets
/// the metadata and writes the file atomically. Peak memory is the slab plus
/// the tree (the band and the tiles), never nx * ny * nz. VDB index (0, 0, 0)
/// is the region's first voxel and the transform is grid.subGrid(region)'s,
/// so the file equals writeVdb() of the dense volume of the region.
class VdbFileSink : public VoxelSink {
 public:
  explicit VdbFileSink(std::string path, VdbCompression compression = VdbCompression::Default);
  ~VdbFileSink() override;
  VdbFileSink(const VdbFileSink&) = delete;
  VdbFileSink& operator=(const VdbFileSink&) = delete;

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override;
  std::int64_t slabDepth() const override { return 8; }
  SlabView acquire(const IndexBox& box) override;
  void commit(const SlabView& slab) override;
  void finish() override;

 private:
  std::unique_ptr<VoxelSink> impl_;  // the module's sink (src/io/vdb_module/)
};

}  // namespace vs
