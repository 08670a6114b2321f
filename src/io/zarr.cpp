// Zarr v2 arrays (io/zarr.h): the .zarray header, the chunk codecs (Blosc
// through Debian's libblosc, zlib), the streaming and dense writers, the
// atomic directory, and the reader (whole array, a region, the grid alone).
#include "volsample/io/zarr.h"

#include <blosc.h>
#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/file_text.h"
#include "volsample/io/sample_type.h"
#include "volsample/voxelize/provenance.h"

namespace vs {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ------------------------------------------------------------ small helpers

std::string zarrDtypeOf(DType t) {
  switch (t) {
    case DType::UInt8:
      return "|u1";
    case DType::UInt16:
      return "<u2";
    case DType::Float32:
      break;
  }
  return "<f4";
}

std::string readText(const std::string& path, const std::string& what) {
  std::optional<std::string> text = tryReadFileText(path);
  if (!text) throw Error(fmt::format("{}: cannot open {}: {}", what, path, std::strerror(errno)));
  return std::move(*text);
}

// Reads a whole chunk file; false when it does not exist (the fill value).
bool readChunkFile(const std::string& path, std::vector<std::uint8_t>& out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    if (errno == ENOENT) return false;
    throw Error(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  }
  out.clear();
  std::uint8_t buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.insert(out.end(), buf, buf + n);
  const bool bad = std::ferror(f);
  std::fclose(f);
  if (bad) throw Error(fmt::format("{}: read failed", path));
  return true;
}

std::string randomSuffix() {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  return fmt::format("{:08x}{:04x}", rd(), (unsigned(::getpid()) + counter++) & 0xffff);
}

// ------------------------------------------------------------------ codecs

std::vector<std::uint8_t> encodeChunk(const std::vector<std::uint8_t>& raw, std::size_t es,
                                      const ZarrWriteOptions& o, const std::string& path) {
  std::vector<std::uint8_t> out;
  if (o.codec == ZarrCodec::None) return raw;
  if (o.codec == ZarrCodec::Blosc) {
    out.resize(raw.size() + BLOSC_MAX_OVERHEAD);
    // One internal thread: the chunks themselves run in parallel (oneTBB).
    const int n = blosc_compress_ctx(o.level, BLOSC_SHUFFLE, es, raw.size(), raw.data(), out.data(),
                                     out.size(), "lz4", 0, 1);
    if (n <= 0) throw Error(fmt::format("{}: blosc compression failed ({})", path, n));
    out.resize(std::size_t(n));
    return out;
  }
  uLongf n = compressBound(uLong(raw.size()));
  out.resize(n);
  if (compress2(out.data(), &n, raw.data(), uLong(raw.size()), o.level) != Z_OK)
    throw Error(fmt::format("{}: zlib compression failed", path));
  out.resize(n);
  return out;
}

enum class Compressor { Blosc, Zlib, None };

// Decodes a stored chunk into exactly `expected` bytes, else throws.
void decodeChunk(const std::vector<std::uint8_t>& in, Compressor c, std::uint8_t* out,
                 std::size_t expected, const std::string& path) {
  if (c == Compressor::None) {
    if (in.size() != expected)
      throw Error(fmt::format("{}: truncated or damaged chunk ({} bytes, expected {})", path,
                              in.size(), expected));
    std::memcpy(out, in.data(), expected);
    return;
  }
  if (c == Compressor::Blosc) {
    std::size_t nbytes = 0;
    if (in.size() < BLOSC_MIN_HEADER_LENGTH ||
        blosc_cbuffer_validate(in.data(), in.size(), &nbytes) != 0 || nbytes != expected)
      throw Error(fmt::format("{}: truncated or damaged blosc chunk ({} bytes)", path, in.size()));
    const int n = blosc_decompress_ctx(in.data(), out, expected, 1);
    if (n < 0 || std::size_t(n) != expected)
      throw Error(fmt::format("{}: damaged blosc chunk (decompression failed)", path));
    return;
  }
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK)  // zlib or gzip, by the header
    throw Error(fmt::format("{}: zlib init failed", path));
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = uInt(in.size());
  zs.next_out = out;
  zs.avail_out = uInt(expected);
  const int r = inflate(&zs, Z_FINISH);
  const std::size_t got = expected - zs.avail_out;
  inflateEnd(&zs);
  if (r != Z_STREAM_END || got != expected)
    throw Error(fmt::format("{}: truncated or damaged zlib/gzip chunk", path));
}

// ----------------------------------------------------------------- .zarray

json compressorJson(const ZarrWriteOptions& o) {
  if (o.codec == ZarrCodec::Blosc)
    return {
        {"id", "blosc"}, {"cname", "lz4"}, {"clevel", o.level}, {"shuffle", 1}, {"blocksize", 0}};
  if (o.codec == ZarrCodec::Zlib) return {{"id", "zlib"}, {"level", o.level}};
  return nullptr;
}

// Array axes in the order .zarray lists them, from voxel-order values.
json arrayAxes(const std::array<std::int64_t, 3>& v, std::int64_t fourth, bool zyx) {
  json a = zyx ? json::array({v[2], v[1], v[0]}) : json::array({v[0], v[1], v[2]});
  if (fourth > 0) a.push_back(fourth);
  return a;
}

json zarrayJson(const std::array<std::int64_t, 3>& dims, std::int64_t frames,
                const std::array<std::int64_t, 3>& chunks, DType dtype, const ZarrWriteOptions& o) {
  return {{"zarr_format", 2},
          {"shape", arrayAxes(dims, frames > 1 ? frames : 0, o.zyx)},
          {"chunks", arrayAxes(chunks, frames > 1 ? 1 : 0, o.zyx)},
          {"dtype", zarrDtypeOf(dtype)},
          {"compressor", compressorJson(o)},
          {"fill_value", 0},
          {"filters", nullptr},
          {"order", o.zyx ? "C" : "F"},
          {"dimension_separator", "/"}};
}

json affineJson(const Grid& g) {
  const glm::dmat4 m = g.worldFromIndexMatrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m[0][r], m[1][r], m[2][r], m[3][r]});
  return rows;
}

// --------------------------------------------------------------- the writer

// Writes the chunks of one array, one chunk row (a z range one chunk deep, one
// frame) at a time, each row's chunks in parallel.
class ChunkWriter {
 public:
  ChunkWriter(std::string dir, const std::array<std::int64_t, 3>& dims,
              std::array<std::int64_t, 3> chunks, DType dtype, const ZarrWriteOptions& o,
              std::int64_t frames)
      : dir_(std::move(dir)), dims_(dims), chunks_(chunks), dtype_(dtype), o_(o), frames_(frames) {}

  std::int64_t depth() const { return chunks_[2]; }

  // `slab`: voxels (0.., 0.., kz * cz ...) of frame `frame`, x fastest, the
  // full x and y extent, `depth` slices (the last row may be shallower).
  void writeRow(const std::uint8_t* slab, std::int64_t depth, std::int64_t kz, std::int64_t frame) {
    const std::int64_t nci = (dims_[0] + chunks_[0] - 1) / chunks_[0];
    const std::int64_t ncj = (dims_[1] + chunks_[1] - 1) / chunks_[1];
    const std::size_t es = dtypeSize(dtype_);
    const std::size_t rowBytes = std::size_t(dims_[0]) * es;
    tbb::parallel_for(std::int64_t(0), nci * ncj, [&](std::int64_t c) {
      const std::int64_t ci = c % nci, cj = c / nci;
      const std::int64_t x0 = ci * chunks_[0], y0 = cj * chunks_[1];
      const std::int64_t w = std::min(chunks_[0], dims_[0] - x0);
      const std::int64_t h = std::min(chunks_[1], dims_[1] - y0);
      std::vector<std::uint8_t> raw(std::size_t(chunks_[0] * chunks_[1] * chunks_[2]) * es, 0);
      bool any = false;
      for (std::int64_t z = 0; z < depth; ++z)
        for (std::int64_t y = 0; y < h; ++y) {
          const std::uint8_t* src =
              slab + std::size_t(z * dims_[1] + y0 + y) * rowBytes + std::size_t(x0) * es;
          std::uint8_t* dst = raw.data() + std::size_t((z * chunks_[1] + y) * chunks_[0]) * es;
          std::memcpy(dst, src, std::size_t(w) * es);
          if (!any)
            any = std::any_of(src, src + std::size_t(w) * es, [](std::uint8_t b) { return b; });
        }
      if (!any) return;  // all 0: the fill value stands for it
      if (std::endian::native == std::endian::big) swapSampleBytes(raw.data(), raw.size() / es, es);
      const std::string key = o_.zyx ? fmt::format("{}/{}/{}", kz, cj, ci)
                                     : (frames_ > 1 ? fmt::format("{}/{}/{}/{}", ci, cj, kz, frame)
                                                    : fmt::format("{}/{}/{}", ci, cj, kz));
      const std::string path = dir_ + "/" + key;
      const std::vector<std::uint8_t> packed = encodeChunk(raw, es, o_, path);
      std::error_code ec;
      fs::create_directories(fs::path(path).parent_path(), ec);
      writeFileAtomically(path, packed.data(), packed.size());
    });
  }

 private:
  std::string dir_;
  std::array<std::int64_t, 3> dims_, chunks_;
  DType dtype_;
  ZarrWriteOptions o_;
  std::int64_t frames_;
};

std::array<std::int64_t, 3> cutChunks(const std::array<std::int64_t, 3>& chunks,
                                      const std::array<std::int64_t, 3>& dims) {
  std::array<std::int64_t, 3> c{};
  for (int a = 0; a < 3; ++a) c[a] = std::max<std::int64_t>(1, std::min(chunks[a], dims[a]));
  return c;
}

void writeHeaderFiles(const std::string& dir, const Grid& grid, std::int64_t frames,
                      const std::array<std::int64_t, 3>& chunks, DType dtype,
                      const ZarrWriteOptions& o) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the directory: {}", dir, ec.message()));
  writeFileAtomically(dir + "/.zarray",
                      zarrayJson(grid.dims, frames, chunks, dtype, o).dump(4) + "\n");
}

void writeAttributes(const std::string& dir, const Grid& grid,
                     const std::map<std::string, std::string>& metadata, bool zyx) {
  json attrs{{"volsample", json(metadata)}};
  if (!zyx) attrs["affine"] = affineJson(grid);
  writeFileAtomically(dir + "/.zattrs", attrs.dump(4) + "\n");
}

class ZarrArraySink final : public VoxelSink {
 public:
  ZarrArraySink(std::string dir, ZarrWriteOptions o) : dir_(std::move(dir)), o_(o) {}

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    grid_ = grid.subGrid(region);
    region_ = region;
    dtype_ = dtype;
    metadata_ = metadata;
    const auto chunks = cutChunks(o_.chunks, grid_.dims);
    writeHeaderFiles(dir_, grid_, 1, chunks, dtype, o_);
    writer_ = std::make_unique<ChunkWriter>(dir_, grid_.dims, chunks, dtype, o_, 1);
  }
  std::int64_t slabDepth() const override { return writer_ ? writer_->depth() : o_.chunks[2]; }
  SlabView acquire(const IndexBox& box) override {
    slab_.assign(std::size_t(box.voxelCount()) * dtypeSize(dtype_), 0);
    return {box, dtype_, slab_.data()};
  }
  void commit(const SlabView& slab) override {
    const std::int64_t z0 = slab.box.lo[2] - region_.lo[2];
    const std::int64_t depth = writer_->depth();
    if (z0 % depth != 0 || slab.box.size(2) != std::min(depth, grid_.dims[2] - z0))
      throw Error(fmt::format("{}: a slab does not match the chunk rows", dir_));
    writer_->writeRow(slab.data, slab.box.size(2), z0 / depth, 0);
  }
  void finish() override {
    writeAttributes(dir_, grid_, metadata_, o_.zyx);
    slab_ = {};
  }

 private:
  std::string dir_;
  ZarrWriteOptions o_;
  Grid grid_;
  IndexBox region_;
  DType dtype_ = DType::UInt8;
  std::map<std::string, std::string> metadata_;
  std::unique_ptr<ChunkWriter> writer_;
  std::vector<std::uint8_t> slab_;
};

class ZarrFileSink final : public VoxelSink {
 public:
  ZarrFileSink(const std::string& path, const ZarrWriteOptions& o)
      : dir_(path), array_(dir_.temporary(), o) {}
  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    array_.begin(grid, region, dtype, metadata);
  }
  std::int64_t slabDepth() const override { return array_.slabDepth(); }
  SlabView acquire(const IndexBox& box) override { return array_.acquire(box); }
  void commit(const SlabView& slab) override { array_.commit(slab); }
  void finish() override {
    array_.finish();
    dir_.commit();
  }

 private:
  ZarrDirectory dir_;
  ZarrArraySink array_;
};

// ----------------------------------------------------------------- reading

struct ArrayInfo {
  std::string path;
  std::array<std::int64_t, 3> dims{}, chunks{};  // voxel order (x, y, z)
  std::array<std::int64_t, 3> stride{};          // a voxel axis' step inside a chunk
  DType dtype = DType::UInt8;
  bool swap = false;
  bool zyx = false;
  std::string separator = ".";
  Compressor compressor = Compressor::None;
  double fill = 0.0;
};

ArrayInfo readArrayInfo(const std::string& path, bool zyx) {
  ArrayInfo a;
  a.path = path;
  a.zyx = zyx;
  const std::string file = path + "/.zarray";
  if (std::error_code ec; !fs::exists(path, ec))
    throw Error(fmt::format("{}: cannot open: {}", path, std::strerror(ENOENT)));
  if (!fs::is_regular_file(file))
    throw Error(fmt::format("{}: not a Zarr array (no .zarray)", path));
  json z;
  try {
    z = json::parse(readText(file, path));
  } catch (const json::exception& e) {
    throw Error(fmt::format("{}: .zarray is not valid JSON ({})", path, e.what()));
  }
  auto fail = [&](const std::string& why) { throw Error(fmt::format("{}: {}", file, why)); };
  try {
    if (z.value("zarr_format", 0) != 2) fail("not a Zarr v2 array (zarr_format must be 2)");
    const auto shape = z.at("shape").get<std::vector<std::int64_t>>();
    const auto chunks = z.at("chunks").get<std::vector<std::int64_t>>();
    if (shape.size() != 3)
      fail(fmt::format("a volume is a 3D array (this one has {} dimensions)", shape.size()));
    if (chunks.size() != 3) fail("chunks must have 3 entries");
    const std::string dt = z.at("dtype").get<std::string>();
    if (dt == "|u1" || dt == "<u1" || dt == ">u1")
      a.dtype = DType::UInt8;
    else if (dt == "<u2" || dt == ">u2")
      a.dtype = DType::UInt16;
    else if (dt == "<f4" || dt == ">f4")
      a.dtype = DType::Float32;
    else
      fail(fmt::format("dtype \"{}\" is not one volsample reads (|u1, <u2 or <f4)", dt));
    a.swap =
        dtypeSize(a.dtype) > 1 && ((dt[0] == '>') != (std::endian::native == std::endian::big));
    const std::string order = z.value("order", "C");
    if (order != "C" && order != "F") fail("order must be \"C\" or \"F\"");
    std::array<std::int64_t, 3> st{};
    if (order == "F") {
      st = {1, chunks[0], chunks[0] * chunks[1]};
    } else {
      st = {chunks[1] * chunks[2], chunks[2], 1};
    }
    for (int v = 0; v < 3; ++v) {
      const int ax = zyx ? 2 - v : v;
      a.dims[v] = shape[std::size_t(ax)];
      a.chunks[v] = chunks[std::size_t(ax)];
      a.stride[v] = st[std::size_t(ax)];
      if (a.dims[v] < 1 || a.chunks[v] < 1) fail("shape and chunks must be positive");
    }
    if (z.contains("filters") && !z["filters"].is_null() && !z["filters"].empty())
      fail("filters are not supported");
    const json& c = z.at("compressor");
    if (c.is_null()) {
      a.compressor = Compressor::None;
    } else {
      const std::string id = c.at("id").get<std::string>();
      if (id == "blosc")
        a.compressor = Compressor::Blosc;
      else if (id == "zlib" || id == "gzip")
        a.compressor = Compressor::Zlib;
      else
        fail(fmt::format("compressor \"{}\" is not supported (blosc, zlib, gzip or null)", id));
    }
    if (z.contains("dimension_separator"))
      a.separator = z["dimension_separator"].get<std::string>();
    if (a.separator != "." && a.separator != "/")
      fail("dimension_separator must be \".\" or \"/\"");
    const json& f = z.value("fill_value", json(nullptr));
    if (f.is_number())
      a.fill = f.get<double>();
    else if (f.is_string())
      a.fill = f == "NaN" ? std::nan("") : f == "Infinity" ? INFINITY : -INFINITY;
  } catch (const json::exception& e) {
    fail(fmt::format("bad .zarray ({})", e.what()));
  }
  return a;
}

Grid gridOf(const ArrayInfo& a, const json* attrs) {
  Grid g;
  g.dims = a.dims;
  if (!attrs || !attrs->contains("affine"))
    throw Error(
        fmt::format("{}: no 'affine' attribute: not a volsample volume, or an incomplete "
                    "write (volsample writes the attributes last)",
                    a.path));
  glm::dmat4 m(1.0);
  try {
    const auto rows = attrs->at("affine").get<std::vector<std::vector<double>>>();
    if (rows.size() != 4 ||
        std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.size() != 4; }))
      throw Error("");
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[c][r] = rows[std::size_t(r)][std::size_t(c)];
  } catch (const std::exception&) {
    throw Error(fmt::format("{}: attribute 'affine' must be a 4x4 matrix of numbers", a.path));
  }
  if (const std::string why = gridFromMatrix(a.dims, m, g); !why.empty())
    throw Error(fmt::format("{}: attribute 'affine': {}", a.path, why));
  return g;
}

json readAttrs(const std::string& path) {
  const std::string file = path + "/.zattrs";
  if (!fs::is_regular_file(file)) return json::object();
  try {
    json j = json::parse(readText(file, path));
    if (!j.is_object()) throw Error(fmt::format("{}: .zattrs is not a JSON object", path));
    return j;
  } catch (const json::exception& e) {
    throw Error(fmt::format("{}: .zattrs is not valid JSON ({})", path, e.what()));
  }
}

std::map<std::string, std::string> metadataOf(const json& attrs) {
  std::map<std::string, std::string> md;
  if (auto it = attrs.find("volsample"); it != attrs.end() && it->is_object())
    for (const auto& [k, v] : it->items()) md[k] = v.is_string() ? v.get<std::string>() : v.dump();
  return md;
}

// Reads voxels `box` of the array into `out` (box.dims(), x fastest).
void readBlock(const ArrayInfo& a, const IndexBox& box, Volume& out) {
  const std::size_t es = dtypeSize(a.dtype);
  std::array<std::int64_t, 3> lo{}, n{};
  for (int v = 0; v < 3; ++v) {
    lo[v] = box.lo[v] / a.chunks[v];
    n[v] = (box.hi[v] - 1) / a.chunks[v] - lo[v] + 1;
  }
  const std::size_t chunkBytes = std::size_t(a.chunks[0] * a.chunks[1] * a.chunks[2]) * es;
  const auto d = box.dims();
  tbb::parallel_for(std::int64_t(0), n[0] * n[1] * n[2], [&](std::int64_t c) {
    const std::array<std::int64_t, 3> ci{lo[0] + c % n[0], lo[1] + (c / n[0]) % n[1],
                                         lo[2] + c / (n[0] * n[1])};
    const std::string key =
        a.zyx ? fmt::format("{}{}{}{}{}", ci[2], a.separator, ci[1], a.separator, ci[0])
              : fmt::format("{}{}{}{}{}", ci[0], a.separator, ci[1], a.separator, ci[2]);
    const std::string file = a.path + "/" + key;
    std::vector<std::uint8_t> stored, raw(chunkBytes);
    IndexBox cb;
    for (int v = 0; v < 3; ++v) {
      cb.lo[v] = ci[v] * a.chunks[v];
      cb.hi[v] = cb.lo[v] + a.chunks[v];
    }
    const IndexBox part = cb.intersected(box);
    if (!readChunkFile(file, stored)) {
      if (a.fill == 0.0) return;  // the volume is zero-filled
      withSampleType(a.dtype, [&](auto t) {
        using T = decltype(t);
        // An integer array's fill is a number in its range (NaN means 0 there).
        const T value = std::is_same_v<T, float> ? T(a.fill)
                        : std::isfinite(a.fill) && a.fill > 0
                            ? T(std::min(a.fill, double(std::numeric_limits<T>::max())))
                            : T(0);
        for (std::int64_t k = part.lo[2]; k < part.hi[2]; ++k)
          for (std::int64_t j = part.lo[1]; j < part.hi[1]; ++j)
            for (std::int64_t i = part.lo[0]; i < part.hi[0]; ++i)
              out.as<T>()[std::size_t((i - box.lo[0]) +
                                      d[0] * ((j - box.lo[1]) + d[1] * (k - box.lo[2])))] = value;
      });
      return;
    }
    decodeChunk(stored, a.compressor, raw.data(), chunkBytes, file);
    if (a.swap) swapSampleBytes(raw.data(), raw.size() / es, es);
    for (std::int64_t k = part.lo[2]; k < part.hi[2]; ++k)
      for (std::int64_t j = part.lo[1]; j < part.hi[1]; ++j) {
        std::uint8_t* dst =
            out.data() + std::size_t((part.lo[0] - box.lo[0]) +
                                     d[0] * ((j - box.lo[1]) + d[1] * (k - box.lo[2]))) *
                             es;
        const std::int64_t base = (j - cb.lo[1]) * a.stride[1] + (k - cb.lo[2]) * a.stride[2];
        if (a.stride[0] == 1) {
          std::memcpy(dst, raw.data() + std::size_t(base + part.lo[0] - cb.lo[0]) * es,
                      std::size_t(part.size(0)) * es);
        } else {
          for (std::int64_t i = part.lo[0]; i < part.hi[0]; ++i, dst += es)
            std::memcpy(dst, raw.data() + std::size_t(base + (i - cb.lo[0]) * a.stride[0]) * es,
                        es);
        }
      }
  });
}

}  // namespace

// ------------------------------------------------------------- public API

void writeFileAtomically(const std::string& path, const std::string& text) {
  writeFileAtomically(path, text.data(), text.size());
}

void writeFileAtomically(const std::string& path, const void* data, std::size_t n,
                         const std::string& temporary) {
  const std::string tmp = temporary.empty() ? path + ".partial" : temporary;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error(fmt::format("{}: cannot create: {}", path, std::strerror(errno)));
  const bool ok = std::fwrite(data, 1, n, f) == n;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: rename failed: {}", path, std::strerror(e)));
  }
}

ZarrDirectory::ZarrDirectory(std::string path) : path_(std::move(path)) {
  while (path_.size() > 1 && path_.back() == '/') path_.pop_back();
  std::error_code ec;
  if (fs::exists(fs::symlink_status(path_, ec))) {
    const bool zarr = fs::is_directory(path_, ec) &&
                      (fs::exists(path_ + "/.zarray", ec) || fs::exists(path_ + "/.zgroup", ec));
    if (!zarr)
      throw Error(fmt::format("{}: exists and is not a Zarr array; refusing to replace it", path_));
  }
  const fs::path p(path_);
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(parent, ec))
    throw Error(fmt::format("{}: the directory {} does not exist", path_, parent.string()));
  temporary_ =
      (parent / fmt::format(".{}.partial-{}", p.filename().string(), randomSuffix())).string();
  if (!fs::create_directory(temporary_, ec) || ec)
    throw Error(fmt::format("{}: cannot create {}: {}", path_, temporary_, ec.message()));
}

ZarrDirectory::~ZarrDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(temporary_, ec);
}

void ZarrDirectory::commit() {
  std::error_code ec;
  std::string old;
  if (fs::exists(fs::symlink_status(path_, ec))) {
    old = temporary_;
    old.replace(old.rfind(".partial-"), 9, ".old-");
    fs::rename(path_, old, ec);
    if (ec)
      throw Error(fmt::format("{}: cannot move the old array aside: {}", path_, ec.message()));
  }
  fs::rename(temporary_, path_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, path_, ec);
    throw Error(
        fmt::format("{}: cannot rename {} into place: {}", path_, temporary_, ec.message()));
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

void writeZarr(const Volume& volume, const std::string& path, const ZarrWriteOptions& options,
               std::int64_t frames) {
  Grid g = volume.grid();
  if (frames < 1 || g.dims[2] % frames != 0)
    throw Error(
        fmt::format("{}: {} frames do not divide the volume's {} slices", path, frames, g.dims[2]));
  if (frames > 1 && options.zyx)
    throw Error(fmt::format("{}: OME-Zarr levels hold one volume, not fractions", path));
  g.dims[2] /= frames;
  ZarrDirectory dir(path);
  const auto chunks = cutChunks(options.chunks, g.dims);
  writeHeaderFiles(dir.temporary(), g, frames, chunks, volume.dtype(), options);
  ChunkWriter writer(dir.temporary(), g.dims, chunks, volume.dtype(), options, frames);
  const std::size_t plane = std::size_t(g.dims[0] * g.dims[1]) * dtypeSize(volume.dtype());
  for (std::int64_t f = 0; f < frames; ++f)
    for (std::int64_t kz = 0; kz * chunks[2] < g.dims[2]; ++kz) {
      const std::int64_t z0 = kz * chunks[2];
      writer.writeRow(volume.data() + std::size_t(f * g.dims[2] + z0) * plane,
                      std::min(chunks[2], g.dims[2] - z0), kz, f);
    }
  writeAttributes(dir.temporary(), g, volume.metadata(), options.zyx);
  dir.commit();
}

std::unique_ptr<VoxelSink> zarrSink(const std::string& path, const ZarrWriteOptions& options) {
  return std::make_unique<ZarrFileSink>(path, options);
}

std::unique_ptr<VoxelSink> zarrArraySink(const std::string& directory,
                                         const ZarrWriteOptions& options) {
  return std::make_unique<ZarrArraySink>(directory, options);
}

Grid readZarrGrid(const std::string& path) {
  const ArrayInfo a = readArrayInfo(path, false);
  const json attrs = readAttrs(path);
  return gridOf(a, &attrs);
}

Volume readZarrRegion(const std::string& path, const IndexBox& box) {
  const ArrayInfo a = readArrayInfo(path, false);
  const json attrs = readAttrs(path);
  const Grid g = gridOf(a, &attrs);
  if (box.empty() || !g.box().contains(box))
    throw Error(
        fmt::format("{}: region {} {} {} to {} {} {} is not a non-empty block of the "
                    "{}x{}x{} array",
                    path, box.lo[0], box.lo[1], box.lo[2], box.hi[0], box.hi[1], box.hi[2],
                    g.dims[0], g.dims[1], g.dims[2]));
  const bool whole = box == g.box();
  Volume v(whole ? g : g.subGrid(box), a.dtype);
  readBlock(a, box, v);
  v.metadata() = metadataOf(attrs);
  if (!whole)
    v.metadata()[std::string(kRegionKey)] = fmt::format("{} {} {} {} {} {}", box.lo[0], box.lo[1],
                                                        box.lo[2], box.hi[0], box.hi[1], box.hi[2]);
  v.setStoredType(std::string(dtypeName(a.dtype)));
  return v;
}

std::array<std::int64_t, 3> readZarrDims(const std::string& path, bool zyx) {
  return readArrayInfo(path, zyx).dims;
}

Volume readZarrArrayOn(const std::string& path, bool zyx, const Grid& grid,
                       const std::map<std::string, std::string>& metadata) {
  const ArrayInfo a = readArrayInfo(path, zyx);
  if (a.dims != grid.dims)
    throw Error(fmt::format("{}: shape {}x{}x{} (x, y, z) does not match the expected {}x{}x{}",
                            path, a.dims[0], a.dims[1], a.dims[2], grid.dims[0], grid.dims[1],
                            grid.dims[2]));
  Volume v(grid, a.dtype);
  readBlock(a, grid.box(), v);
  v.metadata() = metadata;
  v.setStoredType(std::string(dtypeName(a.dtype)));
  return v;
}

Volume readZarr(const std::string& path) {
  const ArrayInfo a = readArrayInfo(path, false);
  return readZarrRegion(path, IndexBox{{0, 0, 0}, a.dims});
}

std::vector<std::uint8_t> encodeZarrChunk(std::vector<std::uint8_t> raw, std::size_t elementSize,
                                          const ZarrWriteOptions& options,
                                          const std::string& path) {
  if (std::endian::native == std::endian::big)
    swapSampleBytes(raw.data(), raw.size() / elementSize, elementSize);
  return encodeChunk(raw, elementSize, options, path);
}

std::uint32_t zarrChunkCrc32(const std::vector<std::uint8_t>& bytes) {
  return std::uint32_t(crc32(0L, bytes.data(), uInt(bytes.size())));
}

}  // namespace vs
