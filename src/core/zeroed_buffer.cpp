#include "volsample/core/zeroed_buffer.h"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

namespace vs {

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
}

ZeroedBuffer::ZeroedBuffer(std::size_t bytes) : size_(bytes) {
  if (bytes == 0) return;
  if (bytes >= kHugeThreshold) {
    // Map a huge page more than needed and trim to a 2 MiB boundary, so the
    // kernel can back the whole buffer with huge pages.
    const std::size_t want = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p =
        mmap(nullptr, want + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    auto* base = static_cast<std::uint8_t*>(p);
    const std::uintptr_t addr = reinterpret_cast<std::uintptr_t>(base);
    const std::size_t lead = (kHugePage - addr % kHugePage) % kHugePage;
    if (lead) munmap(base, lead);
    if (kHugePage - lead) munmap(base + lead + want, kHugePage - lead);
    data_ = base + lead;
    mapped_ = want;
    madvise(data_, mapped_, MADV_HUGEPAGE);  // advice only: ignored where THP is off
    return;
  }
  data_ = static_cast<std::uint8_t*>(std::calloc(bytes, 1));
  if (!data_) throw std::bad_alloc();
}

void ZeroedBuffer::release() noexcept {
  if (mapped_)
    munmap(data_, mapped_);
  else
    std::free(data_);
  data_ = nullptr;
  size_ = mapped_ = 0;
}

ZeroedBuffer::~ZeroedBuffer() { release(); }

ZeroedBuffer::ZeroedBuffer(const ZeroedBuffer& other) : ZeroedBuffer(other.size_) {
  if (size_) std::memcpy(data_, other.data_, size_);
}

ZeroedBuffer& ZeroedBuffer::operator=(const ZeroedBuffer& other) {
  if (this != &other) *this = ZeroedBuffer(other);
  return *this;
}

ZeroedBuffer::ZeroedBuffer(ZeroedBuffer&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      mapped_(std::exchange(other.mapped_, 0)) {}

ZeroedBuffer& ZeroedBuffer::operator=(ZeroedBuffer&& other) noexcept {
  if (this != &other) {
    release();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    mapped_ = std::exchange(other.mapped_, 0);
  }
  return *this;
}

}  // namespace vs
