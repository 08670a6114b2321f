// Volume file formats, by extension, in one place (docs/INTERFACE.md "Files").
//
// Every command that reads or writes a volume goes through this registry:
// `voxelize -o`, `molecule -o`, `info`, `slice`, `render --volume`, `volume`
// scene objects and the Python load()/save() (whose list of formats,
// volsample.formats, is this one). Adding a format is
// its own files, with a function that returns its VolumeFormat entry
// (io/volume_format.h: extensions, reader, writer, sink, its own write
// options), and one line in src/io/volume_formats.cpp that lists it.
//
//   .nrrd            NRRD (io/nrrd.h), read and written
//   .nii, .nii.gz    NIfTI-1 written (sform = qform = the grid's affine,
//                    scl_slope so readers get D), NIfTI-1/2 read (io/nifti.h)
//   .hdr             NIfTI-1 header/image pairs, read only
//   .vdb             OpenVDB (io/vdb.h): one FloatGrid "density", fog volume,
//                    written sparse, straight from the voxelizer (a sink)
//   .mrc, .map       MRC2014 maps (io/mrc.h): mode 2 / 6, voxel size = spacing,
//                    streamed slab by slab; axis-aligned densities only
//   .zarr            Zarr v2 arrays (io/zarr.h), streamed chunk row by chunk row
//   .ome.zarr        OME-Zarr 0.4 groups (io/ome_zarr.h): level 0 read, one level
//                    written here (pyramids: `voxelize --levels`)
// Any other extension is an error that lists the ones that work.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/io/volume_format.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// All known formats.
const std::vector<VolumeFormat>& volumeFormats();

/// The format a path's extension names (case-insensitive; the longest
/// matching extension wins, so ".nii.gz" beats ".gz"), or null.
const VolumeFormat* findVolumeFormat(const std::string& path);

/// The writable format for an output path. Throws vs::Error naming the path
/// and listing the extensions that work, e.g. "out.xyz: unknown output format
/// (expected .nrrd, .nii, .nii.gz or .vdb)".
const VolumeFormat& outputFormat(const std::string& path);
/// The same for an output of `content`; also throws when the format cannot
/// hold it (labels or fractions as .vdb), naming the formats that can.
const VolumeFormat& outputFormat(const std::string& path, VolumeContent content);

/// Every format's write options, in registry order (a key that two formats
/// share is listed once): what `--encoding` and the like check against.
std::vector<FormatOption> formatOptions();

/// The names of the formats that declare write option `key`, in registry
/// order ("NRRD, NIfTI-1 or OpenVDB" for "compression", in help texts).
std::vector<std::string> formatsWithOption(std::string_view key);

/// Throws vs::Error for a key that no format declares, or a value that the
/// declaring format does not take ("encoding must be \"gzip\" or \"raw\"
/// (got \"zip\")"). writeVolume and outputSink check their options with it.
void checkFormatOptions(const FormatOptions& options);

/// Reads any known format. Throws vs::Error naming the file.
Volume readVolume(const std::string& path);

/// Voxels `box` (within the file's grid) of any volume file that readVolume
/// reads, as a Volume on the block's grid (Grid::subGrid) with the file's
/// metadata: only the chunks the block meets where the format can
/// (VolumeFormat::readRegion: Zarr), else the whole file read, then cut.
/// Throws vs::Error naming the file, also for a box outside its grid.
Volume readVolumeRegion(const std::string& path, const IndexBox& box);

/// The block `box` of `volume` as a Volume of its own (grid subGrid(box),
/// the same dtype and metadata). Throws vs::Error naming `path` for a box
/// outside the volume.
Volume cutVolume(const Volume& volume, const IndexBox& box, const std::string& path);

/// The grid of any volume file that readVolume reads, from its header where
/// the format allows (NRRD, NIfTI, OpenVDB). Throws vs::Error naming the file
/// when it is missing or unreadable, or its image is not 3D.
ReferenceGrid readVolumeGrid(const std::string& path);

/// Writes by extension, atomically (io/atomic_file.h): on failure nothing is
/// left at `path` and an old file there is untouched.
void writeVolume(const Volume& volume, const std::string& path,
                 const VolumeWriteOptions& options = {});

/// The sink that writes `path` when the voxelizer finishes: the format's own
/// sink (sparse / streaming), or a DenseSink that writes the file in finish().
/// Checks the extension first (outputFormat), so a bad one fails before any work.
std::unique_ptr<VoxelSink> outputSink(const std::string& path,
                                      const VolumeWriteOptions& options = {});

}  // namespace vs
