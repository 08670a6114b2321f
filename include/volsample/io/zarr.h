// Zarr v2 arrays (docs/FORMATS.md "Zarr"): the codec under the `.zarr` and
// `.ome.zarr` formats (io/ome_zarr.h), written and read without zarr-python.
//
// Written (the layout python/volsample/zarr_io.py and volsample.distributed
// write): a directory with `.zarray` (zarr_format 2, the stored dtype "|u1",
// "<u2" or "<f4", fill_value 0, dimension_separator "/", filters null) and
// `.zattrs` (`affine`: the 4x4 world-from-index matrix as nested lists;
// `volsample`: the metadata dict). Shape (nx, ny, nz) with order "F", so
// arr[i, j, k] = voxel (i, j, k) and a chunk's bytes are x fastest, as the
// library stores voxels; a `--fractions` volume is (nx, ny, nz, objects) with
// chunks one object deep. With `zyx` (OME-Zarr) the same bytes are declared
// as shape (nz, ny, nx), order "C". Chunks are compressed by Blosc (lz4,
// byte shuffle: zarr-python's default), zlib or not at all; a chunk whose
// voxels are all 0 is not stored (the fill value stands for it), an edge
// chunk is padded to the full chunk shape with 0 as Zarr says. Each chunk is
// written under a temporary name and renamed; the whole directory is written
// under a temporary name beside `path` and renamed into place when complete,
// replacing an older Zarr array or group there (anything else at `path` is
// refused), so a failure leaves no half-written array under the final name.
//
// Read: any 3D Zarr v2 array of those dtypes (also ">u2", ">f4"), order F or C,
// separator "." or "/", compressor blosc, zlib, gzip or null, no filters; its
// grid from `affine` (an array without it is refused: not a volsample volume,
// or a write that did not finish). Bad input (no .zarray, a
// dtype or codec it cannot read, a truncated or corrupt chunk, a shape that
// is not 3D) throws vs::Error naming the file.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/io/volume_format.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

enum class ZarrCodec { Blosc, Zlib, None };

struct ZarrWriteOptions {
  /// Chunk shape in voxels (x, y, z), cut to the grid.
  std::array<std::int64_t, 3> chunks{128, 128, 128};
  ZarrCodec codec = ZarrCodec::Blosc;
  int level = 5;  // Blosc clevel or zlib level
  /// Declare the array as (z, y, x), order C (OME-Zarr, NGFF's axis order);
  /// its `.zattrs` then hold only `volsample` (the group has the transforms).
  bool zyx = false;
};

/// The options a format's FormatOptions ask for ("compression": Blosc
/// clevels fast 1, default 5, best 9; "chunks": a cubic chunk edge).
ZarrWriteOptions zarrWriteOptions(const FormatOptions& options);

/// Writes `volume` as a Zarr array at `path` (a directory), atomically as
/// above. `frames` > 1: the volume holds that many volumes along z
/// (`--fractions`), written as a 4D array (x, y, z, frame).
void writeZarr(const Volume& volume, const std::string& path, const ZarrWriteOptions& options = {},
               std::int64_t frames = 1);

/// The voxelizer's streaming Zarr output: slabs one chunk deep, each slab's
/// chunks compressed in parallel and written as soon as it is committed, so
/// the dense grid is never allocated. The result reads back (readZarr) equal
/// to writeZarr's for the same volume.
std::unique_ptr<VoxelSink> zarrSink(const std::string& path, const ZarrWriteOptions& options = {});

/// A sink that writes one array into `directory` (created; no temporary name,
/// no rename): what zarrSink and the OME-Zarr levels are made of.
std::unique_ptr<VoxelSink> zarrArraySink(const std::string& directory,
                                         const ZarrWriteOptions& options);

/// The whole array as a Volume (its dtype, grid, metadata).
Volume readZarr(const std::string& path);
/// Only voxels `box` (within the array), reading only the chunks that meet
/// it: a Volume on that block's grid (Grid::subGrid) with `volsample_region`.
Volume readZarrRegion(const std::string& path, const IndexBox& box);
/// The grid, from `.zarray` and `.zattrs` alone (no chunk is read).
Grid readZarrGrid(const std::string& path);

/// The array's dims in voxel order (x, y, z) from `.zarray` alone; `zyx`:
/// the array is declared (z, y, x) (OME-Zarr).
std::array<std::int64_t, 3> readZarrDims(const std::string& path, bool zyx);
/// The whole array on a grid the caller knows (an OME-Zarr level: `zyx`, the
/// grid from its group's transforms), with `metadata`; its shape must be
/// grid.dims.
Volume readZarrArrayOn(const std::string& path, bool zyx, const Grid& grid,
                       const std::map<std::string, std::string>& metadata);

/// A directory written under a temporary name beside `path` and renamed into
/// place by commit() (replacing an older Zarr array or group; anything else
/// at `path` is refused in the constructor). Removed when never committed.
class ZarrDirectory {
 public:
  explicit ZarrDirectory(std::string path);
  ~ZarrDirectory();
  ZarrDirectory(const ZarrDirectory&) = delete;
  ZarrDirectory& operator=(const ZarrDirectory&) = delete;
  const std::string& temporary() const { return temporary_; }
  void commit();

 private:
  std::string path_, temporary_;
  bool committed_ = false;
};

/// One chunk's stored bytes, as every writer here encodes them: `raw` is the
/// whole chunk (padded with 0 past the grid), x fastest, native byte order
/// (swapped to little-endian here), elements of `elementSize` bytes; then
/// the codec of `options`. `path` names the chunk in errors. (Also what
/// volsample.distributed's tasks store through _core._write_zarr_chunks.)
std::vector<std::uint8_t> encodeZarrChunk(std::vector<std::uint8_t> raw, std::size_t elementSize,
                                          const ZarrWriteOptions& options, const std::string& path);

/// The CRC-32 of a stored chunk's bytes (zlib's; Python's zlib.crc32), which
/// volsample.distributed's markers record.
std::uint32_t zarrChunkCrc32(const std::vector<std::uint8_t>& bytes);

/// Writes `text` to `path` under a temporary name, then renames it (so a
/// reader never sees half a file). Throws vs::Error naming `path`.
void writeFileAtomically(const std::string& path, const std::string& text);

/// The same for `n` bytes at `data`, through the temporary file `temporary`
/// (default: `path` + ".partial"; writers that may race for one chunk, as
/// distributed tasks retried on another worker, give each a name of its own).
void writeFileAtomically(const std::string& path, const void* data, std::size_t n,
                         const std::string& temporary = {});

}  // namespace vs
