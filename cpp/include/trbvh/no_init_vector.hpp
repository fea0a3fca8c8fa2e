// A std::vector for a build's large arrays:
// - resize() default-initializes: elements of trivial types (ints, floats, Aabb) are left unset instead of
//   zero-filled. The arrays are written in full by a parallel stage right after they are sized, so a zero
//   fill would be a wasted serial pass over memory, and the page faults of the first touch would all land
//   on one thread.
// - Blocks of 1 MiB and more are mapped on their own, 2 MiB aligned, with transparent huge pages asked for
//   (Linux madvise): a build touches a few hundred MiB of fresh memory, and with 4 KiB pages the kernel's
//   page faults take about a tenth of an LBVH build's time. Below 1 MiB the C++ allocator serves. (A
//   threshold of 4 MiB left a million-triangle build's index arrays, 3.5 MiB each, to malloc, which
//   returned them to the system at every build and faulted them in again.)
// - Released large blocks are kept for reuse, up to a cap (set_block_cache_limit), instead of going back
//   to the system: the kernel zeroes every page of a fresh mapping on its first touch, which on a 2-core
//   machine costs as much as an LBVH build's own work, while a kept block is already mapped. A request
//   takes the smallest kept block that holds it and is at most twice its size.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace trbvh {

/// The size from which blocks are mapped on their own (allocate_large_block / release_large_block).
constexpr std::size_t kLargeBlockBytes = std::size_t{1} << 20;
void* allocate_large_block(std::size_t bytes);
void release_large_block(void* p, std::size_t bytes) noexcept;

/// The most bytes of released large blocks kept for reuse; 0 keeps none and unmaps those kept. The
/// default is 1 GiB, or the environment variable TRBVH_BLOCK_CACHE_MB where it is a whole number of MiB.
void set_block_cache_limit(std::size_t bytes);
std::size_t block_cache_limit();
/// Bytes held in released blocks kept for reuse.
std::size_t cached_block_bytes();
/// Unmaps every kept block; the limit stays.
void release_cached_blocks();

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    using value_type = T;
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        if (n * sizeof(T) >= kLargeBlockBytes) return static_cast<T*>(allocate_large_block(n * sizeof(T)));
        return std::allocator<T>::allocate(n);
    }
    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) >= kLargeBlockBytes)
            release_large_block(p, n * sizeof(T));
        else
            std::allocator<T>::deallocate(p, n);
    }

    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

template <class T>
using NoInitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace trbvh
