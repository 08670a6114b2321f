#include "volsample/core/large_allocator.h"

#include <sys/mman.h>

#include <cstdint>

namespace vs {

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
std::size_t roundedUp(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
}  // namespace

void* mapLarge(std::size_t bytes) {
  if (bytes > std::size_t(-1) - 2 * kHugePage) throw std::bad_alloc();
  // Map a huge page more than needed and trim to a 2 MiB boundary, so the
  // kernel can back the whole range with huge pages.
  const std::size_t want = roundedUp(bytes);
  void* p =
      mmap(nullptr, want + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  auto* base = static_cast<std::uint8_t*>(p);
  const std::uintptr_t addr = reinterpret_cast<std::uintptr_t>(base);
  const std::size_t lead = (kHugePage - addr % kHugePage) % kHugePage;
  if (lead) munmap(base, lead);
  if (kHugePage - lead) munmap(base + lead + want, kHugePage - lead);
  madvise(base + lead, want, MADV_HUGEPAGE);  // advice only: ignored where THP is off
  return base + lead;
}

void unmapLarge(void* p, std::size_t bytes) noexcept {
  if (p) munmap(p, roundedUp(bytes));
}

}  // namespace vs
