// A std::vector whose resize() default-initializes: elements of trivial types (ints, floats, Aabb) are left
// unset instead of zero-filled. The build's large arrays are written in full by a parallel stage right after
// they are sized, so a zero fill would be a wasted serial pass over memory, and the page faults of the
// arrays' first touch would all land on one thread.
#pragma once

#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace trbvh {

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
