// The registry's Zarr entry (io/volume_formats.h): `.zarr` arrays (io/zarr.h)
// read and written, streamed chunk row by chunk row from the voxelizer, and
// `.ome.zarr` OME-Zarr 0.4 groups (io/ome_zarr.h; their levels are written by
// writeOmeZarrPyramid, level 0 alone through this entry's sink). Options:
// the shared "compression" (Blosc clevels) and "chunks" (a cubic chunk edge).
#include <fmt/format.h>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/io/volume_formats.h"
#include "volsample/io/zarr.h"

namespace vs {

ZarrWriteOptions zarrWriteOptions(const FormatOptions& o) {
  ZarrWriteOptions z;
  // Blosc lz4 clevels by measurement (docs/FORMATS.md "Zarr"): 1 is the
  // fastest, 5 zarr-python's default, 9 the smallest.
  z.level = compressionLevel(o, CompressionLevels{1, 5, 9});
  if (const std::optional<int> c = intOption(o, "chunks")) {
    if (*c < 1 || *c > 4096) throw Error(fmt::format("chunks must be 1 to 4096 (got {})", *c));
    z.chunks = {*c, *c, *c};
  }
  return z;
}

namespace {

bool isOme(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return endsWith(lower(p), ".ome.zarr");
}

}  // namespace

VolumeFormat zarrVolumeFormat() {
  VolumeFormat f;
  f.name = "Zarr";
  f.extensions = {".zarr", ".ome.zarr"};
  f.read = [](const std::string& path) { return isOme(path) ? readOmeZarr(path) : readZarr(path); };
  f.readRegion = [](const std::string& path, const IndexBox& box) {
    if (!isOme(path)) return readZarrRegion(path, box);
    return cutVolume(readOmeZarr(path), box, path);  // levels are read whole
  };
  f.grid = [](const std::string& path) {
    return ReferenceGrid{isOme(path) ? readOmeZarrGrid(path) : readZarrGrid(path), {}};
  };
  f.write = [](const Volume& v, const std::string& path, const VolumeWriteOptions& o) {
    if (isOme(path)) {
      if (o.content == VolumeContent::Fractions)
        throw Error(
            fmt::format("{}: an OME-Zarr pyramid holds one volume, not per-object "
                        "fractions (use .zarr)",
                        path));
      writeOmeZarr(v, path, zarrWriteOptions(o.format));
    } else {
      writeZarr(v, path, zarrWriteOptions(o.format), o.frames);
    }
  };
  f.sink = [](const std::string& path, const VolumeWriteOptions& o) {
    return isOme(path) ? omeZarrSink(path, zarrWriteOptions(o.format))
                       : zarrSink(path, zarrWriteOptions(o.format));
  };
  f.options = {compressionOption(),
               {"chunks", "Zarr chunk edge in voxels (cubic chunks, cut to the grid)", {}, "128"}};
  return f;
}

}  // namespace vs
