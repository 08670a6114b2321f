// The registry's NRRD entry (io/volume_formats.h): .nrrd read and written,
// streamed slab by slab from the voxelizer; its one option, "encoding".
#include "volsample/io/nrrd.h"
#include "volsample/io/volume_format.h"

namespace vs {

namespace {

NrrdEncoding encodingOf(const VolumeWriteOptions& o) {
  return textOption(o.format, "encoding", "gzip") == "raw" ? NrrdEncoding::Raw : NrrdEncoding::Gzip;
}

GzipLevel gzipLevelOf(const VolumeWriteOptions& o) { return gzipLevel(o.format); }

}  // namespace

VolumeFormat nrrdVolumeFormat() {
  VolumeFormat f;
  f.name = "NRRD";
  f.extensions = {".nrrd"};
  f.read = readNrrd;
  f.grid = [](const std::string& path) { return ReferenceGrid{readNrrdGrid(path), {}}; };
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    writeNrrd(v, path, encodingOf(o), o.frames, gzipLevelOf(o));
  };
  f.sink = [](const std::string& path, const VolumeWriteOptions& o) {
    return nrrdSink(path, encodingOf(o), gzipLevelOf(o));  // streamed slab by slab
  };
  f.options = {{"encoding", "NRRD data encoding", {"gzip", "raw"}, "gzip"}, compressionOption()};
  return f;
}

}  // namespace vs
