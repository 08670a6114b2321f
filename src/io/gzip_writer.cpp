#include "volsample/io/gzip_writer.h"

#include <fmt/format.h>
#include <isa-l/crc.h>
#include <isa-l/igzip_lib.h>
#include <oneapi/tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <memory>

#include "volsample/core/error.h"
#include "volsample/io/atomic_file.h"
#include "volsample/io/volume_format.h"

namespace vs {

namespace {

constexpr std::size_t kBlock = std::size_t(1) << 20, kDict = std::size_t(1) << 15;
constexpr std::size_t kBatch = 8;  // blocks in flight: bounds the extra memory
// mtime 0, no name, xfl 0, OS 3 (Unix): zlib's own header at level 6, for
// both engines (the header does not say which one deflated the blocks).
constexpr std::uint8_t kHeader[10] = {0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3};

struct Deflated {
  std::vector<std::uint8_t> bytes;
  uLong crc = 0;
  std::size_t length = 0;
  bool failed = false;
};

// Output grows in steps: voxel data compresses well, so no worst-case buffer.
constexpr std::size_t kOutStep = std::size_t(1) << 16;

// One block with zlib: raw deflate of in[dict, dict + n), primed with
// in[0, dict) as dictionary, ended by a sync flush that byte-aligns it (the
// last block by Z_FINISH).
void zlibBlock(const std::uint8_t* in, std::size_t dict, std::size_t n, bool last, int level,
               Deflated& d) {
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    d.failed = true;
    return;
  }
  if (dict > 0) deflateSetDictionary(&zs, in, static_cast<uInt>(dict));
  zs.next_in = const_cast<Bytef*>(in + dict);
  zs.avail_in = static_cast<uInt>(n);
  for (;;) {
    const std::size_t used = d.bytes.size();
    d.bytes.resize(used + kOutStep);
    zs.next_out = d.bytes.data() + used;
    zs.avail_out = static_cast<uInt>(kOutStep);
    const int rc = deflate(&zs, last ? Z_FINISH : Z_SYNC_FLUSH);
    d.bytes.resize(d.bytes.size() - zs.avail_out);
    if (rc == Z_STREAM_ERROR) {
      d.failed = true;
      break;
    }
    if (last ? rc == Z_STREAM_END : (zs.avail_in == 0 && zs.avail_out != 0)) break;
  }
  deflateEnd(&zs);
}

// The same block with ISA-L's igzip (level 0-3): its level buffer is
// allocated once per thread (about 280 KiB at level 1), the stream state per
// block.
void isalBlock(const std::uint8_t* in, std::size_t dict, std::size_t n, bool last, int level,
               Deflated& d) {
  static constexpr std::uint32_t kLevelBuf[] = {ISAL_DEF_LVL0_DEFAULT, ISAL_DEF_LVL1_DEFAULT,
                                                ISAL_DEF_LVL2_DEFAULT, ISAL_DEF_LVL3_DEFAULT};
  if (level < 0 || level > ISAL_DEF_MAX_LEVEL) {
    d.failed = true;
    return;
  }
  thread_local std::vector<std::uint8_t> levelBuf;
  if (levelBuf.size() < kLevelBuf[level]) levelBuf.resize(kLevelBuf[level]);
  auto zs = std::make_unique<isal_zstream>();  // about 80 KiB: not on the stack
  isal_deflate_init(zs.get());
  zs->level = static_cast<std::uint32_t>(level);
  zs->level_buf = levelBuf.data();
  zs->level_buf_size = kLevelBuf[level];
  zs->gzip_flag = IGZIP_DEFLATE;
  zs->flush = SYNC_FLUSH;
  zs->end_of_stream = last ? 1 : 0;
  if (dict > 0 && isal_deflate_set_dict(zs.get(), const_cast<std::uint8_t*>(in),
                                        static_cast<std::uint32_t>(dict)) != COMP_OK) {
    d.failed = true;
    return;
  }
  zs->next_in = const_cast<std::uint8_t*>(in + dict);
  zs->avail_in = static_cast<std::uint32_t>(n);
  for (;;) {
    const std::size_t used = d.bytes.size();
    d.bytes.resize(used + kOutStep);
    zs->next_out = d.bytes.data() + used;
    zs->avail_out = static_cast<std::uint32_t>(kOutStep);
    const int rc = isal_deflate(zs.get());
    d.bytes.resize(d.bytes.size() - zs->avail_out);
    if (rc != COMP_OK) {
      d.failed = true;
      break;
    }
    // Done when the stream ended, or (sync flush) all input is in and the
    // empty stored block that byte-aligns it is out (igzip_lib.h).
    if (last ? zs->internal_state.state == ZSTATE_END
             : (zs->avail_in == 0 && zs->internal_state.state == ZSTATE_NEW_HDR))
      break;
  }
}

// ISA-L's AVX and AVX-512 routines return with the vector registers' upper
// halves dirty. The rest of volsample is SSE code (no -mavx), and SSE
// instructions after dirty upper halves pay a merge on every instruction:
// measured, the mesh band's scatter ran 2.1x slower on a thread after one
// ISA-L call (bunny00 at 512). vzeroupper clears that state.
void clearUpperVectorState() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool avx = __builtin_cpu_supports("avx");
  if (avx) asm volatile("vzeroupper" ::: "memory");
#endif
}

void deflateBlock(const std::uint8_t* in, std::size_t dict, std::size_t n, bool last,
                  GzipLevel level, Deflated& d) {
  d.length = n;
  // ISA-L's CRC folds with carry-less multiplies: several times zlib's speed.
  d.crc = crc32_gzip_refl(0, in + dict, n);
  if (level.engine == GzipLevel::Engine::Isal)
    isalBlock(in, dict, n, last, level.level, d);
  else
    zlibBlock(in, dict, n, last, level.level, d);
  clearUpperVectorState();
}

// Appends the deflated blocks in order and folds their CRCs into crc.
void appendBlocks(AtomicFile& out, const std::vector<Deflated>& done, uLong& crc) {
  for (const Deflated& d : done) {
    if (d.failed) throw Error(fmt::format("{}: deflate compression failed", out.path()));
    out.write(d.bytes.data(), d.bytes.size());
    crc = crc32_combine(crc, d.crc, static_cast<z_off_t>(d.length));
  }
}

void writeTrailer(AtomicFile& out, uLong crc, std::uint64_t size) {
  std::uint8_t trailer[8];
  const std::uint32_t isize = static_cast<std::uint32_t>(size);  // mod 2^32, as gzip says
  for (int i = 0; i < 4; ++i) {
    trailer[i] = static_cast<std::uint8_t>(crc >> (8 * i));
    trailer[4 + i] = static_cast<std::uint8_t>(isize >> (8 * i));
  }
  out.write(trailer, sizeof trailer);
}

}  // namespace

GzipLevel gzipLevel(const std::map<std::string, std::string>& formatOptions) {
  const std::string value = textOption(formatOptions, "compression", "default");
  if (value == "fast") return kGzipFastLevel;
  if (value == "default") return kDefaultGzipLevel;
  if (value == "best") return kGzipBestLevel;
  // A number is zlib's level; compressionLevel checks it and names the problem.
  return {GzipLevel::Engine::Zlib, compressionLevel(formatOptions, {})};
}

// Written by hand because neither zlib nor ISA-L deflates one stream on
// several threads (and gzip took half of a mesh voxelization's time). Each block is deflated on its
// own and the blocks are concatenated after one gzip header, followed by the combined CRC-32 and
// the length: one ordinary gzip member. Fixed blocks make the bytes the same for any number of
// threads.
void writeGzip(AtomicFile& out, std::size_t size, const GzipStreamBytes& bytes, GzipLevel level) {
  const std::size_t blocks = std::max<std::size_t>(1, (size + kBlock - 1) / kBlock);
  out.write(kHeader, sizeof kHeader);
  uLong crc = crc32(0L, Z_NULL, 0);
  for (std::size_t first = 0; first < blocks; first += kBatch) {
    const std::size_t count = std::min(kBatch, blocks - first);
    std::vector<Deflated> done(count);
    tbb::parallel_for(std::size_t(0), count, [&](std::size_t t) {
      const std::size_t b = first + t;
      const std::size_t pos = b * kBlock, n = std::min(kBlock, size - std::min(size, pos));
      const std::size_t dict = std::min(kDict, pos);
      std::vector<std::uint8_t> scratch;
      const std::uint8_t* in = bytes(pos - dict, dict + n, scratch);
      deflateBlock(in, dict, n, b + 1 == blocks, level, done[t]);
    });
    appendBlocks(out, done, crc);
  }
  writeTrailer(out, crc, size);
}

GzipWriter::GzipWriter(AtomicFile& out, GzipLevel level)
    : out_(out), level_(level), crc_(crc32(0L, Z_NULL, 0)) {
  out_.write(kHeader, sizeof kHeader);
}

void GzipWriter::append(const std::uint8_t* data, std::size_t n) {
  total_ += n;
  // Deflate whole blocks once a batch is ready, always keeping the last block
  // back (only finish() knows which block is the final one); large pieces go
  // in batch by batch, so memory stays bounded.
  const std::size_t full = (kBatch + 1) * kBlock;
  // Its largest size at once: growing by doubling would copy it each time.
  if (pending_.capacity() < kDict + full) pending_.reserve(kDict + full);
  while (n > 0) {
    const std::size_t room = dict_ + full - pending_.size();
    const std::size_t take = std::min(n, room);
    pending_.insert(pending_.end(), data, data + take);
    data += take;
    n -= take;
    if (pending_.size() >= dict_ + full) flush(false);
  }
}

void GzipWriter::finish() {
  flush(true);
  writeTrailer(out_, crc_, total_);
}

void GzipWriter::flush(bool final) {
  // pending_ = [dictionary (dict_ bytes) | stream bytes]; blocks start after it.
  const std::size_t stream = pending_.size() - dict_;
  std::size_t blocks = stream / kBlock;
  if (final) {
    blocks = std::max<std::size_t>(1, (stream + kBlock - 1) / kBlock);
  } else {
    if (blocks <= 1) return;
    blocks -= 1;  // the last whole block may be the final one
  }
  for (std::size_t first = 0; first < blocks; first += kBatch) {
    const std::size_t count = std::min(kBatch, blocks - first);
    std::vector<Deflated> done(count);
    tbb::parallel_for(std::size_t(0), count, [&](std::size_t t) {
      const std::size_t b = first + t;
      const std::size_t pos = dict_ + b * kBlock;  // in pending_
      const std::size_t n = std::min(kBlock, pending_.size() - std::min(pending_.size(), pos));
      // The dictionary: the 32 KiB before the block in the stream.
      const std::size_t dict = std::min(kDict, pos);
      deflateBlock(pending_.data() + pos - dict, dict, n, final && b + 1 == blocks, level_,
                   done[t]);
    });
    appendBlocks(out_, done, crc_);
  }
  if (final) {
    pending_.clear();
    return;
  }
  // Keep the undeflated tail and the 32 KiB before it.
  const std::size_t used = dict_ + blocks * kBlock;
  const std::size_t keep = std::min(kDict, used);
  pending_.erase(pending_.begin(), pending_.begin() + std::ptrdiff_t(used - keep));
  dict_ = keep;
}

}  // namespace vs
