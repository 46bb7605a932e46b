// roft/core/internal/aligned_allocator.hpp — std allocator returning 64-byte aligned storage
// (one cache line, one AVX-512 register), whatever Eigen's own EIGEN_MAX_ALIGN_BYTES is.
#pragma once

#include <cstddef>
#include <new>

namespace roft::internal {

template <class T>
struct AlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};

  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kAlignment); }

  template <class U>
  bool operator==(const AlignedAllocator<U>&) const noexcept { return true; }
};

}  // namespace roft::internal
