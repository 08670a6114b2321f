// MRC2014 maps (.mrc, .map), docs/FORMATS.md "MRC2014". The codec: the
// 1024-byte header written and parsed field by field.
//
// Written (writeMrc, mrcSink), little-endian (machine stamp 0x44 0x44 0 0):
//   - nx, ny, nz = mx, my, mz = the dims; mapc, mapr, maps = 1, 2, 3; the
//     samples x fastest (volsample's own order), so mrcfile's data[z, y, x]
//     is voxel (x, y, z); ispg 1 (one volume); nversion 20140;
//   - mode 2 (float32) for float32, mode 6 (uint16) for uint16, and for
//     uint8 also mode 6, holding the same integers 0..255 (MRC2014's mode 0
//     is signed, so 128..255 would read back negative); the extended header
//     says "uint8", and readMrc gives the uint8 volume back exactly;
//   - cella = dims * spacing, cellb = 90, 90, 90, so voxel_size = spacing;
//   - placement: the world position of voxel (0, 0, 0) is origin + nstart *
//     voxel_size per axis. When the grid's origin is a whole number of voxels
//     on all three axes (within 1e-9 voxel, and at most 10 * the largest dim
//     away, ChimeraX's limit) nxstart, nystart, nzstart hold those integers
//     and origin is 0; otherwise nstart is 0 and origin holds the grid's
//     origin. One of the two is always zero, so every reader (ChimeraX uses
//     origin when it is non-zero, else nstart * voxel_size; others add them)
//     places the map the same;
//   - dmin, dmax, dmean and rms (the standard deviation) of the stored values;
//   - a 4-byte-padded extended header (exttyp "MRCO", nsymbt its size): one
//     JSON object {"volsample": 1, "dtype", "dims", "origin", "spacing",
//     "metadata"}: the dtype, the grid in full double precision (the header's
//     fields are float32) and every Volume::metadata() key/value (strings;
//     invalid UTF-8 replaced);
//   - two labels saying what the values are and where the metadata is.
// Oriented grids (directions not the identity) are refused: MRC2014 has a
// voxel size per axis and no rotation.
//
// Read (readMrc): little- or big-endian (the machine stamp, else the byte
// order that makes nx sensible), modes 0 (int8; uint8 when IMOD's flags say
// so), 1 (int16), 2 (float32), 6 (uint16) and 12 (float16); any mapc, mapr,
// maps permutation (the voxels are reordered to x fastest); orthogonal cells
// only (angles 90, or 0 = unset). uint16 stays uint16, the other modes
// become float32 holding the raw values. The grid: voxel size cella / mx
// (1 when unset), origin as ChimeraX reads it (the origin field when it is
// non-zero, else nstart * voxel size); a file volsample wrote gives back its
// dtype, its exact grid (used while it agrees with the header) and its
// metadata; other files get their labels as metadata "mrc_label<n>". Throws
// vs::Error naming the file for a missing or short header, a map field that
// is not "MAP ", an unknown or complex mode, bad dims or axis mapping, a
// skewed cell, or data shorter than the header says.
#pragma once

#include <memory>
#include <string>

#include "volsample/core/volume.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// Writes `volume` as above, atomically (io/atomic_file.h).
void writeMrc(const Volume& volume, const std::string& path);

/// The voxelizer's streaming MRC output: the header and extended header when
/// voxelizing starts, each z-slab as it completes (through one reused
/// buffer), then the header again with the statistics, and the rename. The
/// file equals writeMrc's for the same volume, byte for byte.
std::unique_ptr<VoxelSink> mrcSink(const std::string& path);

Volume readMrc(const std::string& path);
/// The grid readMrc's volume would have, from the header alone (`--like`).
Grid readMrcGrid(const std::string& path);

}  // namespace vs
