// The registry's NIfTI entries (io/volume_formats.h): .nii / .nii.gz read and
// written, .hdr / .hdr.gz pairs read only. Their options: "sform_code" and
// "qform_code", which a NIfTI reference grid (`--like`) passes on, so the
// output lies on the scan in every viewer.
#include "volsample/io/nifti.h"
#include "volsample/io/volume_format.h"
#include "volsample/io/volume_formats.h"

namespace vs {

namespace {

NiftiWriteOptions niftiOptions(const VolumeWriteOptions& o) {
  NiftiWriteOptions n;
  if (const auto code = intOption(o.format, "sform_code")) n.sformCode = *code;
  if (const auto code = intOption(o.format, "qform_code")) n.qformCode = *code;
  n.labels = o.content == VolumeContent::Labels;
  n.frames = o.frames;
  n.gzipLevel = gzipLevel(o.format);
  return n;
}

// A NIfTI file volsample wrote reads back with its own dtype and bytes.
constexpr const char* kNiftiName = "NIfTI-1";
constexpr const char* kNiftiPairName = "NIfTI-1 header/image pair";

Volume readNiftiVolume(const std::string& path) {
  return readNifti(path, {.keepDensityDType = true}).volume;
}

ReferenceGrid niftiGrid(const std::string& path) {
  const NiftiGrid n = readNiftiGrid(path);
  return {
      n.grid,
      {{"sform_code", std::to_string(n.sformCode)}, {"qform_code", std::to_string(n.qformCode)}}};
}

}  // namespace

VolumeFormat niftiVolumeFormat() {
  VolumeFormat f;
  f.name = kNiftiName;
  f.extensions = {".nii", ".nii.gz"};
  f.read = readNiftiVolume;
  f.grid = niftiGrid;
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    writeNifti(v, path, niftiOptions(o));
  };
  f.options = {{"sform_code", "NIfTI sform_code (NIFTI_XFORM_*, 0..5)", {}, "2"},
               {"qform_code", "NIfTI qform_code (NIFTI_XFORM_*, 0..5)", {}, "2"},
               compressionOption()};
  return f;
}

bool isNiftiPath(const std::string& path) {
  // The formats' own extension lists decide (the registry's lookup).
  const VolumeFormat* f = findVolumeFormat(path);
  return f && (f->name == kNiftiName || f->name == kNiftiPairName);
}

VolumeFormat niftiPairVolumeFormat() {
  VolumeFormat f;
  f.name = kNiftiPairName;
  f.extensions = {".hdr", ".hdr.gz"};
  f.read = readNiftiVolume;
  f.grid = niftiGrid;
  return f;
}

}  // namespace vs
