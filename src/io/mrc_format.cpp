// The registry's MRC2014 entry (io/volume_formats.h): .mrc and .map read and
// written (io/mrc.h), streamed slab by slab from the voxelizer. One 3D map of
// densities: labels and fractions are refused (densityOnly), oriented grids by
// the writer. Uncompressed, so no options.
#include "volsample/io/mrc.h"
#include "volsample/io/volume_formats.h"

namespace vs {

VolumeFormat mrcVolumeFormat() {
  VolumeFormat f;
  f.name = "MRC2014";
  f.extensions = {".mrc", ".map"};
  f.read = readMrc;
  f.grid = [](const std::string& path) { return ReferenceGrid{readMrcGrid(path), {}}; };
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    outputFormat(path, o.content);  // densities only
    writeMrc(v, path);
  };
  f.sink = [](const std::string& path, const VolumeWriteOptions&) { return mrcSink(path); };
  f.densityOnly = true;
  return f;
}

}  // namespace vs
