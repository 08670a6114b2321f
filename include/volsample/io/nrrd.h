// NRRD volumes (attached header, NRRD0004), spec/INTERFACE.md "Files".
//
// Written: `space directions` (sx,0,0) (0,sy,0) (0,0,sz) and `space origin`
// (ox,oy,oz), so voxel (i, j, k) has its centre at origin + spacing * (i, j, k)
// exactly as Grid says; Volume::metadata() becomes sorted `key:=value` lines.
//
// Read: the common variants (see readNrrd). uint8, uint16 and float32 data keep
// their dtype; every other sample type becomes float32 holding the raw values.
#pragma once

#include <memory>
#include <string>

#include "volsample/volume.h"
#include "volsample/voxel_sink.h"

namespace vs {

enum class NrrdEncoding { Raw, Gzip };

/// Writes atomically (io/atomic_file.h): on failure nothing is left at `path`
/// and an existing file there is untouched. Gzip output streams through zlib,
/// so no compressed copy of the whole volume is held in memory. Metadata keys
/// must be non-empty without ":=" or line breaks; values have '\' and line
/// breaks escaped as NRRD says.
void writeNrrd(const Volume& volume, const std::string& path,
               NrrdEncoding encoding = NrrdEncoding::Gzip);

/// The voxelizer's streaming NRRD output: the header when voxelizing starts,
/// then each z-slab (a few MiB, through one reused buffer) compressed and
/// written as it completes, so the dense grid is never allocated. The file
/// equals writeNrrd's for the same volume, byte for byte.
std::unique_ptr<VoxelSink> nrrdSink(const std::string& path,
                                    NrrdEncoding encoding = NrrdEncoding::Gzip);

/// Reads an attached-header NRRD: encodings raw, gzip/gz and ascii/text;
/// little or big endian; `space directions` (axis-aligned; a negative one flips
/// the data so the Grid spacing is positive and every voxel keeps its world
/// position) or `spacings` (+ `axis mins` / `centers`); `space` or `space
/// dimension`; comments; `byte skip` / `line skip`. Throws vs::Error naming
/// the file and the problem for anything else or any damaged data.
Volume readNrrd(const std::string& path);

}  // namespace vs
