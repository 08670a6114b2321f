// Large temporary arrays backed by transparent huge pages.
//
// Why: on the virtual machines volsample runs on, a first touch of a 4 KiB
// page costs about 4 us, and a mesh command at 128^3 faulted in 14,000 of them
// (a fifth of its CPU time) in arrays that live for a fraction of a second:
// the clipped triangle pieces, the gzip stream's blocks, the output slab, the
// mesh file's text. glibc backs such arrays with 4 KiB pages (its huge-page
// option is a start-up tunable only), and no Debian library offers an
// allocator that asks for huge pages, so this one is written by hand.
//
// Contract. mapLarge(bytes) returns `bytes` of zeroed memory in an anonymous
// mapping that starts on a 2 MiB boundary, advised MADV_HUGEPAGE (advice
// only: where THP is off it is ordinary memory), or throws std::bad_alloc;
// unmapLarge(p, bytes) releases it. Released mappings of up to 32 MiB are
// kept (64 MiB in all, the oldest released first) for the next mapLarge of
// the same rounded size, which zeroes them: repeated calls then cost what
// glibc's heap costs, without an munmap and fresh faults each time. A
// request that finds none of its size releases the smaller ones kept.
//
// LargeAllocator<T> is a std allocator that takes mapLarge for requests of
// at least kLargeBytes and operator new for smaller ones (deallocate
// dispatches on the same size, as std containers pass it back), so a
// std::vector<T, LargeAllocator<T>> behaves as a vector in every other
// respect; under AddressSanitizer it always takes operator new.
#pragma once

#include <cstddef>
#include <new>

namespace vs {

inline constexpr std::size_t kLargeBytes = std::size_t(2) << 20;

// Under AddressSanitizer every request goes through operator new, so that
// overflows of these arrays are still caught (ASan does not watch mappings).
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VOLSAMPLE_LARGE_ALLOCATOR_VIA_NEW 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define VOLSAMPLE_LARGE_ALLOCATOR_VIA_NEW 1
#endif
#ifdef VOLSAMPLE_LARGE_ALLOCATOR_VIA_NEW
inline constexpr bool kLargeMaps = false;
#else
inline constexpr bool kLargeMaps = true;
#endif

void* mapLarge(std::size_t bytes);
void unmapLarge(void* p, std::size_t bytes) noexcept;

template <class T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() noexcept = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (kLargeMaps && bytes >= kLargeBytes) return static_cast<T*>(mapLarge(bytes));
    return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (kLargeMaps && bytes >= kLargeBytes)
      unmapLarge(p, bytes);
    else
      ::operator delete(p, std::align_val_t(alignof(T)));
  }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace vs
