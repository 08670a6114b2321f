// NIfTI-1 output (.nii, .nii.gz); NIfTI-1 and NIfTI-2 input (.nii, .nii.gz,
// .hdr/.img pairs). docs/INTERFACE.md "Files".
//
// Written (writeNifti): a 348-byte NIfTI-1 header, the 4-byte extension flag,
// one NIFTI_ECODE_COMMENT extension holding volsample's metadata, then the
// samples at vox_offset (352 + the extension's size, a multiple of 16):
//   - samples as stored (uint8, uint16, float32), native byte order, with
//     scl_slope = 1/255, 1/65535 or 1 and scl_inter = 0, so every reader's
//     scaled data (nibabel's get_fdata()) is the density D; cal_min/cal_max
//     = 0/1;
//   - sform and qform both the grid's affine, world = affine · [i, j, k, 1]
//     (the qform through niftilib's nifti_mat44_to_quatern, which keeps any
//     rotation; an axis-aligned grid is diagonal spacing plus the origin), so
//     nibabel.load(f).affine is that matrix; codes from NiftiWriteOptions,
//     default NIFTI_XFORM_ALIGNED_ANAT (2) for both: volsample's world is a
//     scene's, not a scanner's; xyzt_units unknown (world units are the scene's);
//   - the extension's text: a "# volsample" first line, the affine in full
//     double precision on a "# world_from_index:" line (the header's fields are
//     float32), then one key=value line per metadata entry ('\' and line
//     breaks escaped as in NRRD). readNifti gives that metadata back exactly.
// .nii.gz is the same stream through the parallel gzip writer (gzip_writer.h).
#pragma once

#include <glm/mat4x4.hpp>
#include <string>

#include "volsample/core/volume.h"
#include "volsample/io/gzip_writer.h"

namespace vs {

struct NiftiVolume {
  /// The samples as float32 (scl_slope/scl_inter applied when slope != 0),
  /// unless NiftiReadOptions::keepDensityDType finds volsample's own encoding.
  /// grid() is the file's affine (grid.h): origin, spacing and directions,
  /// rotated and flipped axes included, voxels in the file's order. Only a
  /// sheared affine has no grid: then grid() has origin 0 and the column
  /// lengths as spacing, and only worldFromIndex places the data. metadata(): a file
  /// volsample wrote gives back exactly the metadata it was written with;
  /// other files get "nifti_transform" (= transformSource) and "nifti_descrip"
  /// when present.
  Volume volume;
  /// Maps an index (i, j, k, 1) of `volume` to world coordinates: the file's
  /// affine (the grid's matrix, when it has a grid).
  glm::dmat4 worldFromIndex{1.0};
  /// Which affine the NIfTI standard picks: "sform" (sform_code > 0), else
  /// "qform" (qform_code > 0), else "pixdim" (scaling only).
  std::string transformSource;
  /// The header's sform_code and qform_code (NIFTI_XFORM_*).
  int sformCode = 0, qformCode = 0;
};

/// The header of a NIfTI file as a grid, without its samples (`--like`):
/// what readNifti's volume().grid() would be, and the codes. Throws vs::Error
/// naming the file for a damaged header, a sheared affine, or an image that is
/// not 3D (a 2D image, or a 4D one with more than one volume).
struct NiftiGrid {
  Grid grid;
  std::string transformSource;
  int sformCode = 0, qformCode = 0;
};
NiftiGrid readNiftiGrid(const std::string& path);

struct NiftiReadOptions {
  /// Keep uint8 / uint16 samples as stored when scl_slope is exactly 1/255 /
  /// 1/65535 (float32) and scl_inter is 0, which is volsample's density
  /// encoding: the Volume then has the file's dtype and bytes, so a written
  /// volume reads back equal. Off: every file becomes float32 (scaled values).
  bool keepDensityDType = false;
};

/// Reads a 3D image (or 4D with one volume). The file is checked before
/// niftilib sees it (header size, magic, dimensions, data size), so a damaged
/// or truncated file throws vs::Error naming it instead of crashing.
NiftiVolume readNifti(const std::string& path, const NiftiReadOptions& options = {});

/// Whether `path` names a file readNifti reads (a .nii, .nii.gz or an
/// .hdr/.img pair), by the volume-format registry's extensions.
bool isNiftiPath(const std::string& path);

struct NiftiWriteOptions {
  /// sform_code and qform_code (NIFTI_XFORM_*: 0 unknown, 1 scanner, 2 aligned,
  /// 3 Talairach, 4 MNI-152, 5 template); each in 0..5.
  int sformCode = 2, qformCode = 2;
  /// Volumes along a 4th axis (`--fractions`): the volume's grid then holds
  /// them one after another along z (dims nx, ny, nz * frames), written as a
  /// 4D image of nx x ny x nz x frames on the grid of the first nz slices.
  std::int64_t frames = 1;
  /// Integer labels (`--labels`): scl_slope 1 (the stored values themselves),
  /// intent NIFTI_INTENT_LABEL, cal_max the largest label.
  bool labels = false;
  /// The deflate engine and level for .nii.gz.
  GzipLevel gzipLevel = kDefaultGzipLevel;
};

/// Writes NIfTI-1 as above, gzip-compressed when the path ends in ".gz"
/// (case-insensitive), atomically (io/atomic_file.h). Throws vs::Error naming
/// the file for an empty volume, a bad grid, codes out of range, or metadata
/// keys that are empty or hold '=' or line breaks.
void writeNifti(const Volume& volume, const std::string& path,
                const NiftiWriteOptions& options = {});

}  // namespace vs
