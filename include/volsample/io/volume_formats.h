// Volume file formats, by extension, in one place (spec/INTERFACE.md "Files").
//
// Every command that reads or writes a volume goes through this registry:
// `voxelize -o`, `molecule -o`, `info`, `slice`, `render --volume`, `volume`
// scene objects and the Python load()/save(). Adding a format is adding one
// entry to volumeFormats() (src/io/volume_formats.cpp).
//
//   .nrrd            NRRD (io/nrrd.h), read and written
//   .nii, .nii.gz    NIfTI-1 written (sform = qform = the grid's affine,
//                    scl_slope so readers get D), NIfTI-1/2 read (io/nifti.h)
//   .hdr             NIfTI-1 header/image pairs, read only
//   .vdb             OpenVDB (io/vdb.h): one FloatGrid "density", fog volume,
//                    written sparse, straight from the voxelizer (a sink)
// Any other extension is an error that lists the ones that work.
#pragma once

#include <functional>
#include <glm/mat4x4.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "volsample/io/nrrd.h"
#include "volsample/volume.h"
#include "volsample/voxel_sink.h"

namespace vs {

struct VolumeWriteOptions {
  NrrdEncoding nrrdEncoding = NrrdEncoding::Gzip;
  /// NIfTI output: the sform and qform codes (NIFTI_XFORM_*); unset = the
  /// format's default. A grid taken from a scan passes the scan's codes.
  std::optional<int> niftiSformCode, niftiQformCode;
};

struct VolumeFormat {
  std::string name;                     // "NRRD", "NIfTI-1", "OpenVDB"
  std::vector<std::string> extensions;  // lower case, with the dot: ".nii.gz"
  std::function<Volume(const std::string& path)> read;
  /// Null for read-only formats.
  std::function<void(const Volume&, const std::string& path, const VolumeWriteOptions&)> write;
  /// A sink that writes the file while the voxelizer runs, without the dense
  /// grid. Null: the output is voxelized densely, then written.
  std::function<std::unique_ptr<VoxelSink>(const std::string& path, const VolumeWriteOptions&)>
      sink;
};

/// The grid's affine as a matrix, world = m · [i, j, k, 1] (column-major glm:
/// m[3] is the origin): what NIfTI's sform/qform and OpenVDB's transform store.
/// Axis-aligned today (diagonal spacing); the formats write the general matrix.
glm::dmat4 worldFromIndexMatrix(const Grid& grid);

/// All known formats.
const std::vector<VolumeFormat>& volumeFormats();

/// The format a path's extension names (case-insensitive; the longest
/// matching extension wins, so ".nii.gz" beats ".gz"), or null.
const VolumeFormat* findVolumeFormat(const std::string& path);

/// The writable format for an output path. Throws vs::Error naming the path
/// and listing the extensions that work, e.g. "out.xyz: unknown output format
/// (expected .nrrd, .nii, .nii.gz or .vdb)".
const VolumeFormat& outputFormat(const std::string& path);

/// Reads any known format. Throws vs::Error naming the file.
Volume readVolume(const std::string& path);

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
