#include "volsample/core/large_allocator.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <mutex>
#include <utility>
#include <vector>

namespace vs {

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
std::size_t roundedUp(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

// Released mappings kept for reuse. A program that makes and frees arrays of
// the same size over and over (a Python loop of voxelize calls, the
// benchmarks) otherwise pays per call an munmap, which shoots down the TLB
// entries of all its threads, and the first-touch faults of fresh pages: the
// labels and fractions of a 128^3 grid took 15 % longer per call than on
// glibc's heap, which keeps freed memory the same way. Bounded: mappings of
// at most kKeepEach bytes, kKeepTotal in all (the oldest go first), so a big
// volume's memory goes back to the system when it is freed; and a request
// that finds no mapping of its size releases the smaller ones kept, so a
// growing array (2, 4, 8 ... MiB) does not leave its old buffers resident.
constexpr std::size_t kKeepEach = std::size_t(32) << 20, kKeepTotal = std::size_t(64) << 20;

struct Released {
  std::mutex mutex;
  std::vector<std::pair<void*, std::size_t>> maps;  // oldest first; sizes rounded up
  std::size_t total = 0;
};
Released& released() {
  static Released* r = new Released;  // never destroyed: usable by static destructors
  return *r;
}
}  // namespace

void* mapLarge(std::size_t bytes) {
  if (bytes > std::size_t(-1) - 2 * kHugePage) throw std::bad_alloc();
  const std::size_t want = roundedUp(bytes);
  if (want <= kKeepEach) {
    Released& r = released();
    void* reuse = nullptr;
    {
      const std::lock_guard<std::mutex> lock(r.mutex);
      // The newest first: likeliest still in the CPU's caches.
      const auto it = std::find_if(r.maps.rbegin(), r.maps.rend(),
                                   [&](const auto& m) { return m.second == want; });
      if (it != r.maps.rend()) {
        reuse = it->first;
        r.total -= want;
        r.maps.erase(std::next(it).base());
      } else
        std::erase_if(r.maps, [&](const std::pair<void*, std::size_t>& m) {
          if (m.second >= want) return false;
          munmap(m.first, m.second);
          r.total -= m.second;
          return true;
        });
    }
    if (reuse) {
      std::memset(reuse, 0, bytes);  // the contract: zeroed
      return reuse;
    }
  }
  // Map a huge page more than needed and trim to a 2 MiB boundary, so the
  // kernel can back the whole range with huge pages.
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
  if (!p) return;
  const std::size_t size = roundedUp(bytes);
  if (size <= kKeepEach) {
    Released& r = released();
    const std::lock_guard<std::mutex> lock(r.mutex);
    try {
      r.maps.emplace_back(p, size);
    } catch (...) {  // no memory for the list: release it at once
      munmap(p, size);
      return;
    }
    r.total += size;
    std::size_t n = 0;
    for (; r.total > kKeepTotal; ++n) {
      munmap(r.maps[n].first, r.maps[n].second);
      r.total -= r.maps[n].second;
    }
    r.maps.erase(r.maps.begin(), r.maps.begin() + std::ptrdiff_t(n));
    return;
  }
  munmap(p, size);
}

}  // namespace vs
