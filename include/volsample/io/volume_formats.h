// Volume file formats, by extension, in one place (docs/INTERFACE.md "Files").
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
#include "volsample/core/volume.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

/// What a volume file holds, for formats that can say it.
enum class VolumeContent {
  Density,    // D in [0, 1] (the default)
  Labels,     // integer labels (`--labels`): NIfTI without density scaling
  Fractions,  // `frames` densities along a 4th axis (`--fractions`)
};

struct VolumeWriteOptions {
  NrrdEncoding nrrdEncoding = NrrdEncoding::Gzip;
  /// NIfTI output: the sform and qform codes (NIFTI_XFORM_*); unset = the
  /// format's default. A grid taken from a scan passes the scan's codes.
  std::optional<int> niftiSformCode, niftiQformCode;
  VolumeContent content = VolumeContent::Density;
  /// Fractions: how many volumes the Volume holds along z (writeNrrd).
  std::int64_t frames = 1;
};

/// The grid of a volume file without its samples (`--like`, `"grid":
/// {"like": FILE}`), and what a NIfTI output needs to lie on it in viewers.
struct ReferenceGrid {
  Grid grid;
  /// NIfTI references: the header's sform_code and qform_code.
  std::optional<int> niftiSformCode, niftiQformCode;
};

struct VolumeFormat {
  std::string name;                     // "NRRD", "NIfTI-1", "OpenVDB"
  std::vector<std::string> extensions;  // lower case, with the dot: ".nii.gz"
  std::function<Volume(const std::string& path)> read;
  /// The header's grid only (null: the data are read to find it).
  std::function<ReferenceGrid(const std::string& path)> grid;
  /// Null for read-only formats.
  std::function<void(const Volume&, const std::string& path, const VolumeWriteOptions&)> write;
  /// A sink that writes the file while the voxelizer runs, without the dense
  /// grid. Null: the output is voxelized densely, then written.
  std::function<std::unique_ptr<VoxelSink>(const std::string& path, const VolumeWriteOptions&)>
      sink;
  /// Holds densities only: no labels, no fractions (OpenVDB's one FloatGrid).
  bool densityOnly = false;
};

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

/// Reads any known format. Throws vs::Error naming the file.
Volume readVolume(const std::string& path);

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
