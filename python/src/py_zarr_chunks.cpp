// volsample._core._ome_zarr_metadata(): the metadata files of an OME-Zarr
// pyramid written by the C++ writer itself (io/ome_zarr.h), without any voxel,
// so that volsample.distributed, which stores the chunks from its workers,
// gives a group equal byte for byte to `volsample voxelize --levels N`'s and
// vs.save(levels)'s: the same .zgroup, group .zattrs (multiscales with the
// level grids' scale and translation), and each level's .zarray and .zattrs.
//
// Contract: writes at `path` (a new directory; through a temporary name and a
// rename, as every Zarr output) the group of `levels` levels of the grid
// (shape, spacing, origin; axis-aligned), each level's arrays declared with
// `dtype`, `chunks` (x, y, z; cut to each level) and the codec, and no chunk
// (all chunks absent read as the fill value 0). `metadata[k]` is level k's
// `volsample` dict (level 0's is the group's too).
#include <fmt/format.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <map>
#include <string>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/io/ome_zarr.h"
#include "volsample/io/zarr.h"

namespace py = pybind11;

namespace vs_python {

namespace {

vs::ZarrCodec codecArg(const std::string& codec) {
  if (codec == "blosc") return vs::ZarrCodec::Blosc;
  if (codec == "zlib") return vs::ZarrCodec::Zlib;
  if (codec == "none") return vs::ZarrCodec::None;
  throw vs::Error(fmt::format("codec must be \"blosc\", \"zlib\" or \"none\" (got \"{}\")", codec));
}

void writeOmeZarrMetadata(const std::string& path, const std::array<std::int64_t, 3>& shape,
                          const std::array<double, 3>& spacing, const std::array<double, 3>& origin,
                          int levels, const std::string& dtype,
                          const std::vector<std::map<std::string, std::string>>& metadata,
                          const std::array<std::int64_t, 3>& chunks, const std::string& codec,
                          int clevel) {
  vs::Grid fine;
  for (int a = 0; a < 3; ++a) {
    fine.dims[a] = shape[a];
    fine.spacing[a] = spacing[a];
    fine.origin[a] = origin[a];
  }
  if (int(metadata.size()) != levels)
    throw vs::Error(
        fmt::format("{}: {} metadata dicts for {} levels", path, metadata.size(), levels));
  vs::ZarrWriteOptions o;
  o.chunks = chunks;
  o.codec = codecArg(codec);
  o.level = clevel;
  const vs::DType type = vs::parseDType(dtype);
  py::gil_scoped_release release;
  vs::OmeZarrWriter writer(path, levels, o);
  for (int k = 0; k < levels; ++k) {
    const vs::Grid g = vs::omeZarrLevelGrid(fine, k);
    const std::unique_ptr<vs::VoxelSink> sink = writer.levelSink(k);
    sink->begin(g, g.box(), type, metadata[std::size_t(k)]);
    sink->finish();  // no slab: every chunk stays absent
  }
  writer.commit();
}

}  // namespace

void bindZarrChunks(py::module_& m) {
  m.def("_ome_zarr_metadata", &writeOmeZarrMetadata, py::arg("path"), py::arg("shape"),
        py::arg("spacing"), py::arg("origin"), py::arg("levels"), py::arg("dtype"),
        py::arg("metadata"), py::arg("chunks"), py::arg("codec"), py::arg("clevel"),
        R"doc(Write an OME-Zarr pyramid's metadata files, and no chunk, at path.

The group the C++ writer makes for `volsample voxelize --levels N` (the same
bytes), for a grid of shape (nx, ny, nz), spacing and origin (axis-aligned):
levels levels, arrays of dtype with chunks (cx, cy, cz) cut to each level,
codec "blosc" (lz4, byte shuffle, clevel), "zlib" (level clevel) or "none";
metadata[k] is level k's volsample dict. volsample.distributed stores the
chunks itself.)doc");
}

}  // namespace vs_python
