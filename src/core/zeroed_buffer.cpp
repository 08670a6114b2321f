#include "volsample/core/zeroed_buffer.h"

#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

#include "volsample/core/large_allocator.h"

namespace vs {

ZeroedBuffer::ZeroedBuffer(std::size_t bytes) : size_(bytes) {
  if (bytes == 0) return;
  if (bytes >= kHugeThreshold) {
    data_ = static_cast<std::uint8_t*>(mapLarge(bytes));  // zeroed, on huge pages
    mapped_ = bytes;
    return;
  }
  data_ = static_cast<std::uint8_t*>(std::calloc(bytes, 1));
  if (!data_) throw std::bad_alloc();
}

void ZeroedBuffer::release() noexcept {
  if (mapped_)
    unmapLarge(data_, mapped_);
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
