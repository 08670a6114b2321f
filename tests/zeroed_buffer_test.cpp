// ZeroedBuffer: reads as zero at every size (calloc below the huge-page
// threshold, a mapping above it), keeps what is written, copies and moves.
#include "volsample/core/zeroed_buffer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <utility>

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

}  // namespace
}  // namespace vs
