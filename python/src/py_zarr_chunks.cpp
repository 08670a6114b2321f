// volsample._core._write_zarr_chunks(): one block's chunks encoded by the C++
// Zarr codec (io/zarr.h encodeZarrChunk, what vs.save and the CLI store) and
// written for volsample.distributed into a local folder, each atomically; and
// _ome_zarr_metadata(): the metadata files of an OME-Zarr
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
//
// _write_zarr_chunks contract: for block `data` (F order, voxels lo .. lo +
// data.shape of an array of `shape`), each chunk of the block holding a
// non-zero value (float -0.0 counts as 0, as zarr's and the Python writer's
// test) is padded to the chunk shape, encoded, written to a new file in `tmp`
// and renamed to root/prefix + its key (i/j/k, or k/j/i with `zyx`; folders
// made only below `root`); an all-zero chunk's file is removed when
// `delete_empty`. Returns [[i, j, k, nbytes, crc32]] of the stored chunks, in
// the order z, y, x of chunk index (what distributed_store's markers record).
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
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

// A name for a temporary file, unique across the worker's threads and processes.
std::string uniqueName() {
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t seed =
      std::random_device{}() ^ (std::uint64_t(std::random_device{}()) << 32);
  return fmt::format("{:016x}{:08x}", seed, counter.fetch_add(1));
}

// The folders of `path` below `root` (never `root` itself: a run whose folder
// was removed writes nothing).
void makeFoldersBelow(const std::filesystem::path& root, const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> missing;
  std::error_code ec;
  for (std::filesystem::path f = folder;
       f != root && !f.empty() && !std::filesystem::is_directory(f, ec); f = f.parent_path())
    missing.push_back(f);
  for (auto it = missing.rbegin(); it != missing.rend(); ++it)
    std::filesystem::create_directory(*it, ec);
}

py::list writeZarrChunks(const std::string& root, const std::string& tmpDir, const py::array& data,
                         const std::array<std::int64_t, 3>& lo,
                         const std::array<std::int64_t, 3>& shape,
                         const std::array<std::int64_t, 3>& chunks, const std::string& codec,
                         int clevel, bool zyx, const std::string& prefix,
                         const std::string& separator, bool deleteEmpty) {
  if (data.ndim() != 3 || !(data.flags() & py::array::f_style))
    throw vs::Error("_write_zarr_chunks: data must be a 3D array in F order");
  const char kind = data.dtype().kind();
  const std::size_t es = std::size_t(data.itemsize());
  if (!((kind == 'u' && (es == 1 || es == 2)) || (kind == 'f' && es == 4)))
    throw vs::Error("_write_zarr_chunks: data must be uint8, uint16 or float32");
  std::array<std::int64_t, 3> hi{};
  for (int a = 0; a < 3; ++a) {
    hi[a] = lo[a] + data.shape(a);
    if (lo[a] < 0 || hi[a] > shape[a] || chunks[a] < 1 || lo[a] % chunks[a] != 0)
      throw vs::Error("_write_zarr_chunks: the block is not whole chunks of the array");
  }
  vs::ZarrWriteOptions o;
  o.codec = codecArg(codec);
  o.level = clevel;
  const auto* src = static_cast<const std::uint8_t*>(data.data());
  const std::int64_t bx = data.shape(0), by = data.shape(1);
  std::vector<std::array<std::int64_t, 5>> stored;
  {
    py::gil_scoped_release release;
    const std::size_t chunkBytes = std::size_t(chunks[0] * chunks[1] * chunks[2]) * es;
    std::int64_t first[3], last[3];
    for (int a = 0; a < 3; ++a)
      first[a] = lo[a] / chunks[a], last[a] = (hi[a] + chunks[a] - 1) / chunks[a];
    for (std::int64_t ck = first[2]; ck < last[2]; ++ck)
      for (std::int64_t cj = first[1]; cj < last[1]; ++cj)
        for (std::int64_t ci = first[0]; ci < last[0]; ++ci) {
          const std::int64_t c[3] = {ci, cj, ck};
          std::int64_t n[3], off[3];  // the chunk's voxels within the grid, its offset in the block
          for (int a = 0; a < 3; ++a) {
            off[a] = c[a] * chunks[a] - lo[a];
            n[a] = std::min(chunks[a], shape[a] - c[a] * chunks[a]);
          }
          std::vector<std::uint8_t> raw(chunkBytes, 0);
          bool any = false;
          const std::size_t row = std::size_t(n[0]) * es;
          for (std::int64_t z = 0; z < n[2]; ++z)
            for (std::int64_t y = 0; y < n[1]; ++y) {
              const std::uint8_t* s =
                  src + (std::size_t(((off[2] + z) * by + off[1] + y) * bx + off[0])) * es;
              std::memcpy(raw.data() + std::size_t((z * chunks[1] + y) * chunks[0]) * es, s, row);
              if (any) continue;
              if (kind == 'f') {
                for (std::int64_t x = 0; x < n[0] && !any; ++x) {
                  float v;
                  std::memcpy(&v, s + std::size_t(x) * es, sizeof v);
                  any = v != 0.0f;
                }
              } else {
                any = std::any_of(s, s + row, [](std::uint8_t b) { return b != 0; });
              }
            }
          const std::string key =
              zyx ? fmt::format("{}{}{}{}{}{}", prefix, ck, separator, cj, separator, ci)
                  : fmt::format("{}{}{}{}{}{}", prefix, ci, separator, cj, separator, ck);
          const std::string path = root + "/" + key;
          if (!any) {
            if (deleteEmpty) std::remove(path.c_str());
            continue;
          }
          const std::vector<std::uint8_t> packed = vs::encodeZarrChunk(std::move(raw), es, o, path);
          makeFoldersBelow(root, std::filesystem::path(path).parent_path());
          vs::writeFileAtomically(path, packed.data(), packed.size(), tmpDir + "/" + uniqueName());
          const std::uint32_t crc = vs::zarrChunkCrc32(packed);
          stored.push_back({ci, cj, ck, std::int64_t(packed.size()), std::int64_t(crc)});
        }
  }
  py::list out;
  for (const auto& s : stored) out.append(py::make_tuple(s[0], s[1], s[2], s[3], s[4]));
  return out;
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
  m.def("_write_zarr_chunks", &writeZarrChunks, py::arg("root"), py::arg("tmp"), py::arg("data"),
        py::arg("lo"), py::arg("shape"), py::arg("chunks"), py::arg("codec"), py::arg("clevel"),
        py::arg("zyx"), py::arg("prefix"), py::arg("separator"), py::arg("delete_empty"),
        R"doc(Store the non-empty chunks of one block (volsample.distributed's tasks).

data: the block (F order, uint8, uint16 or float32) at voxel lo of an array of
shape, chunks (cx, cy, cz); each chunk with a non-zero value is encoded by the
C++ Zarr codec (codec "blosc", "zlib" or "none" at clevel), written to a new
file in tmp and renamed to root/prefix + "i/j/k" ("k/j/i" with zyx);
delete_empty removes an all-zero chunk's file. Returns [(i, j, k, nbytes,
crc32)] of the stored chunks.)doc");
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
