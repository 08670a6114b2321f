// NRRD volumes (attached header, NRRD0004), docs/INTERFACE.md "Files".
//
// Written: `space directions` (sx,0,0) (0,sy,0) (0,0,sz) and `space origin`
// (ox,oy,oz), so voxel (i, j, k) has its centre at origin + spacing * (i, j, k)
// exactly as Grid says (an oriented grid: each axis' direction times its
// spacing); Volume::metadata() becomes sorted `key:=value` lines.
//
// Read: the common variants (see readNrrd). uint8, uint16 and float32 data keep
// their dtype; every other sample type becomes float32 holding the raw values.
#pragma once

#include <memory>
#include <string>

#include "volsample/core/volume.h"
#include "volsample/io/gzip_writer.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

enum class NrrdEncoding { Raw, Gzip };

/// Writes atomically (io/atomic_file.h): on failure nothing is left at `path`
/// and an existing file there is untouched. Gzip output streams through zlib,
/// so no compressed copy of the whole volume is held in memory. Metadata keys
/// must be non-empty without ":=" or line breaks; values have '\' and line
/// breaks escaped as NRRD says.
/// `frames` > 1 (`--fractions`): the volume holds that many volumes one
/// after another along z, written as a 4D NRRD (the 4th axis of kind
/// "list", space direction "none") on the grid of the first nz / frames slices.
/// `gzipLevel`: the deflate engine and level of the gzip encoding.
void writeNrrd(const Volume& volume, const std::string& path,
               NrrdEncoding encoding = NrrdEncoding::Gzip, std::int64_t frames = 1,
               GzipLevel gzipLevel = kDefaultGzipLevel);

/// The voxelizer's streaming NRRD output: the header when voxelizing starts,
/// then each z-slab (a few MiB, through two reused buffers) compressed and
/// written as it completes, so the dense grid is never allocated. The file
/// equals writeNrrd's for the same volume, byte for byte.
std::unique_ptr<VoxelSink> nrrdSink(const std::string& path,
                                    NrrdEncoding encoding = NrrdEncoding::Gzip,
                                    GzipLevel gzipLevel = kDefaultGzipLevel);

/// Reads an attached-header NRRD: encodings raw, gzip/gz and ascii/text;
/// little or big endian; `space directions` (any orthogonal axes: the Grid
/// keeps rotated and flipped directions and the file's voxel order; sheared
/// ones are an error) or `spacings` (+ `axis mins` / `centers`); `space` or `space
/// dimension`; comments; `byte skip` / `line skip`. Throws vs::Error naming
/// the file and the problem for anything else or any damaged data.
Volume readNrrd(const std::string& path);
/// The grid readNrrd's volume would have, from the header alone (`--like`).
Grid readNrrdGrid(const std::string& path);

}  // namespace vs
