#pragma once
// Vectors for per-point sweep data (millions of points): elements are default-initialised (no
// zeroing pass before they are written), and blocks of 4 MiB or more are mapped with transparent
// huge pages (madvise), so a 1001 x 1001 sweep takes ~50 page faults instead of ~25 000.
#include <sys/mman.h>

#include <cstdlib>
#include <new>
#include <vector>

namespace quadsun {

template <class T>
struct BigAllocator {
  using value_type = T;
  static constexpr size_t kHugeBytes = size_t{4} << 20;
  BigAllocator() = default;
  template <class U>
  BigAllocator(const BigAllocator<U>&) noexcept {}
  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes >= kHugeBytes) {
      void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      madvise(p, bytes, MADV_HUGEPAGE);
      return static_cast<T*>(p);
    }
    if (void* p = std::malloc(bytes > 0 ? bytes : 1)) return static_cast<T*>(p);
    throw std::bad_alloc();
  }
  void deallocate(T* p, size_t n) noexcept {
    const size_t bytes = n * sizeof(T);
    if (bytes >= kHugeBytes)
      munmap(p, bytes);
    else
      std::free(p);
  }
  // Default-initialise on resize (no zeroing); value-initialise when a value is given.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const BigAllocator<U>&) const noexcept {
    return true;
  }
};

template <class T>
using BigVector = std::vector<T, BigAllocator<T>>;

}  // namespace quadsun
