// OpenVDB input and output (io/vdb.h), the OpenVDB side of libvolsample_vdb.so
// (vdb_module_api.h). With vdb_precheck.cpp, the only files that include OpenVDB.
//
// Writing, dense (writeVdb) or slab by slab (VdbFileSink), goes through one
// Builder, so both give the same tree:
//   1. cut each slab into the 8^3 blocks of OpenVDB's leaf layer (index
//      coordinates relative to the written box's first voxel);
//   2. classify every block in parallel: all zero -> nothing, all full (and
//      wholly inside) -> an active leaf-level tile of value 1, else a leaf whose
//      non-zero voxels are active and hold D;
//   3. insert the tiles and leaves from the calling thread (a tree is not
//      thread-safe for insertion); a leaf that an earlier slab already started
//      is merged into;
//   4. at the end prune (constant blocks become tiles), attach the metadata and
//      write under a temporary name, renamed when complete (io/atomic_file.h).
#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "../vdb_module_api.h"
#include "vdb_precheck.h"
#include "volsample/core/error.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/volume_formats.h"
#include "volsample/voxelize/provenance.h"

namespace vs::vdb_module {

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;
constexpr int kLeaf = int(LeafT::DIM);  // 8
static_assert(kLeaf == 8, "volsample's VDB layout assumes 8^3 leaves");

constexpr std::string_view kGridName = "density";
constexpr std::string_view kDTypeKey = kStoredDTypeKey;  // provenance.h
constexpr std::string_view kDimsKey = kStoredDimsKey;

[[noreturn]] void fail(const std::string& path, std::string_view message) {
  throw Error(fmt::format("{}: {}", path, message));
}

void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// Metadata names OpenVDB gives meaning to; a Volume key among them would
// change the grid (or be overwritten when the file is written).
bool reservedByOpenVdb(std::string_view key) {
  using openvdb::GridBase;
  for (const char* k :
       {GridBase::META_GRID_CLASS, GridBase::META_GRID_CREATOR, GridBase::META_GRID_NAME,
        GridBase::META_SAVE_HALF_FLOAT, GridBase::META_IS_LOCAL_SPACE, GridBase::META_VECTOR_TYPE,
        GridBase::META_FILE_BBOX_MIN, GridBase::META_FILE_BBOX_MAX, GridBase::META_FILE_COMPRESSION,
        GridBase::META_FILE_MEM_BYTES, GridBase::META_FILE_VOXEL_COUNT,
        GridBase::META_FILE_DELAYED_LOAD})
    if (key == k) return true;
  return false;
}

void checkMetadataKey(const std::string& path, const std::string& key) {
  if (key.empty()) fail(path, "empty metadata key");
  if (reservedByOpenVdb(key))
    fail(path, fmt::format("metadata key '{}' is reserved by OpenVDB", key));
}

// world = affine · [i, j, k, 1] as OpenVDB's transform: a (uniform)
// ScaleTranslate map when the grid is axis-aligned, an affine map otherwise.
openvdb::math::Transform::Ptr transformOf(const Grid& grid) {
  const glm::dmat4 m = grid.worldFromIndexMatrix();
  bool diagonal = true;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (r != c && m[c][r] != 0) diagonal = false;
  const openvdb::Vec3d translate(m[3][0], m[3][1], m[3][2]);
  if (diagonal) {
    // Scale first, then translate: Transform's constructor "simplifies" a
    // ScaleTranslate map through its affine matrix and gets the scale back as
    // (origin + s) - origin, which rounds; postTranslate keeps both exact.
    const openvdb::Vec3d scale(m[0][0], m[1][1], m[2][2]);
    openvdb::math::MapBase::Ptr map;
    if (scale[0] == scale[1] && scale[1] == scale[2])
      map = std::make_shared<openvdb::math::UniformScaleMap>(scale[0]);
    else
      map = std::make_shared<openvdb::math::ScaleMap>(scale);
    auto transform = std::make_shared<openvdb::math::Transform>(map);
    transform->postTranslate(translate);
    return transform;
  }
  // OpenVDB multiplies row vectors (world = [i j k 1] · M): M[r][c] is glm's m[r][c].
  openvdb::Mat4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[r][c];
  return openvdb::math::Transform::createLinearTransform(M);
}

// The density D of a stored sample (volume.h's value mapping, inverted).
template <class T>
float densityOf(T v) {
  if constexpr (std::is_same_v<T, float>)
    return v;
  else
    return float(double(v) / double(std::numeric_limits<T>::max()));
}

// densityOf for every sample, from a table where the type has few values.
template <class T>
struct DensityTable {
  float operator()(T v) const { return densityOf(v); }
};
template <>
struct DensityTable<std::uint8_t> {
  DensityTable() {
    for (int i = 0; i < 256; ++i) table[i] = densityOf(std::uint8_t(i));
  }
  float operator()(std::uint8_t v) const { return table[v]; }
  float table[256];
};

// A stored sample from D: quantized for integer dtypes (exact on a file
// volsample wrote), the value itself for float32 (raw values of scans stay).
template <class T>
T storedOf(float d) {
  if constexpr (std::is_same_v<T, float>)
    return d;
  else
    return quantizeAs<T>(d);
}

}  // namespace

// ==================================================================== write

namespace {

// Eight bytes of samples of full density (T = uint8, uint16 or float).
template <class T>
std::uint64_t fullWordOf() {
  std::uint64_t w = 0;
  const T one = fullDensityAs<T>();
  for (std::size_t i = 0; i < sizeof w / sizeof(T); ++i)
    std::memcpy(reinterpret_cast<std::uint8_t*>(&w) + i * sizeof(T), &one, sizeof(T));
  return w;
}

std::uint32_t compressionFlags(VdbCompression c) {
  using namespace openvdb::io;
  switch (c) {
    case VdbCompression::Fast:
      return COMPRESS_ACTIVE_MASK;
    case VdbCompression::Default:
      break;
  }
  // What io::File writes unless told otherwise (Blosc LZ4 with Debian's build).
  return openvdb::io::Archive::DEFAULT_COMPRESSION_FLAGS;
}

// The grid's tree: FloatTree, whose buffers are written with the same bytes
// in parallel. OpenVDB's Tree::writeBuffers walks the tree depth first and
// writes each leaf's mask and Blosc-compressed values, one leaf after another
// on one thread. Here batches of leaves are written each into its own buffer
// in parallel (the stream's compression and background, all that the leaf
// writer reads from it, copied over; OpenVDB's Blosc calls take their own
// context), then appended in the same depth-first order (the leaf
// iterator's), so the file is OpenVDB's own byte for byte (checked against
// OpenVDB's writer: identical but for the header's random UUID). bunny00 at
// --res 2048: the file write 1.92 -> 1.52 s. Written by hand because OpenVDB
// has no parallel writer.
class ParallelWriteTree final : public FloatTree {
 public:
  using FloatTree::FloatTree;

  void writeBuffers(std::ostream& os, bool saveFloatAsHalf) const override {
    std::vector<const LeafT*> leaves;
    leaves.reserve(leafCount());
    for (auto it = cbeginLeaf(); it; ++it) leaves.push_back(it.getLeaf());
    const std::uint32_t compression = openvdb::io::getDataCompression(os);
    const void* background = openvdb::io::getGridBackgroundValuePtr(os);
    constexpr std::size_t kBatch = std::size_t(1) << 14;  // bounds the buffered bytes
    std::vector<std::string> bytes;
    for (std::size_t first = 0; first < leaves.size(); first += kBatch) {
      const std::size_t n = std::min(kBatch, leaves.size() - first);
      bytes.assign(n, std::string());
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          std::ostringstream leafOut;
                          openvdb::io::setDataCompression(leafOut, compression);
                          openvdb::io::setGridBackgroundValuePtr(leafOut, background);
                          for (std::size_t i = r.begin(); i != r.end(); ++i) {
                            leafOut.str(std::string());
                            leaves[first + i]->writeBuffers(leafOut, saveFloatAsHalf);
                            bytes[i] = leafOut.str();
                          }
                        });
      for (const std::string& b : bytes) os.write(b.data(), std::streamsize(b.size()));
    }
  }
};

}  // namespace

class Builder {
 public:
  // `box`: the voxels written, in the indices of the slabs the caller passes;
  // VDB index (0, 0, 0) is box.lo. `boxGrid`: the grid of those voxels.
  Builder(const Grid& boxGrid, const IndexBox& box, DType dtype, const std::string& path)
      : box_(box), dims_(boxGrid.dims), dtype_(dtype), path_(path) {
    for (int a = 0; a < 3; ++a)
      if (box.size(a) <= 0 || box.size(a) > std::numeric_limits<std::int32_t>::max() - kLeaf)
        fail(path, fmt::format("cannot write a {}x{}x{} volume as OpenVDB (index coordinates are "
                               "32-bit)",
                               box.size(0), box.size(1), box.size(2)));
    if (!allFinite(boxGrid.origin) || !allFinite(boxGrid.spacing) || boxGrid.spacing.x <= 0 ||
        boxGrid.spacing.y <= 0 || boxGrid.spacing.z <= 0)
      fail(path, "grid origin and spacing must be finite, spacing > 0");
    initOpenVdb();
    grid_ = FloatGrid::create(std::make_shared<ParallelWriteTree>(0.0f));
    grid_->setTransform(transformOf(boxGrid));
  }

  /// Adds the samples of `slab` (a box of the caller's indices with box_'s x
  /// and y range; i fastest, the box's own dims).
  void add(const IndexBox& slab, const std::uint8_t* data) {
    switch (dtype_) {
      case DType::UInt8:
        return addTyped(slab, data);
      case DType::UInt16:
        return addTyped(slab, reinterpret_cast<const std::uint16_t*>(data));
      case DType::Float32:
        return addTyped(slab, reinterpret_cast<const float*>(data));
    }
  }

  void write(const std::map<std::string, std::string>& metadata, VdbCompression compression) {
    // 4. Prune, then the metadata, then the file.
    grid_->tree().prune();
    grid_->setName(std::string(kGridName));
    grid_->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid_->setCreator("volsample");
    for (const auto& [key, value] : metadata) {
      if (key == kDTypeKey || key == kDimsKey) continue;  // written below, from the volume
      checkMetadataKey(path_, key);
      grid_->insertMeta(key, openvdb::StringMetadata(value));
    }
    grid_->insertMeta(std::string(kDTypeKey),
                      openvdb::StringMetadata(std::string(dtypeName(dtype_))));
    grid_->insertMeta(std::string(kDimsKey), openvdb::StringMetadata(fmt::format(
                                                 "{} {} {}", dims_[0], dims_[1], dims_[2])));
    // AtomicFile makes the temporary next to the target and renames it on
    // commit (fsync covers the data OpenVDB wrote through its own stream: same
    // file); its destructor removes the temporary if anything throws.
    AtomicFile out(path_);
    try {
      openvdb::io::File file(out.tempPath());
      // No value statistics in the file's metadata: a pass over every value
      // (interior tiles included) that no reader needs.
      file.setGridStatsMetadataEnabled(false);
      file.setCompression(compressionFlags(compression));
      file.write(openvdb::GridCPtrVec{grid_});
      file.close();
    } catch (const std::exception& e) {
      fail(path_, fmt::format("cannot write OpenVDB file: {}", e.what()));
    }
    out.commit();
  }

 private:
  struct Block {
    enum class Kind { Empty, Full, Leaf } kind = Kind::Empty;
    Coord origin;
    std::unique_ptr<LeafT> leaf;
  };

  template <class T>
  void addTyped(const IndexBox& slab, const T* data) {
    if (slab.lo[0] != box_.lo[0] || slab.hi[0] != box_.hi[0] || slab.lo[1] != box_.lo[1] ||
        slab.hi[1] != box_.hi[1] || !box_.contains(slab))
      fail(path_, "internal error: a slab must span the region's x and y range");
    if (slab.empty()) return;
    // 1. The slab in VDB coordinates and the 8^3 blocks that meet it.
    std::array<std::int64_t, 3> lo{}, hi{}, first{}, count{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = slab.lo[a] - box_.lo[a];
      hi[a] = slab.hi[a] - box_.lo[a];
      first[a] = lo[a] / kLeaf * kLeaf;
      count[a] = (hi[a] - first[a] + kLeaf - 1) / kLeaf;
    }
    const std::int64_t nx = slab.size(0), ny = slab.size(1);
    auto sample = [&](std::int64_t x, std::int64_t y, std::int64_t z) -> const T& {
      return data[std::size_t((x - lo[0]) + nx * ((y - lo[1]) + ny * (z - lo[2])))];
    };
    blocks_.resize(std::size_t(count[0] * count[1] * count[2]));

    // The voxels [b0, b1) of block b and whether it is whole (not clipped).
    auto extent = [&](std::size_t b, std::array<std::int64_t, 3>& b0,
                      std::array<std::int64_t, 3>& b1) {
      const std::int64_t bi = std::int64_t(b) % count[0];
      const std::int64_t bj = (std::int64_t(b) / count[0]) % count[1];
      const std::int64_t bk = std::int64_t(b) / (count[0] * count[1]);
      const std::array<std::int64_t, 3> o{first[0] + kLeaf * bi, first[1] + kLeaf * bj,
                                          first[2] + kLeaf * bk};
      bool whole = true;
      for (int a = 0; a < 3; ++a) {
        b0[a] = std::max(o[a], lo[a]);
        b1[a] = std::min(o[a] + kLeaf, hi[a]);
        whole = whole && b0[a] == o[a] && b1[a] == o[a] + kLeaf;
      }
      blocks_[b].origin = Coord(int(o[0]), int(o[1]), int(o[2]));
      return whole;
    };

    // 2. Classify every block as empty, full or a leaf, a row of blocks (one
    // bj, bk) per task, reading the slab's voxel rows in memory order: most
    // blocks are all empty or all full, and whole rows of 8 samples are
    // compared as 64-bit words (8 * sizeof(T) bytes).
    const std::int64_t blockRows = count[1] * count[2];
    tbb::parallel_for(std::int64_t(0), blockRows, [&](std::int64_t r) {
      const std::size_t b0i = std::size_t(r * count[0]);
      std::array<std::int64_t, 3> c0{}, c1{};
      const auto n0 = static_cast<std::size_t>(count[0]);
      std::vector<unsigned char> any(n0, 0), full(n0, 1);
      for (std::int64_t bi = 0; bi < count[0]; ++bi) full[bi] = extent(b0i + bi, c0, c1);
      extent(b0i, c0, c1);  // the row's y and z range
      const std::uint64_t fullWord = fullWordOf<T>();
      constexpr std::size_t kWords = kLeaf * sizeof(T) / sizeof(std::uint64_t);
      // Blocks [wLo, wHi) span 8 voxels in x; the first and last may be clipped.
      const std::int64_t wLo = lo[0] == first[0] ? 0 : 1;
      const std::int64_t wHi = std::max(wLo, (hi[0] - first[0]) / kLeaf);
      auto partial = [&](std::int64_t bi, const T* row) {
        const std::int64_t x0 = std::max(first[0] + kLeaf * bi, lo[0]);
        const std::int64_t x1 = std::min(first[0] + kLeaf * (bi + 1), hi[0]);
        for (std::int64_t x = x0; x < x1; ++x) {
          any[bi] |= row[x - lo[0]] != T(0);
          full[bi] &= row[x - lo[0]] == fullDensityAs<T>();
        }
      };
      for (std::int64_t z = c0[2]; z < c1[2]; ++z)
        for (std::int64_t y = c0[1]; y < c1[1]; ++y) {
          const T* row = &sample(lo[0], y, z);
          for (std::int64_t bi = 0; bi < wLo; ++bi) partial(bi, row);
          const std::uint8_t* p =
              reinterpret_cast<const std::uint8_t*>(row + (first[0] + kLeaf * wLo - lo[0]));
          for (std::int64_t bi = wLo; bi < wHi; ++bi, p += kLeaf * sizeof(T)) {
            unsigned char a = 0, f = 1;
            for (std::size_t w = 0; w < kWords; ++w) {
              std::uint64_t v;
              std::memcpy(&v, p + 8 * w, 8);
              a |= v != 0;
              f &= v == fullWord;
            }
            any[bi] |= a;
            full[bi] &= f;
          }
          for (std::int64_t bi = wHi; bi < count[0]; ++bi) partial(bi, row);
        }
      for (std::int64_t bi = 0; bi < count[0]; ++bi) {
        Block& block = blocks_[b0i + std::size_t(bi)];
        block.leaf.reset();
        block.kind = !any[bi]   ? Block::Kind::Empty
                     : full[bi] ? Block::Kind::Full
                                : Block::Kind::Leaf;
      }
    });

    // 2b. The leaves, a block per task: active where the sample is not 0.
    // Written through the leaf's buffer and mask (setValueOn checks for an
    // out-of-core buffer at every voxel), with uint8's densities from a table
    // of the same values.
    const DensityTable<T> density;
    tbb::parallel_for(std::size_t(0), blocks_.size(), [&](std::size_t b) {
      Block& block = blocks_[b];
      if (block.kind != Block::Kind::Leaf) return;
      std::array<std::int64_t, 3> b0{}, b1{};
      extent(b, b0, b1);
      block.leaf = std::make_unique<LeafT>(block.origin, 0.0f, false);
      float* const values = block.leaf->buffer().data();
      LeafT::NodeMaskType& active = block.leaf->getValueMask();
      for (std::int64_t z = b0[2]; z < b1[2]; ++z)
        for (std::int64_t y = b0[1]; y < b1[1]; ++y) {
          const T* row = &sample(lo[0], y, z);  // row[x - lo[0]]: voxel (x, y, z)
          for (std::int64_t x = b0[0]; x < b1[0]; ++x)
            if (const T v = row[x - lo[0]]; v != T(0)) {
              const openvdb::Index at = LeafT::coordToOffset(Coord(int(x), int(y), int(z)));
              values[at] = density(v);
              active.setOn(at);
            }
        }
    });

    // 3. Into the tree, from this thread.
    FloatTree& tree = grid_->tree();
    for (Block& block : blocks_) {
      if (block.kind == Block::Kind::Full) {
        tree.addTile(/*level=*/1, block.origin, 1.0f, /*active=*/true);
      } else if (block.kind == Block::Kind::Leaf) {
        if (LeafT* existing = tree.probeLeaf(block.origin)) {
          // Slabs not on leaf boundaries: an earlier slab began this block.
          for (auto it = block.leaf->cbeginValueOn(); it; ++it) existing->setValueOn(it.pos(), *it);
        } else {
          tree.addLeaf(block.leaf.release());
        }
      }
    }
  }

  IndexBox box_;
  std::array<std::int64_t, 3> dims_;
  DType dtype_;
  std::string path_;
  FloatGrid::Ptr grid_;
  std::vector<Block> blocks_;  // reused slab to slab
};

void writeVdb(const Volume& volume, const std::string& path, VdbCompression compression) {
  const Grid& g = volume.grid();
  if (g.voxelCount() <= 0) fail(path, "cannot write an empty volume");
  if (volume.byteSize() != std::size_t(g.voxelCount()) * dtypeSize(volume.dtype()))
    fail(path, "volume data size does not match its grid");
  Builder builder(g, g.box(), volume.dtype(), path);
  // The volume itself, a leaf layer at a time: z-slabs are contiguous.
  const std::size_t plane = std::size_t(g.dims[0] * g.dims[1]) * dtypeSize(volume.dtype());
  for (std::int64_t z = 0; z < g.dims[2]; z += kLeaf) {
    IndexBox slab = g.box();
    slab.lo[2] = z;
    slab.hi[2] = std::min(g.dims[2], z + kLeaf);
    builder.add(slab, volume.data() + std::size_t(z) * plane);
  }
  builder.write(volume.metadata(), compression);
}

namespace {

// VdbFileSink's implementation (io/vdb.h): the core's VdbFileSink forwards to it.
class OpenVdbSink final : public VoxelSink {
 public:
  OpenVdbSink(std::string path, VdbCompression compression)
      : path_(std::move(path)), compression_(compression) {}

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    region_ = region;
    // Bad keys fail here, before any voxel is computed.
    for (const auto& entry : metadata) checkMetadataKey(path_, entry.first);
    metadata_ = metadata;
    dtype_ = dtype;
    builder_ = std::make_unique<Builder>(grid.subGrid(region), region, dtype, path_);
  }
  std::int64_t slabDepth() const override { return kLeaf; }

  SlabView acquire(const IndexBox& box) override {
    if (!builder_) fail(path_, "internal error: VdbFileSink::acquire before begin");
    if (!region_.contains(box)) fail(path_, "internal error: a slab outside the region");
    // One reused buffer: its capacity is the deepest slab, 8 planes of the region.
    slab_.assign(std::size_t(box.voxelCount()) * dtypeSize(dtype_), 0);
    return {box, dtype_, slab_.data()};
  }

  void commit(const SlabView& slab) override {
    if (!builder_) fail(path_, "internal error: VdbFileSink::commit before begin");
    builder_->add(slab.box, slab.data);
  }

  void finish() override {
    if (!builder_) fail(path_, "internal error: VdbFileSink::finish before begin");
    builder_->write(metadata_, compression_);
    builder_.reset();
    slab_ = {};
  }

 private:
  std::string path_;
  VdbCompression compression_;
  IndexBox region_;
  DType dtype_ = DType::UInt8;
  std::vector<std::uint8_t> slab_;  // the reused slab buffer
  std::map<std::string, std::string> metadata_;
  std::unique_ptr<Builder> builder_;
};

}  // namespace

// ==================================================================== read

namespace {

// "nx ny nz", each in 1 .. 2^31 - 1.
std::optional<std::array<std::int64_t, 3>> parseDims(std::string_view s) {
  std::array<std::int64_t, 3> d{};
  for (int a = 0; a < 3; ++a) {
    while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), d[a]);
    if (ec != std::errc() || d[a] < 1 || d[a] > std::numeric_limits<std::int32_t>::max())
      return std::nullopt;
    s.remove_prefix(std::size_t(end - s.data()));
  }
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  if (!s.empty()) return std::nullopt;
  return d;
}

template <class T>
void fillDense(const FloatTree& tree, const Coord& start, Volume& volume) {
  const auto& dims = volume.grid().dims;
  T* dst = volume.as<T>();
  auto inside = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
  };
  // Leaves in parallel (each writes its own voxels), then the tiles.
  std::vector<const LeafT*> leaves;
  tree.getNodes(leaves);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size()), [&](const auto& range) {
    for (std::size_t l = range.begin(); l != range.end(); ++l)
      for (auto it = leaves[l]->cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord() - start;
        if (inside(c.x(), c.y(), c.z()))
          dst[volume.grid().linear(c.x(), c.y(), c.z())] = storedOf<T>(*it);
      }
  });
  auto tile = tree.cbeginValueOn();
  tile.setMaxDepth(tile.getLeafDepth() - 1);  // tiles only, not leaf voxels
  for (; tile; ++tile) {
    openvdb::CoordBBox bb;
    tile.getBoundingBox(bb);
    const T v = storedOf<T>(*tile);
    std::array<std::int64_t, 3> a{}, b{};
    for (int ax = 0; ax < 3; ++ax) {
      a[ax] = std::max<std::int64_t>(0, std::int64_t(bb.min()[ax]) - start[ax]);
      b[ax] = std::min<std::int64_t>(dims[ax], std::int64_t(bb.max()[ax]) - start[ax] + 1);
    }
    if (a[0] >= b[0]) continue;
    for (std::int64_t k = a[2]; k < b[2]; ++k)
      for (std::int64_t j = a[1]; j < b[1]; ++j) {
        T* row = dst + volume.grid().linear(0, j, k);
        std::fill(row + a[0], row + b[0], v);
      }
  }
}

// The volume's grid: voxel (0, 0, 0) at index coordinate `start` of a linear
// transform with orthogonal axes (rotated or mirrored grids keep their
// directions).
Grid gridOf(const std::string& path, const openvdb::math::Transform& tr,
            const std::array<std::int64_t, 3>& dims, const Coord& start) {
  if (!tr.isLinear()) fail(path, "non-linear (frustum) transform: not supported");
  const openvdb::Mat4d M = tr.baseMap()->getAffineMap()->getMat4();
  bool diagonal = true;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if ((r == c && !(M(r, c) > 0)) ||
          (r != c && std::abs(M(r, c)) > 1e-9 * std::max(std::abs(M(r, r)), std::abs(M(c, c)))))
        diagonal = false;
  Grid g;
  g.dims = dims;
  if (diagonal) {
    // A ScaleTranslate map's own fields where it has them: voxelSize() and the
    // affine matrix go through inverses that round (0.3 -> 0.30000000000000004).
    openvdb::Vec3d scale(M(0, 0), M(1, 1), M(2, 2)), translate(M(3, 0), M(3, 1), M(3, 2));
    if (const auto st = tr.constMap<openvdb::math::ScaleTranslateMap>()) {
      scale = st->getScale();
      translate = st->getTranslation();
    } else if (const auto ust = tr.constMap<openvdb::math::UniformScaleTranslateMap>()) {
      scale = ust->getScale();
      translate = ust->getTranslation();
    }
    for (int a = 0; a < 3; ++a) {
      g.spacing[a] = scale[a];
      g.origin[a] = translate[a] + scale[a] * double(start[a]);
    }
  } else {
    // Row vectors in OpenVDB (world = [i j k 1] · M): glm's m[c][r] is M(c, r).
    glm::dmat4 m(1.0);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) m[c][r] = M(c, r);
    m[3] = m * glm::dvec4(start.x(), start.y(), start.z(), 1.0);  // voxel (0, 0, 0) is `start`
    if (const std::string why = gridFromMatrix(dims, m, g); !why.empty())
      fail(path, fmt::format("transform not supported: {}", why));
  }
  return g;
}

}  // namespace

namespace {

Volume readVdbVolume(const std::string& path) {
  initOpenVdb();
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  if (!S_ISREG(info.st_mode)) fail(path, "not a regular file");

  // The grid: "density", else the first FloatGrid. OpenVDB reads it only after the file has
  // passed volsample's own walk of its structure (io/vdb_precheck.h): OpenVDB's reader trusts
  // the sizes in the file (docs/RELIABILITY.md, V1-V3), and that walk also notices a file cut
  // short, which io::File would not (it hands back the missing voxels as zeros).
  const VdbPrecheck check = precheckVdbFile(path);
  if (!check.foundFloatGrid)
    fail(path, fmt::format("no FloatGrid in the file (grids: {})",
                           check.listing.empty() ? "none" : check.listing));
  FloatGrid::Ptr grid;
  try {
    if (check.hasGridOffsets) {
      // io::File seeks to the one grid, so the others are never read.
      openvdb::io::File file(path);
      file.open(/*delayLoad=*/false);
      grid = openvdb::gridPtrCast<FloatGrid>(file.readGrid(check.gridName));
      file.close();
    } else {
      // Written by io::Stream (no offsets): every grid is read, and every grid was checked.
      std::ifstream is(path, std::ios::binary);
      if (!is) fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
      is.exceptions(std::ios::failbit | std::ios::badbit);
      openvdb::io::Stream stream(is, /*delayLoad=*/false);
      const openvdb::GridPtrVecPtr grids = stream.getGrids();
      if (grids && check.gridIndex < grids->size())
        grid = openvdb::gridPtrCast<FloatGrid>((*grids)[check.gridIndex]);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, fmt::format("corrupt or truncated OpenVDB file ({})", e.what()));
  }
  if (!grid) fail(path, "corrupt OpenVDB file (the grid could not be read)");

  // Dims and dtype: volsample's own metadata, else the active bounding box.
  DType dtype = DType::Float32;
  Coord start(0, 0, 0);
  std::array<std::int64_t, 3> dims{};
  std::map<std::string, std::string> metadata;
  std::optional<std::array<std::int64_t, 3>> metaDims;
  for (auto it = grid->beginMeta(); it != grid->endMeta(); ++it) {
    const std::string& key = it->first;
    if (reservedByOpenVdb(key)) continue;
    const std::string value = it->second->str();
    if (key == kDTypeKey) {
      try {
        dtype = parseDType(value);
      } catch (const Error&) {
        fail(path, fmt::format("{} '{}' is not uint8, uint16 or float32", kDTypeKey, value));
      }
    } else if (key == kDimsKey) {
      metaDims = parseDims(value);
      if (!metaDims)
        fail(path, fmt::format("{} '{}' is not three positive sizes", kDimsKey, value));
    } else {
      metadata[key] = value;
    }
  }
  if (metaDims) {
    dims = *metaDims;
  } else {
    const openvdb::CoordBBox bb = grid->evalActiveVoxelBoundingBox();
    if (bb.empty())
      fail(path,
           fmt::format("grid '{}' has no active voxels (and no {})", grid->getName(), kDimsKey));
    start = bb.min();
    for (int a = 0; a < 3; ++a) dims[a] = std::int64_t(bb.max()[a]) - bb.min()[a] + 1;
  }
  const double voxels = double(dims[0]) * double(dims[1]) * double(dims[2]);
  if (voxels * double(dtypeSize(dtype)) > 9e18)
    fail(path, fmt::format("a {}x{}x{} volume is absurdly large", dims[0], dims[1], dims[2]));
  checkAllocation(
      std::uint64_t(dims[0] * dims[1] * dims[2]) * dtypeSize(dtype),
      fmt::format("{}: a {}x{}x{} {} volume", path, dims[0], dims[1], dims[2], dtypeName(dtype)));

  const Grid g = gridOf(path, grid->transform(), dims, start);
  Volume volume(g, dtype);
  switch (dtype) {
    case DType::UInt8:
      fillDense<std::uint8_t>(grid->tree(), start, volume);
      break;
    case DType::UInt16:
      fillDense<std::uint16_t>(grid->tree(), start, volume);
      break;
    case DType::Float32:
      fillDense<float>(grid->tree(), start, volume);
      break;
  }
  volume.metadata() = std::move(metadata);
  return volume;
}

}  // namespace

Volume readVdb(const std::string& path) {
  try {
    return readVdbVolume(path);
  } catch (const Error&) {
    throw;
  } catch (const openvdb::Exception& e) {
    // The grid OpenVDB read can still be unusable: a singular transform, say (fuzzing, V5).
    fail(path, fmt::format("unusable OpenVDB grid ({})", e.what()));
  }
}

Grid readVdbGrid(const std::string& path) {
  initOpenVdb();
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  // The same structural check as readVdb: OpenVDB's metadata reader trusts sizes too.
  if (!precheckVdbFile(path).foundFloatGrid) fail(path, "no FloatGrid in the file");
  // The grids' metadata and transforms only: no tree is read.
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    file.open(/*delayLoad=*/false);
    grids = file.readAllGridMetadata();
    file.close();
  } catch (const std::exception& e) {
    fail(path, fmt::format("corrupt or truncated OpenVDB file ({})", e.what()));
  }
  openvdb::GridBase::Ptr grid;
  for (const openvdb::GridBase::Ptr& g : *grids) {
    if (!g->isType<FloatGrid>()) continue;
    if (!grid || g->getName() == kGridName) grid = g;
    if (grid->getName() == kGridName) break;
  }
  if (!grid) fail(path, "no FloatGrid in the file");
  // Dims: volsample's own metadata, else the file's record of the active box.
  std::optional<std::array<std::int64_t, 3>> dims;
  if (const auto m = grid->getMetadata<openvdb::StringMetadata>(std::string(kDimsKey))) {
    dims = parseDims(m->value());
    if (!dims) fail(path, fmt::format("{} '{}' is not three positive sizes", kDimsKey, m->value()));
    return gridOf(path, grid->transform(), *dims, Coord(0, 0, 0));
  }
  const auto lo = grid->getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MIN);
  const auto hi = grid->getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MAX);
  if (!lo || !hi || hi->value().x() < lo->value().x())
    fail(path,
         fmt::format("grid '{}' records no bounding box (and no {})", grid->getName(), kDimsKey));
  const Coord start(lo->value());
  std::array<std::int64_t, 3> n{};
  for (int a = 0; a < 3; ++a) n[a] = std::int64_t(hi->value()[a]) - lo->value()[a] + 1;
  return gridOf(path, grid->transform(), n, start);
}

// ==================================================================== entry

namespace {

std::unique_ptr<VoxelSink> makeSink(const std::string& path, VdbCompression compression) {
  return std::make_unique<OpenVdbSink>(path, compression);
}

const Api kApi = {kAbiVersion, sizeof(Volume), sizeof(Grid), readVdb,
                  readVdbGrid, writeVdb,       makeSink,     setMemoryLimit};

}  // namespace

}  // namespace vs::vdb_module

extern "C" __attribute__((visibility("default"))) const vs::vdb_module::Api* VOLSAMPLE_VDB_ENTRY() {
  return &vs::vdb_module::kApi;
}
