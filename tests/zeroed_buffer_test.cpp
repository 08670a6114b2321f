// ZeroedBuffer: reads as zero at every size (calloc below the huge-page
// threshold, a mapping above it), keeps what is written, copies and moves.
#include "volsample/core/zeroed_buffer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <new>
#include <utility>
#include <vector>

#include "volsample/core/large_allocator.h"

namespace vs {
namespace {

bool allZero(const ZeroedBuffer& b) {
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b[i] != 0) return false;
  return true;
}

TEST(ZeroedBuffer, ReadsAsZeroAtEverySize) {
  for (std::size_t n :
       {std::size_t(0), std::size_t(1), std::size_t(4095), ZeroedBuffer::kHugeThreshold - 1,
        ZeroedBuffer::kHugeThreshold, ZeroedBuffer::kHugeThreshold + 12345}) {
    ZeroedBuffer b(n);
    EXPECT_EQ(b.size(), n);
    EXPECT_TRUE(allZero(b)) << n;
    if (n) {
      EXPECT_NE(b.data(), nullptr);
      b[n - 1] = 7;  // the last byte is writable
      b[0] = 9;
      EXPECT_EQ(b[n - 1] + b[0], n == 1 ? 18 : 16);  // one byte: both writes hit it
    }
  }
}

TEST(ZeroedBuffer, CopiesAndMoves) {
  const std::size_t n = ZeroedBuffer::kHugeThreshold + 3;
  ZeroedBuffer a(n);
  for (std::size_t i = 0; i < n; i += 4096) a[i] = std::uint8_t(i / 4096);
  ZeroedBuffer c(a);
  ASSERT_EQ(c.size(), n);
  EXPECT_NE(c.data(), a.data());
  EXPECT_EQ(std::memcmp(c.data(), a.data(), n), 0);
  const std::uint8_t* p = a.data();
  ZeroedBuffer m(std::move(a));
  EXPECT_EQ(m.data(), p);
  EXPECT_EQ(a.size(), 0u);
  ZeroedBuffer small(10);
  small = m;  // copy-assign over a calloc buffer
  EXPECT_EQ(std::memcmp(small.data(), m.data(), n), 0);
  small = ZeroedBuffer(5);  // move-assign over a mapping
  EXPECT_EQ(small.size(), 5u);
  EXPECT_TRUE(allZero(small));
}

// ---- LargeAllocator (large_allocator.h): huge-page mappings from 2 MiB up,
// operator new below, and a vector on it behaves as a vector.
TEST(LargeAllocator, MapsLargeRequestsOnHugePageBoundariesZeroed) {
  for (std::size_t bytes : {kLargeBytes, kLargeBytes + 1, 3 * kLargeBytes + 12345}) {
    auto* p = static_cast<std::uint8_t*>(mapLarge(bytes));
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kLargeBytes, 0u) << bytes;
    bool zero = true;
    for (std::size_t i = 0; i < bytes; i += 4093) zero = zero && p[i] == 0;
    EXPECT_TRUE(zero && p[bytes - 1] == 0) << bytes;
    p[0] = 1, p[bytes - 1] = 2;  // both ends writable
    EXPECT_EQ(p[0] + p[bytes - 1], 3);
    unmapLarge(p, bytes);
  }
  unmapLarge(nullptr, kLargeBytes);  // a no-op, as free(nullptr)
}

// A released mapping is kept for the next request of its size; it must come
// back zeroed whatever was written to it, and reused mappings must not overlap.
TEST(LargeAllocator, AReusedMappingReadsAsZero) {
  const std::size_t n = 3 * kLargeBytes + 100;
  for (int round = 0; round < 3; ++round) {
    auto* a = static_cast<std::uint8_t*>(mapLarge(n));
    auto* b = static_cast<std::uint8_t*>(mapLarge(n - 7));  // the same rounded size
    EXPECT_TRUE(a + n <= b || b + n <= a);
    EXPECT_EQ(std::count(a, a + n, 0), std::ptrdiff_t(n)) << round;
    EXPECT_EQ(std::count(b, b + n - 7, 0), std::ptrdiff_t(n - 7)) << round;
    std::memset(a, 0xAB, n);
    std::memset(b, 0xCD, n - 7);
    unmapLarge(b, n - 7);
    unmapLarge(a, n);
  }
  // Larger than what is kept: released at once, and a fresh mapping is zero.
  const std::size_t big = std::size_t(80) << 20;
  auto* c = static_cast<std::uint8_t*>(mapLarge(big));
  std::memset(c, 1, big);
  unmapLarge(c, big);
  ZeroedBuffer z(big);
  EXPECT_TRUE(allZero(z));
}

TEST(LargeAllocator, AVectorGrowsAcrossTheThresholdAndKeepsItsValues) {
  std::vector<std::uint64_t, LargeAllocator<std::uint64_t>> v;
  const std::size_t n = 3 * kLargeBytes / sizeof(std::uint64_t);  // past it by doubling
  for (std::size_t i = 0; i < n; ++i) v.push_back(i * 2654435761u);
  ASSERT_EQ(v.size(), n);
  EXPECT_GE(v.capacity() * sizeof(std::uint64_t), kLargeBytes);
  if (kLargeMaps) {  // mapped (under ASan: operator new)
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kLargeBytes, 0u);
  }
  bool same = true;
  for (std::size_t i = 0; i < n; ++i) same = same && v[i] == i * 2654435761u;
  EXPECT_TRUE(same);
  auto copy = v;  // the copy is large too
  EXPECT_EQ(copy, v);
  v.resize(3);
  v.shrink_to_fit();  // back below the threshold: operator new
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(v[2], std::uint64_t(2) * 2654435761u);
  EXPECT_THROW(LargeAllocator<std::uint64_t>().allocate(std::size_t(-1) / 4), std::bad_alloc);
}

}  // namespace
}  // namespace vs
