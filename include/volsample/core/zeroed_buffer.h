// Zero-filled byte storage for volumes, whose pages are zeroed by the kernel
// on first touch instead of by a serial memset at allocation.
//
// Contract. ZeroedBuffer(n) owns n bytes that read as zero. Buffers of at
// least kHugeThreshold bytes are mapLarge's (large_allocator.h): anonymous
// mappings, 2 MiB aligned and advised as transparent huge pages, so a 1 GiB
// volume takes about 500 page faults, not 260,000, and those happen in the
// threads that first write each part (in parallel) rather than all in the
// constructor; one of up to 32 MiB may be a released mapping reused, which
// is zeroed by a memset instead. Smaller buffers come from calloc. Copying
// copies the bytes; moving steals. Why by hand: std::vector value-initializes
// (a serial memset over every page), and no Debian library offers a
// zero-on-first-touch allocator.
#pragma once

#include <cstddef>
#include <cstdint>

#include "volsample/core/large_allocator.h"

namespace vs {

class ZeroedBuffer {
 public:
  static constexpr std::size_t kHugeThreshold = kLargeBytes;  // large_allocator.h

  ZeroedBuffer() = default;
  explicit ZeroedBuffer(std::size_t bytes);  // throws std::bad_alloc
  ~ZeroedBuffer();
  ZeroedBuffer(const ZeroedBuffer& other);
  ZeroedBuffer& operator=(const ZeroedBuffer& other);
  ZeroedBuffer(ZeroedBuffer&& other) noexcept;
  ZeroedBuffer& operator=(ZeroedBuffer&& other) noexcept;

  std::size_t size() const { return size_; }
  std::uint8_t* data() { return data_; }
  const std::uint8_t* data() const { return data_; }
  std::uint8_t& operator[](std::size_t i) { return data_[i]; }
  const std::uint8_t& operator[](std::size_t i) const { return data_[i]; }

 private:
  void release() noexcept;

  std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t mapped_ = 0;  // bytes mapped with mmap (0: calloc or empty)
};

}  // namespace vs
