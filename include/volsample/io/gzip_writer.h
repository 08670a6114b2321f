// Parallel gzip output (the pigz scheme), shared by every gzip writer
// (NRRD's `encoding: gzip`, .nii.gz).
//
// Contract. writeGzip appends one ordinary gzip member (RFC 1952) holding
// `size` stream bytes to an AtomicFile. The stream is cut into fixed 1 MiB
// blocks deflated in parallel (oneTBB), each primed with the 32 KiB before it
// as dictionary, so the output is as small as a one-thread deflate within a
// few bytes per block, and byte-identical for any number of threads. At most
// a small batch of blocks is in flight: memory stays a few MiB, whatever the
// size. Any standard gunzip (zlib, Python's gzip, niftilib's znzlib) reads it.
// Two deflate engines write it: ISA-L's igzip (Debian libisal) for speed and
// zlib for the smallest files; both emit standard deflate blocks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "volsample/core/large_allocator.h"

namespace vs {

class AtomicFile;

/// Returns stream bytes [pos, pos + n), either in place (a pointer into the
/// caller's memory) or copied into `scratch` (e.g. byte-swapped or generated
/// on the fly). Called from several threads at once, each with its own scratch.
using GzipStreamBytes = std::function<const std::uint8_t*(std::size_t pos, std::size_t n,
                                                          std::vector<std::uint8_t>& scratch)>;

/// A deflate engine and its level: ISA-L's igzip (levels 0-3) or zlib (1-9).
struct GzipLevel {
  enum class Engine { Isal, Zlib };
  Engine engine = Engine::Isal;
  int level = 1;
  friend bool operator==(const GzipLevel&, const GzipLevel&) = default;
};

/// The "compression" option's fast, default and best for the gzip formats,
/// chosen by measurement of seconds against bytes on voxelized meshes
/// (docs/FORMATS.md, "Compression"); a number 1-9 is zlib's level.
constexpr GzipLevel kGzipFastLevel{GzipLevel::Engine::Isal, 1};
constexpr GzipLevel kDefaultGzipLevel{GzipLevel::Engine::Isal, 1};
constexpr GzipLevel kGzipBestLevel{GzipLevel::Engine::Zlib, 9};

/// The gzip setting that the write options ask for (`compression`).
/// Throws vs::Error for a value that is not fast, default, best or 1-9.
GzipLevel gzipLevel(const std::map<std::string, std::string>& formatOptions);

/// Writes the gzip member for stream bytes [0, size) with `level`.
/// Throws vs::Error naming out.path() when the engine fails or a write fails.
void writeGzip(AtomicFile& out, std::size_t size, const GzipStreamBytes& bytes,
               GzipLevel level = kDefaultGzipLevel);

/// The same gzip member when the stream arrives in pieces of any size (a
/// voxelizer's slabs): the same fixed blocks, so the bytes equal writeGzip's
/// for the same stream. Holds at most about nine blocks (9 MiB). Writes the
/// gzip header on construction; finish() writes the rest.
class GzipWriter {
 public:
  explicit GzipWriter(AtomicFile& out, GzipLevel level = kDefaultGzipLevel);
  void append(const std::uint8_t* data, std::size_t n);
  void finish();

 private:
  void flush(bool final);

  AtomicFile& out_;
  GzipLevel level_;
  // [dict_ bytes of dictionary | undeflated stream]; huge pages (large_allocator.h)
  std::vector<std::uint8_t, LargeAllocator<std::uint8_t>> pending_;
  std::size_t dict_ = 0;
  std::uint64_t total_ = 0;
  unsigned long crc_;
};

}  // namespace vs
