// The structural check of io/vdb_precheck.h.
//
// Why by hand: OpenVDB 10's reader trusts the sizes in a file. io::bloscFromStream allocates
// whatever a chunk's size field claims (V2: 64 GiB) and hands blosc a buffer shorter than the
// blosc header inside it says (V3: a heap overflow); DelayedLoadMetadata and string metadata
// resize to counts read from the file; RootNode leaks a child when the stream ends inside it (V1).
// OpenVDB has no option that bounds this, and no other library reads .vdb. So this file walks
// the same bytes first, with the reader's own rules (cited per function from OpenVDB 10's headers
// and sources), and rejects what would make it misbehave. It reads through a read-only mapping:
// one pass, no copies, no system call per field.
//
// What it accepts, OpenVDB then reads unchanged: the walk is an admission test, not a second
// reader. It follows file format versions 222-224 (OpenVDB 3.0 onwards: per-grid compression,
// node-mask compression, blosc) and FloatGrids with the standard 5-4-3 tree, as full or half
// floats.
#include "vdb_precheck.h"

#include <blosc.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <openvdb/Metadata.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/version.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "volsample/core/error.h"

namespace vs {

namespace {

constexpr std::int64_t kVdbMagic = 0x56444220;  // "VDB " (openvdb/version.h, OPENVDB_MAGIC)
constexpr std::uint32_t kOldestVersion = openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION;
constexpr std::uint32_t kNewestVersion = openvdb::OPENVDB_FILE_VERSION;
constexpr std::string_view kFloatTree = "Tree_float_5_4_3";
constexpr std::string_view kHalfSuffix = "_HalfFloat";  // GridDescriptor: saved as half floats
constexpr std::string_view kHalfFloatKey =
    "is_saved_as_half_float";              // GridBase::META_SAVE_HALF_FLOAT
constexpr std::size_t kMaxName = 1 << 16;  // grid, type and metadata names
constexpr std::string_view kPreferredGrid = "density";
constexpr std::size_t kBloscPad = 128;  // BLOSC_PAD_BYTES of OpenVDB's points/StreamCompression.cc

// The read-only mapping of the file, read front to back with every length checked first.
class Bytes {
 public:
  explicit Bytes(const std::string& path) : path_(path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
    struct stat info {};
    if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
      ::close(fd);
      throw Error(fmt::format("{}: not a regular file", path));
    }
    size_ = std::uint64_t(info.st_size);
    if (size_ > 0) {
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (p == MAP_FAILED) {
        const int err = errno;
        ::close(fd);
        throw Error(fmt::format("{}: cannot map: {}", path, std::strerror(err)));
      }
      data_ = static_cast<const unsigned char*>(p);
    }
    ::close(fd);
  }
  ~Bytes() {
    if (data_) ::munmap(const_cast<unsigned char*>(data_), size_);
  }
  Bytes(const Bytes&) = delete;
  Bytes& operator=(const Bytes&) = delete;

  std::uint64_t pos() const { return pos_; }
  std::uint64_t size() const { return size_; }
  std::uint64_t left() const { return size_ - pos_; }

  [[noreturn]] void fail(std::string_view what) const { failAt(pos_, what); }
  // A well-formed file that asks for what volsample does not read.
  [[noreturn]] void refuse(std::string_view what) const {
    throw Error(fmt::format("{}: {}", path_, what));
  }
  [[noreturn]] void failAt(std::uint64_t at, std::string_view what) const {
    throw Error(
        fmt::format("{}: corrupt or truncated OpenVDB file: {} (at byte {})", path_, what, at));
  }

  void need(std::uint64_t n, std::string_view what) const {
    if (n > left())
      fail(fmt::format("{} needs {} bytes, {} are left in the file", what, n, left()));
  }
  const unsigned char* take(std::uint64_t n, std::string_view what) {
    need(n, what);
    const unsigned char* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  void skip(std::uint64_t n, std::string_view what) { (void)take(n, what); }
  template <class T>
  T read(std::string_view what) {
    T value;
    std::memcpy(&value, take(sizeof(T), what), sizeof(T));  // the file is little-endian, as we are
    return value;
  }
  // openvdb::readString: a uint32 length, then the bytes.
  std::string readString(std::string_view what) {
    const auto n = read<std::uint32_t>(what);
    if (n > kMaxName) fail(fmt::format("{} of {} bytes (at most {})", what, n, kMaxName));
    const unsigned char* p = take(n, what);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  void seek(std::uint64_t at, std::string_view what) {
    if (at > size_) fail(fmt::format("{} {} lies beyond the file's {} bytes", what, at, size_));
    pos_ = at;
  }

 private:
  std::string path_;
  const unsigned char* data_{};
  std::uint64_t size_{};
  std::uint64_t pos_{};
};

// One compressed chunk as io::readData writes it for `numBytes` of values: with blosc or zip an
// int64 size first (negative: stored as is), else the raw bytes (io/Compression.{h,cc}).
void checkChunk(Bytes& b, std::uint32_t compression, std::uint64_t numBytes,
                std::string_view what) {
  using namespace openvdb::io;
  if (!(compression & (COMPRESS_BLOSC | COMPRESS_ZIP))) {
    b.skip(numBytes, what);
    return;
  }
  const std::uint64_t at = b.pos();
  const auto stored = b.read<std::int64_t>(what);
  if (stored <= 0) {
    // OpenVDB 10 reads -stored bytes into a buffer of numBytes before it compares them (V3).
    if (stored == INT64_MIN || std::uint64_t(-stored) != numBytes)
      b.failAt(at, fmt::format("{}: an uncompressed chunk of {} bytes where {} are expected", what,
                               stored == INT64_MIN ? 0 : -stored, numBytes));
    b.skip(numBytes, what);
    return;
  }
  const auto n = std::uint64_t(stored);
  b.need(n, what);  // bloscFromStream and unzipFromStream allocate n before reading (V2)
  if (compression & COMPRESS_BLOSC) {
    // blosc_decompress_ctx trusts the sizes in the chunk's own 16-byte header, not n.
    if (n < BLOSC_MIN_HEADER_LENGTH)
      b.failAt(at, fmt::format("{}: a blosc chunk of {} bytes has no header", what, n));
    const unsigned char* header = b.take(n, what);
    std::size_t nbytes = 0, cbytes = 0, blocksize = 0;
    blosc_cbuffer_sizes(header, &nbytes, &cbytes, &blocksize);
    int flags = 0;
    std::size_t typesize = 0;
    blosc_cbuffer_metainfo(header, &typesize, &flags);
    if (blosc_cbuffer_validate(header, n, &nbytes) != 0 || cbytes != n || nbytes != numBytes ||
        ((flags & BLOSC_MEMCPYED) && n != numBytes + BLOSC_MAX_OVERHEAD) ||
        (nbytes > 0 && (blocksize == 0 || blocksize > nbytes)))
      b.failAt(at, fmt::format("{}: a blosc chunk of {} bytes whose header says {} compressed and "
                               "{} uncompressed bytes (block {}), where {} are expected",
                               what, n, cbytes, nbytes, blocksize, numBytes));
  } else {
    b.skip(n, what);  // zlib's uncompress is bounded by both sizes
  }
}

// io::readCompressedValues for a node of `count` float values, `active` of them on in its value
// mask (openvdb/io/Compression.h).
void checkValues(Bytes& b, std::uint32_t compression, bool half, std::uint32_t count,
                 std::uint32_t active, std::string_view what) {
  using namespace openvdb::io;
  const auto flag = b.read<std::int8_t>(what);
  if (flag == NO_MASK_AND_ONE_INACTIVE_VAL || flag == MASK_AND_ONE_INACTIVE_VAL ||
      flag == MASK_AND_TWO_INACTIVE_VALS)
    b.skip(sizeof(float) * (flag == MASK_AND_TWO_INACTIVE_VALS ? 2 : 1), what);
  if (flag == MASK_AND_NO_INACTIVE_VALS || flag == MASK_AND_ONE_INACTIVE_VAL ||
      flag == MASK_AND_TWO_INACTIVE_VALS)
    b.skip(count / 8, what);  // the selection mask
  const std::uint32_t stored =
      (compression & COMPRESS_ACTIVE_MASK) && flag != NO_MASK_AND_ALL_VALS ? active : count;
  if (half && stored == 0) return;  // HalfReader reads nothing for no values
  checkChunk(b, compression, std::uint64_t(stored) * (half ? 2 : 4), what);
}

// A NodeMask of 2^(3*log2dim) bits: its set bits, in the order OpenVDB visits children.
std::vector<std::uint32_t> readMask(Bytes& b, int log2dim, std::string_view what) {
  const std::uint64_t words = (std::uint64_t(1) << (3 * log2dim)) / 64;
  const unsigned char* p = b.take(words * 8, what);
  std::vector<std::uint32_t> on;
  for (std::uint64_t w = 0; w < words; ++w) {
    std::uint64_t word;
    std::memcpy(&word, p + 8 * w, 8);
    while (word) {
      on.push_back(std::uint32_t(w * 64 + std::countr_zero(word)));
      word &= word - 1;
    }
  }
  return on;
}

// MetaMap::readMeta: a count, then (name, type name, uint32 size, value) per entry. Returns
// whether the grid's values are half floats as the reader decides it: readMeta clears the map
// that GridDescriptor's "_HalfFloat" had set, and GridBase::saveFloatAsHalf() then reads the
// metadata "is_saved_as_half_float" (false when absent). A file whose descriptor and metadata
// disagree is read by the metadata; only a bool entry is accepted for it.
bool checkMetaMap(Bytes& b, std::string_view owner) {
  bool half = false;
  const auto count = b.read<std::uint32_t>("metadata count");
  if (std::uint64_t(count) * 12 > b.left())
    b.fail(fmt::format("{} claims {} metadata entries", owner, count));
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = b.readString("metadata name");
    const std::string type = b.readString("metadata type");
    const auto numBytes = b.read<std::uint32_t>("metadata size");
    const std::string what = fmt::format("{} metadata '{}' ({})", owner, name, type);
    b.need(numBytes, what);
    const std::uint64_t end = b.pos() + numBytes;
    if (type == openvdb::io::DelayedLoadMetadata::staticTypeName()) {
      // DelayedLoadMetadata::readValue: a leaf count, the per-leaf flags and (unless the size is
      // 0xffffffff) the per-leaf compressed sizes, each blosc-compressed when its size is > 0.
      if (numBytes == 0) continue;
      const auto leaves = b.read<std::uint32_t>(what);
      if (leaves > b.size() / 64)  // every leaf takes at least its 64-byte value mask
        b.fail(fmt::format("{} claims {} leaves", what, leaves));
      for (std::uint64_t elem : {std::uint64_t(1), std::uint64_t(8)}) {
        const auto bytes = b.read<std::uint32_t>(what);
        if (elem == 8 && bytes == UINT32_MAX) break;
        if (bytes == 0) {
          b.skip(std::uint64_t(leaves) * elem, what);
        } else {
          const std::uint64_t at = b.pos();
          if (bytes < BLOSC_MIN_HEADER_LENGTH) b.fail(fmt::format("{}: short blosc chunk", what));
          const unsigned char* chunk = b.take(bytes, what);
          std::size_t nbytes = 0, cbytes = 0, blocksize = 0;
          blosc_cbuffer_sizes(chunk, &nbytes, &cbytes, &blocksize);
          // compression::bloscCompress pads inputs under 48 bytes to kBloscPad, and
          // readValue's buffer has room for that (points/StreamCompression.cc).
          const std::uint64_t expected = leaves * elem;
          if (blosc_cbuffer_validate(chunk, bytes, &nbytes) != 0 || cbytes != bytes ||
              !(nbytes == expected || (nbytes == kBloscPad && expected < kBloscPad)))
            b.failAt(at, fmt::format("{}: a blosc chunk that does not hold {} bytes", what,
                                     leaves * elem));
        }
      }
      if (b.pos() > end) b.fail(fmt::format("{} is longer than its size {}", what, numBytes));
      b.seek(end, what);
    } else if (name == kHalfFloatKey) {
      if (type != "bool" || numBytes != 1)
        b.fail(fmt::format("{}: {} bytes of type '{}' where a bool is expected", what, numBytes,
                           type));
      half = b.read<std::uint8_t>(what) != 0;  // TypedMetadata<bool>::asBool
    } else if (type == "string" || !openvdb::Metadata::isRegisteredType(type)) {
      b.skip(numBytes, what);  // StringMetadata and UnknownMetadata read exactly numBytes
    } else {
      // TypedMetadata<T>::readValue reads sizeof(T), whatever the size field says.
      const openvdb::Index32 expected = openvdb::Metadata::createMetadata(type)->size();
      if (numBytes != expected)
        b.fail(fmt::format("{} has {} bytes where its type has {}", what, numBytes, expected));
      b.skip(numBytes, what);
    }
  }
  return half;
}

// Transform::read: a map type name, then that map's fields (openvdb/math/Maps.h, read()).
void checkTransform(Bytes& b, std::string_view owner) {
  const std::string type = b.readString("transform type");
  struct MapSize {
    std::string_view name;
    std::uint64_t bytes;
  };
  static constexpr std::array<MapSize, 7> kLinearMaps{{
      {"AffineMap", 128},                 // Mat4d
      {"UnitaryMap", 128},                // its AffineMap
      {"ScaleMap", 120},                  // five Vec3d: scale, voxel size and three inverses
      {"UniformScaleMap", 120},           // as ScaleMap
      {"TranslationMap", 24},             // Vec3d
      {"ScaleTranslateMap", 144},         // translation, then as ScaleMap
      {"UniformScaleTranslateMap", 144},  // as ScaleTranslateMap
  }};
  for (const MapSize& m : kLinearMaps)
    if (type == m.name) return b.skip(m.bytes, fmt::format("{} transform ({})", owner, type));
  if (type == "NonlinearFrustumMap")
    b.refuse(fmt::format("{}: non-linear (frustum) transform: not supported", owner));
  b.fail(fmt::format("{} has an unknown transform type '{}'", owner, type));
}

struct RootChild {
  std::array<std::int32_t, 3> key;
  std::uint64_t firstLeaf, leaves;
};

// Grid<FloatTree>::readTopology and readBuffers: the root table, then the two internal levels
// with their compressed values, then each leaf's value mask; afterwards every leaf's buffer in the
// order RootNode::readBuffers visits them (its std::map, sorted by key).
void checkFloatTree(Bytes& b, std::uint32_t compression, bool half, std::string_view owner,
                    std::int64_t blockPos) {
  (void)b.read<std::int32_t>("tree buffer count");  // OpenVDB only warns when it is not 1
  (void)b.read<float>("root background");
  const auto numTiles = b.read<std::uint32_t>("root tile count");
  const auto numChildren = b.read<std::uint32_t>("root child count");
  if (std::uint64_t(numTiles) * 17 + std::uint64_t(numChildren) * (12 + 2 * 4096 + 1) > b.left())
    b.fail(fmt::format("{}: {} root tiles and {} children do not fit in the file", owner, numTiles,
                       numChildren));
  std::vector<std::array<std::int32_t, 3>> keys;
  for (std::uint32_t t = 0; t < numTiles; ++t) {
    std::array<std::int32_t, 3> key;
    for (auto& c : key) c = b.read<std::int32_t>("root tile");
    b.skip(sizeof(float), "root tile");
    // OpenVDB reads the active flag straight into a bool: any byte but 0 or 1 is undefined.
    if (const auto active = b.read<std::uint8_t>("root tile"); active > 1)
      b.fail(fmt::format("{}: a root tile's active flag is {}, not 0 or 1", owner, active));
    keys.push_back(key);
  }
  std::vector<RootChild> children;
  std::vector<std::uint16_t> leafActive;  // per leaf, the set bits of its topology value mask
  for (std::uint32_t c = 0; c < numChildren; ++c) {
    RootChild child{{}, leafActive.size(), 0};
    for (auto& k : child.key) k = b.read<std::int32_t>("root child origin");
    keys.push_back(child.key);
    // InternalNode<.., 5>: child mask, value mask, 32^3 values, then its children.
    const auto upper = readMask(b, 5, "upper node child mask");
    const auto upperActive = readMask(b, 5, "upper node value mask").size();
    checkValues(b, compression, half, 32768, std::uint32_t(upperActive), "upper node values");
    for (std::size_t u = 0; u < upper.size(); ++u) {
      const auto lower = readMask(b, 4, "lower node child mask");
      const auto lowerActive = readMask(b, 4, "lower node value mask").size();
      checkValues(b, compression, half, 4096, std::uint32_t(lowerActive), "lower node values");
      b.need(lower.size() * 64, "leaf value masks");
      for (std::size_t l = 0; l < lower.size(); ++l)
        leafActive.push_back(std::uint16_t(readMask(b, 3, "leaf value mask").size()));
    }
    child.leaves = leafActive.size() - child.firstLeaf;
    children.push_back(child);
  }
  // RootNode's table is a map: a repeated key would replace (and leak) an entry, and change the
  // order in which the buffers below are read.
  std::sort(keys.begin(), keys.end());
  if (auto d = std::adjacent_find(keys.begin(), keys.end()); d != keys.end())
    b.fail(fmt::format("{}: root table entry ({}, {}, {}) appears twice", owner, (*d)[0], (*d)[1],
                       (*d)[2]));
  if (blockPos >= 0 && b.pos() != std::uint64_t(blockPos))
    b.fail(fmt::format("{}: the topology ends at byte {}, its descriptor says {}", owner, b.pos(),
                       blockPos));

  std::sort(children.begin(), children.end(),
            [](const RootChild& x, const RootChild& y) { return x.key < y.key; });
  for (const RootChild& child : children) {
    for (std::uint64_t l = child.firstLeaf; l < child.firstLeaf + child.leaves; ++l) {
      // io::File (a seekable stream) counts with the topology's mask, io::Stream with this copy:
      // they must agree for both to read the same bytes.
      if (readMask(b, 3, "leaf buffer mask").size() != leafActive[l])
        b.fail(fmt::format("{}: a leaf's value mask differs between topology and buffers", owner));
      checkValues(b, compression, half, 512, leafActive[l], "leaf values");
    }
  }
}

}  // namespace

VdbPrecheck precheckVdbFile(const std::string& path) {
  Bytes b(path);
  if (b.read<std::int64_t>("magic number") != kVdbMagic) b.failAt(0, "no OpenVDB magic number");
  const auto version = b.read<std::uint32_t>("file format version");
  if (version < kOldestVersion || version > kNewestVersion)
    b.refuse(
        fmt::format("file format version {} (this reader takes {} to {}: OpenVDB 3.0 "
                    "onwards, as far as its own {})",
                    version, kOldestVersion, kNewestVersion, OPENVDB_LIBRARY_VERSION_STRING));
  b.skip(8, "library version");
  VdbPrecheck result;
  result.hasGridOffsets = b.read<char>("grid offsets flag") != 0;
  b.skip(36, "file UUID");
  (void)checkMetaMap(b, "file");
  const auto gridCount = b.read<std::int32_t>("grid count");
  if (gridCount < 0 || std::uint64_t(gridCount) * 36 > b.left())
    b.fail(fmt::format("grid count {}", gridCount));

  struct Descriptor {
    std::string uniqueName, type, parent;
    std::int64_t gridPos, blockPos, endPos;
  };
  std::vector<Descriptor> grids;
  std::optional<std::size_t> chosen;
  for (std::int32_t g = 0; g < gridCount; ++g) {
    // GridDescriptor::read: unique name, type (+ "_HalfFloat"), instance parent, three offsets.
    Descriptor d;
    d.uniqueName = b.readString("grid name");
    d.type = b.readString("grid type");
    // The suffix does not decide how the values are read (checkMetaMap says why).
    if (d.type.ends_with(kHalfSuffix)) d.type.resize(d.type.size() - kHalfSuffix.size());
    d.parent = b.readString("grid instance parent");
    d.gridPos = b.read<std::int64_t>("grid position");
    d.blockPos = b.read<std::int64_t>("grid block position");
    d.endPos = b.read<std::int64_t>("grid end position");
    const std::string name = d.uniqueName.substr(0, d.uniqueName.find('\x1e'));  // stripSuffix
    result.listing += fmt::format("{}{} ({})", result.listing.empty() ? "" : ", ", name, d.type);
    const bool isFloat = d.type == kFloatTree;
    if (isFloat && d.parent.empty() &&
        (!chosen || (name == kPreferredGrid && grids[*chosen].uniqueName != kPreferredGrid)))
      chosen = grids.size();
    const std::string owner = fmt::format("grid '{}'", name);
    if (result.hasGridOffsets) {
      // io::File reads the descriptors alone, seeking from one grid's end to the next.
      if (d.gridPos != std::int64_t(b.pos()) || d.blockPos < d.gridPos || d.endPos < d.blockPos ||
          std::uint64_t(d.endPos) > b.size())
        b.fail(fmt::format("{}: offsets {}, {}, {} do not lie in order within the file", owner,
                           d.gridPos, d.blockPos, d.endPos));
      b.seek(std::uint64_t(d.endPos), "grid end");
    } else {
      // io::Stream reads every grid in turn, so every grid must pass.
      if (!isFloat)
        b.refuse(
            fmt::format("{} is a {}: in a file without grid offsets (written by io::Stream) "
                        "only FloatGrids can be checked and read",
                        owner, d.type));
      const auto compression = b.read<std::uint32_t>("grid compression");
      const bool half = checkMetaMap(b, owner);
      checkTransform(b, owner);
      if (d.parent.empty()) checkFloatTree(b, compression, half, owner, -1);
    }
    grids.push_back(std::move(d));
  }
  if (!chosen) return result;

  result.foundFloatGrid = true;
  const Descriptor& d = grids[*chosen];
  result.gridName = d.uniqueName;
  result.gridIndex = *chosen;
  if (result.hasGridOffsets) {
    const std::string owner =
        fmt::format("grid '{}'", d.uniqueName.substr(0, d.uniqueName.find('\x1e')));
    b.seek(std::uint64_t(d.gridPos), "grid position");
    const auto compression = b.read<std::uint32_t>("grid compression");
    const bool half = checkMetaMap(b, owner);
    checkTransform(b, owner);
    checkFloatTree(b, compression, half, owner, d.blockPos);
    if (b.pos() != std::uint64_t(d.endPos))
      b.fail(fmt::format("{}: the buffers end at byte {}, its descriptor says {}", owner, b.pos(),
                         d.endPos));
  }
  return result;
}

}  // namespace vs
